#include "deformd/service/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "deformd/service/dds_entities.h"
#include "deformd/service/object_file.h"
#include "deformd/service/scenario_file.h"
#include "yaml_fields.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;

using yaml_fields::Refuse;
using yaml_fields::Section;
using yaml_fields::Shown;

std::string Resolve(const std::string& base_dir, const std::string& path) {
  fs::path p(path);
  if (p.is_relative()) {
    p = fs::path(base_dir) / p;
  }
  return p.lexically_normal().string();
}

LogLevel ParseLogLevel(const Section& s, const std::string& key) {
  if (!s.Has(key)) {
    return LogLevel::kInfo;
  }
  const std::string v = s.String(key);
  if (v == "debug") return LogLevel::kDebug;
  if (v == "info") return LogLevel::kInfo;
  if (v == "warning") return LogLevel::kWarning;
  if (v == "error") return LogLevel::kError;
  Refuse(s.Field(key), "must be one of debug, info, warning, error, got '" + v + "'");
}

// An absolute ROS 2 name: "/" and segments of letters, digits and underscores that do not start
// with a digit, separated by single slashes.
bool IsAbsoluteRos2Name(const std::string& ros_name) {
  bool ok = ros_name.size() > 1 && ros_name.front() == '/' && ros_name.back() != '/';
  char previous = '/';
  for (std::size_t i = 1; ok && i < ros_name.size(); ++i) {
    const char c = ros_name[i];
    const bool starts_segment = previous == '/';
    ok = (c == '/' && !starts_segment) || std::isalpha(static_cast<unsigned char>(c)) || c == '_' ||
         (!starts_segment && std::isdigit(static_cast<unsigned char>(c)));
    previous = c;
  }
  return ok;
}

// A ROS 2 topic name as a DDS one: "/a/b" -> "rt/a/b". @throws unless it is absolute.
std::string TopicOfRos2Name(const std::string& field, const std::string& ros_name) {
  if (!IsAbsoluteRos2Name(ros_name)) {
    Refuse(field,
           "must be an absolute ROS 2 topic name such as /arm_controller/joint_trajectory "
           "(letters, digits and _ between slashes), got '" +
               ros_name + "'");
  }
  return "rt" + ros_name;
}

std::vector<std::string> Names(const Section& s, const std::string& key, std::size_t count) {
  const YAML::Node n = s.Get(key);
  if (!n.IsSequence() || n.size() != count) {
    Refuse(s.Field(key), "must be a list of " + std::to_string(count) + " names");
  }
  std::vector<std::string> names;
  for (std::size_t i = 0; i < count; ++i) {
    std::string name;
    try {
      name = n[i].as<std::string>();
    } catch (const YAML::Exception&) {
    }
    if (name.empty() || std::find(names.begin(), names.end(), name) != names.end()) {
      Refuse(s.Field(key) + "[" + std::to_string(i) + "]",
             name.empty() ? "must be a non-empty name" : "'" + name + "' is used twice");
    }
    names.push_back(name);
  }
  return names;
}

// `id` as one segment of a ROS 2 name: every character but letters, digits and _ becomes _
// ("paper-steel-plate" -> "paper_steel_plate"), and one that starts with a digit gets a _ first.
std::string Ros2Segment(const std::string& id) {
  std::string segment = id;
  for (char& c : segment) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  if (segment.empty() || std::isdigit(static_cast<unsigned char>(segment.front()))) {
    segment.insert(segment.begin(), '_');
  }
  return segment;
}

ObjectRos2Outputs ParseRos2Outputs(const Section& object, const std::string& id,
                                   std::size_t joints) {
  ObjectRos2Outputs r;
  const std::string base = "/deformd/" + Ros2Segment(id);
  if (!object.Has("ros2")) {
    r.joint_trajectory_topic = TopicOfRos2Name(object.Field("id"), base + "/joint_trajectory");
    r.actuator_trajectory_topic =
        TopicOfRos2Name(object.Field("id"), base + "/actuator_trajectory");
    return r;
  }
  const Section s(object.Get("ros2"), object.Field("ros2"),
                  {"joint_trajectory_topic", "actuator_trajectory_topic", "joint_names",
                   "actuator_names", "stamp"});
  r.joint_trajectory_topic =
      TopicOfRos2Name(s.Field("joint_trajectory_topic"),
                      s.String("joint_trajectory_topic", base + "/joint_trajectory"));
  r.actuator_trajectory_topic =
      TopicOfRos2Name(s.Field("actuator_trajectory_topic"),
                      s.String("actuator_trajectory_topic", base + "/actuator_trajectory"));
  if (r.joint_trajectory_topic == r.actuator_trajectory_topic) {
    Refuse(s.Field("actuator_trajectory_topic"), "must differ from joint_trajectory_topic");
  }
  if (s.Has("joint_names")) {
    r.joint_names = Names(s, "joint_names", joints);
  }
  if (s.Has("actuator_names")) {
    const std::vector<std::string> names = Names(s, "actuator_names", 2);
    r.actuator_names = {names[0], names[1]};
  }
  const std::string stamp = s.String("stamp", "planned_start");
  if (stamp != "planned_start" && stamp != "zero") {
    Refuse(s.Field("stamp"),
           "must be planned_start (the wall-clock time the trajectory starts) "
           "or zero (start on receipt), got '" +
               stamp + "'");
  }
  r.stamp_zero = stamp == "zero";
  return r;
}

ObjectConfig ParseObject(const YAML::Node& node, const std::string& name,
                         const std::string& base_dir, const WorkspaceBounds& workspace) {
  const Section s(
      node, name,
      {"id", "object_file", "scenario", "library", "roadmap", "workspace_roadmap",
       "build_missing_library", "budget", "max_memory_mb", "ros2", "clearance", "unknown_space"});
  ObjectConfig o;
  o.id = s.String("id");
  if (!s.Has("object_file") && !s.Has("scenario")) {
    Refuse(s.Field("object_file"), "missing (give object_file, or a scenario that names one)");
  }
  if (s.Has("scenario")) {
    o.scenario = Resolve(base_dir, s.String("scenario"));
    Scenario sc;
    try {
      sc = ReadScenario(o.scenario);
    } catch (const std::exception& e) {
      Refuse(s.Field("scenario"), e.what());
    }
    o.object_file = sc.object_file;
    o.spec = sc.object;
    o.bounds = sc.bounds;
    o.roadmap_options = sc.roadmap;
    o.seed = sc.seed;
    o.library_options = sc.library;
    o.budget = sc.budget;
    o.limits = sc.limits;
    o.clearance = sc.clearance;
    o.unknown_is_occupied = sc.unknown_is_occupied;
  }
  if (s.Has("object_file")) {
    const std::string file = Resolve(base_dir, s.String("object_file"));
    if (!o.scenario.empty() && file != o.object_file) {
      Refuse(s.Field("object_file"), file + " is not the object of the scenario (" + o.object_file +
                                         "); leave object_file out");
    }
    o.object_file = file;
    if (o.scenario.empty()) {
      try {
        o.spec = LoadObjectFile(o.object_file);
      } catch (const std::exception& e) {
        Refuse(s.Field("object_file"), e.what());
      }
      // No scenario: placements anywhere in the workspace, upright; scenario-file defaults.
      const Eigen::Vector3d lo(workspace.min[0], workspace.min[1], workspace.min[2]);
      const Eigen::Vector3d hi(workspace.max[0], workspace.max[1], workspace.max[2]);
      o.bounds.workspace = planner::Box3(lo, hi);
      o.bounds.origin = planner::Box3(lo, hi);
      const auto n = static_cast<Eigen::Index>(o.spec.constraints.size());
      o.limits.m_velocity = Eigen::VectorXd::Constant(n, 0.05);
      o.limits.m_acceleration = Eigen::VectorXd::Constant(n, 0.1);
    }
  }
  o.library = Resolve(base_dir, s.String("library"));
  o.roadmap = s.Has("roadmap") ? Resolve(base_dir, s.String("roadmap")) : o.library + ".roadmap";
  if (s.Has("workspace_roadmap")) {
    o.workspace_roadmap = Resolve(base_dir, s.String("workspace_roadmap"));
  }
  o.build_missing_library = s.Bool("build_missing_library", false);
  if (s.Has("budget")) {
    const Section b(s.Get("budget"), s.Field("budget"),
                    {"max_collision_checks", "max_nodes", "max_new_nodes", "max_new_edges"});
    auto count = [&](const char* key, long long least, std::size_t* value) {
      if (b.Has(key)) *value = static_cast<std::size_t>(b.Integer(key, 0, least, 1000000000));
    };
    count("max_collision_checks", 1, &o.budget.max_collision_checks);
    count("max_nodes", 2, &o.budget.max_nodes);
    count("max_new_nodes", 1, &o.budget.max_new_nodes);
    count("max_new_edges", 1, &o.budget.max_new_edges);
  }
  const std::size_t memory_mb =
      o.budget.max_memory_bytes > 0 ? o.budget.max_memory_bytes >> 20 : kDefaultMaxMemoryMb;
  o.budget.max_memory_bytes = static_cast<std::size_t>(s.Integer(
                                  "max_memory_mb", static_cast<long long>(memory_mb), 16, 1 << 20))
                              << 20;
  o.ros2 = ParseRos2Outputs(s, o.id, o.spec.constraints.size() + 6);
  if (s.Has("clearance")) o.clearance = s.Number("clearance", 0.0, 0.0, 10.0);
  if (s.Has("unknown_space")) {
    const std::string v = s.String("unknown_space");
    if (v != "occupied" && v != "free") {
      Refuse(s.Field("unknown_space"), "must be occupied or free, got '" + v + "'");
    }
    o.unknown_is_occupied = v == "occupied";
  }
  return o;
}

}  // namespace

const ObjectConfig* ServiceConfig::FindObject(const std::string& id) const {
  for (const ObjectConfig& o : objects) {
    if (o.id == id) {
      return &o;
    }
  }
  return nullptr;
}

const char* LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "info";
}

ServiceConfig ParseServiceConfig(const std::string& yaml_text, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    Refuse("yaml", e.what());
  }
  const Section top(root, "",
                    {"dds", "objects", "workspace", "workers", "limits", "map_limits",
                     "status_period_s", "log_level", "ros2", "security", "ha"});
  ServiceConfig c;

  const Section dds(top.Get("dds"), "dds",
                    {"domain_id", "liveliness_lease_s", "map_durability", "profile"});
  c.liveliness_lease_s = dds.Number("liveliness_lease_s", 1.0, 0.05, 3600.0);
  c.domain_id = static_cast<std::uint32_t>(dds.Integer("domain_id", 0, 0, kMaxDomainId));
  c.profile = Resolve(base_dir, dds.String("profile"));
  if (!fs::is_regular_file(c.profile)) {
    Refuse("dds.profile", "no such file: " + c.profile);
  }
  const std::string durability = dds.String("map_durability", "transient_local");
  if (durability == "transient_local") {
    c.map_durability = MapDurability::kTransientLocal;
  } else if (durability == "volatile") {
    c.map_durability = MapDurability::kVolatile;
  } else {
    Refuse("dds.map_durability",
           "must be transient_local (maps latched by their publisher, e.g. octomap_server with "
           "latch: true) or volatile (latch: false), got '" +
               durability + "'");
  }

  const Section ws(top.Get("workspace"), "workspace", {"min", "max"});
  c.workspace.min = ws.Point("min");
  c.workspace.max = ws.Point("max");
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(c.workspace.min[i] < c.workspace.max[i])) {
      Refuse("workspace", "min must be below max on every axis (axis " + std::to_string(i) + ": " +
                              Shown(c.workspace.min[i]) + " >= " + Shown(c.workspace.max[i]) + ")");
    }
  }

  const YAML::Node objects = top.Get("objects");
  if (!objects.IsSequence() || objects.size() == 0) {
    Refuse("objects", "must be a non-empty list of objects");
  }
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string name = "objects[" + std::to_string(i) + "]";
    ObjectConfig o = ParseObject(objects[i], name, base_dir, c.workspace);
    if (c.FindObject(o.id) != nullptr) {
      Refuse(name + ".id", "'" + o.id + "' is used twice");
    }
    for (const std::string* topic :
         {&o.ros2.joint_trajectory_topic, &o.ros2.actuator_trajectory_topic}) {
      bool taken = *topic == "rt/deformd/joint_trajectory" || *topic == "rt/deformd/trajectory" ||
                   *topic == "rt/deformd/status";
      for (const ObjectConfig& other : c.objects) {
        taken = taken || *topic == other.ros2.joint_trajectory_topic ||
                *topic == other.ros2.actuator_trajectory_topic;
      }
      if (taken) {
        Refuse(name + ".ros2", "topic " + topic->substr(2) + " is already used by deformd");
      }
    }
    c.objects.push_back(std::move(o));
  }

  c.workers = static_cast<int>(top.Integer("workers", 1, 1, 256));

  if (top.Has("limits")) {
    const Section lim(top.Get("limits"), "limits",
                      {"request_queue", "max_streams", "min_stream_rate_hz", "max_stream_rate_hz",
                       "max_deadline_s"});
    c.request_queue = static_cast<std::size_t>(lim.Integer("request_queue", 16, 1, 10000));
    c.max_streams = static_cast<std::size_t>(lim.Integer("max_streams", 8, 1, 1000));
    c.min_stream_rate_hz = lim.Number("min_stream_rate_hz", 1.0, 0.001, 100000.0);
    c.max_stream_rate_hz = lim.Number("max_stream_rate_hz", 1000.0, 0.001, 100000.0);
    if (c.min_stream_rate_hz > c.max_stream_rate_hz) {
      Refuse("limits.min_stream_rate_hz", "must not exceed limits.max_stream_rate_hz (" +
                                              Shown(c.min_stream_rate_hz) + " > " +
                                              Shown(c.max_stream_rate_hz) + ")");
    }
    c.max_deadline_s = lim.Number("max_deadline_s", 60.0, 0.001, 86400.0);
  }
  if (top.Has("map_limits")) {
    const Section ml(top.Get("map_limits"), "map_limits",
                     {"max_message_mb", "max_memory_mb", "max_nodes", "max_occupied_leaves",
                      "max_occupied_volume_m3", "workspace_margin_m"});
    MapLimits& m = c.map_limits;
    m.max_message_bytes = static_cast<std::size_t>(ml.Integer("max_message_mb", 64, 1, 4096)) << 20;
    m.max_memory_bytes = static_cast<std::size_t>(ml.Integer("max_memory_mb", 160, 1, 65536)) << 20;
    m.max_nodes = static_cast<std::size_t>(ml.Integer("max_nodes", 4000000, 1, 1000000000));
    m.max_occupied_leaves =
        static_cast<std::size_t>(ml.Integer("max_occupied_leaves", 2000000, 1, 1000000000));
    m.max_occupied_volume_m3 = ml.Number("max_occupied_volume_m3", 1000.0, 1e-9, 1e12);
    m.workspace_margin_m = ml.Number("workspace_margin_m", 0.25, 0.0, 100.0);
  }
  c.status_period_s = top.Number("status_period_s", 1.0, 0.01, 3600.0);
  // A participant announces itself every 3 s by Fast DDS's default (the deformd profiles keep
  // it), and a new one was seen to take up to that long to discover a running deformd.
  c.ha.peer_wait_s = c.status_period_s + 3.0;
  if (top.Has("ha")) {
    const Section ha(top.Get("ha"), "ha", {"ownership_strength", "peer_wait_s", "role"});
    const std::string role = ha.String("role", "none");
    if (role == "none") {
      if (ha.Has("ownership_strength")) {
        Refuse(ha.Field("ownership_strength"), "needs ha.role (primary or standby)");
      }
    } else if (role == "primary") {
      c.ha.role = HaRole::kPrimary;
    } else if (role == "standby") {
      c.ha.role = HaRole::kStandby;
    } else {
      Refuse(ha.Field("role"),
             "must be primary (the deformd whose replies and trajectories clients take), "
             "standby (takes over when the primary's liveliness lease runs out) or none, got '" +
                 role + "'");
    }
    if (c.ha.role != HaRole::kNone) {
      c.ha.ownership_strength = static_cast<std::uint32_t>(ha.Integer(
          "ownership_strength", c.ha.role == HaRole::kPrimary ? 100 : 10, 1, 2147483647));
    }
    c.ha.peer_wait_s = ha.Number("peer_wait_s", c.ha.peer_wait_s, 0.0, 600.0);
  }
  if (top.Has("ros2")) {
    const Section ros2(top.Get("ros2"), "ros2", {"node_name", "node_namespace"});
    c.ros2_node_name = ros2.String("node_name", c.ros2_node_name);
    if (c.ros2_node_name.find('/') != std::string::npos ||
        !IsAbsoluteRos2Name("/" + c.ros2_node_name)) {
      Refuse(ros2.Field("node_name"),
             "must be a ROS 2 node name (letters, digits and _, not "
             "starting with a digit), got '" +
                 c.ros2_node_name + "'");
    }
    c.ros2_node_namespace = ros2.String("node_namespace", c.ros2_node_namespace);
    if (c.ros2_node_namespace != "/" && !IsAbsoluteRos2Name(c.ros2_node_namespace)) {
      Refuse(ros2.Field("node_namespace"),
             "must be / or an absolute ROS 2 namespace such as /cell_1, got '" +
                 c.ros2_node_namespace + "'");
    }
  }
  c.log_level = ParseLogLevel(top, "log_level");
  if (top.Has("security")) {
    const Section sec(top.Get("security"), "security", {"enclave", "keystore", "strict"});
    c.security.keystore = Resolve(base_dir, sec.String("keystore"));
    c.security.enclave = sec.String("enclave", "/deformd");
    c.security.strict = sec.Bool("strict", true);
    try {
      FindEnclaveFiles(c.security.keystore, c.security.enclave);
    } catch (const std::runtime_error& e) {
      if (c.security.strict) {
        Refuse("security", e.what());
      }
    }
  }
  return c;
}

const char* HaRoleName(HaRole role) {
  switch (role) {
    case HaRole::kPrimary:
      return "primary";
    case HaRole::kStandby:
      return "standby";
    case HaRole::kNone:
      break;
  }
  return "";
}

ServiceConfig LoadServiceConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot read the configuration file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return ParseServiceConfig(text.str(), fs::absolute(path).parent_path().string());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace deformd::service
