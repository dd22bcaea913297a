#include "deformd/service/scenario_file.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "deformd/planner/roadmap/placement.h"
#include "deformd/service/object_file.h"

namespace deformd::service {
namespace {

using planner::Pose;

// Reads one YAML map, refusing keys it was not asked about, with error messages that name the
// full path of the field.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string path, const std::string& file)
      : node_(node), path_(std::move(path)), file_(file) {
    if (!node_.IsMap()) Fail(path_.empty() ? "the file" : path_, "expected a map of fields");
  }

  [[noreturn]] void Fail(const std::string& field, const std::string& why) const {
    throw std::runtime_error("scenario " + file_ + ": field '" + field + "': " + why);
  }
  std::string Name(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  bool Has(const std::string& key) {
    seen_.insert(key);
    return static_cast<bool>(node_[key]);
  }
  YAML::Node Get(const std::string& key) {
    seen_.insert(key);
    const YAML::Node n = node_[key];
    if (!n) Fail(Name(key), "missing");
    return n;
  }
  Fields Map(const std::string& key) { return Fields(Get(key), Name(key), file_); }

  double Number(const std::string& key) { return AsNumber(Get(key), Name(key)); }
  double Number(const std::string& key, double fallback) {
    return Has(key) ? Number(key) : fallback;
  }
  double Positive(const std::string& key, double fallback) {
    const double v = Number(key, fallback);
    if (!(v > 0.0)) Fail(Name(key), "must be positive, got " + ToText(v));
    return v;
  }
  int Count(const std::string& key, int fallback, int least) {
    if (!Has(key)) return fallback;
    const double v = Number(key);
    if (v != std::floor(v) || v < least || v > 1e9) {
      Fail(Name(key), "must be a whole number >= " + std::to_string(least) + ", got " + ToText(v));
    }
    return static_cast<int>(v);
  }
  std::string Text(const std::string& key) {
    const YAML::Node n = Get(key);
    if (!n.IsScalar()) Fail(Name(key), "expected text");
    return n.as<std::string>();
  }
  std::string Text(const std::string& key, const std::string& fallback) {
    return Has(key) ? Text(key) : fallback;
  }
  Eigen::VectorXd Numbers(const std::string& key, int size) {
    const YAML::Node n = Get(key);
    if (!n.IsSequence()) Fail(Name(key), "expected a list of numbers");
    if (size >= 0 && static_cast<int>(n.size()) != size) {
      Fail(Name(key), "expected " + std::to_string(size) + " value(s), got " + std::to_string(n.size()));
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i) {
      v[static_cast<Eigen::Index>(i)] = AsNumber(n[i], Name(key) + "[" + std::to_string(i) + "]");
    }
    return v;
  }
  Eigen::Vector3d Vector3(const std::string& key) { return Numbers(key, 3); }
  Eigen::Vector3d Vector3(const std::string& key, const Eigen::Vector3d& fallback) {
    return Has(key) ? Vector3(key) : fallback;
  }

  // Refuses every key that no one asked for: a misspelt field must not be silently ignored.
  void Done() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) Fail(Name(key), "unknown field");
    }
  }

  const std::string& file() const { return file_; }

 private:
  double AsNumber(const YAML::Node& n, const std::string& name) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      Fail(name, "expected a finite number");
    }
    return v;
  }
  static std::string ToText(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> seen_;
};

Pose ReadPose(Fields& f) {
  return planner::PoseFromXyzRpy(f.Vector3("xyz"), f.Vector3("rpy", Eigen::Vector3d::Zero()));
}

// `may_be_a_point`: the box may have max == min (the single placement of an object fixed to a
// base, §5.3); it never has max < min.
planner::Box3 ReadBox(Fields& f, bool may_be_a_point = false) {
  const Eigen::Vector3d lo = f.Vector3("min"), hi = f.Vector3("max");
  if (may_be_a_point) {
    if ((hi.array() < lo.array()).any()) f.Fail(f.Name("max"), "a max is below its min");
  } else if ((hi.array() <= lo.array()).any()) {
    f.Fail(f.Name("max"), "every max must exceed its min");
  }
  return planner::Box3(lo, hi);
}

ScenarioEnd ReadEnd(Fields f, int num_constraints) {
  ScenarioEnd end;
  end.m = f.Numbers("m", num_constraints);
  end.X_WO = ReadPose(f);
  f.Done();
  return end;
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error("scenario " + path + ": cannot be read (missing file or no permission)");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("scenario " + path + ": not valid YAML: " + e.what());
  }
  const std::string file = path;
  Fields top(root, "", file);
  Scenario s;
  s.file = path;
  s.name = top.Text("name");
  s.description = top.Text("description", "");

  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::string object = top.Text("object");
  s.object_file = (folder / object).lexically_normal().string();
  try {
    s.object = LoadObjectFile(s.object_file);
  } catch (const std::exception& e) {
    top.Fail("object", e.what());
  }
  const int nm = static_cast<int>(s.object.constraints.size());

  {
    Fields map = top.Map("map");
    s.resolution = map.Positive("resolution", 0.0);
    map.Done();
  }
  if (top.Has("obstacles")) {
    Fields obstacles = top.Map("obstacles");
    if (obstacles.Has("boxes")) {
      const YAML::Node boxes = obstacles.Get("boxes");
      if (!boxes.IsSequence()) obstacles.Fail("obstacles.boxes", "expected a list of boxes");
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        Fields b(boxes[i], "obstacles.boxes[" + std::to_string(i) + "]", file);
        b.Text("name", "");
        perception::BoxObstacle box;
        if (b.Has("min") || b.Has("max")) {
          const planner::Box3 aabb = ReadBox(b);
          box.size = aabb.sizes();
          box.X_WB = Pose::Identity();
          box.X_WB.translation() = aabb.center();
        } else {
          box.size = b.Vector3("size");
          if ((box.size.array() <= 0.0).any()) b.Fail(b.Name("size"), "every size must be positive");
          box.X_WB = ReadPose(b);
        }
        b.Done();
        s.obstacles.boxes.push_back(box);
      }
    }
    if (obstacles.Has("meshes")) {
      const YAML::Node meshes = obstacles.Get("meshes");
      if (!meshes.IsSequence()) obstacles.Fail("obstacles.meshes", "expected a list of meshes");
      for (std::size_t i = 0; i < meshes.size(); ++i) {
        Fields m(meshes[i], "obstacles.meshes[" + std::to_string(i) + "]", file);
        const std::string mesh_file = (folder / m.Text("file")).lexically_normal().string();
        const double scale = m.Positive("scale", 1.0);
        perception::MeshObstacle mesh;
        try {
          mesh.mesh = std::make_shared<const planner::Shape>(perception::LoadMesh(mesh_file, scale));
        } catch (const std::exception& e) {
          m.Fail(m.Name("file"), e.what());
        }
        mesh.X_WM = ReadPose(m);
        m.Done();
        s.obstacles.meshes.push_back(std::move(mesh));
      }
    }
    obstacles.Done();
  }
  {
    Fields w = top.Map("workspace");
    s.bounds.workspace = ReadBox(w);
    w.Done();
  }
  {
    Fields p = top.Map("placements");
    {
      Fields o = p.Map("origin");
      s.bounds.origin = ReadBox(o, /*may_be_a_point=*/true);
      o.Done();
    }
    s.bounds.rpy_min = p.Vector3("rpy_min", Eigen::Vector3d::Zero());
    s.bounds.rpy_max = p.Vector3("rpy_max", Eigen::Vector3d::Zero());
    if ((s.bounds.rpy_max.array() < s.bounds.rpy_min.array()).any()) {
      p.Fail("placements.rpy_max", "every maximum must be at least its minimum");
    }
    p.Done();
  }
  s.start = ReadEnd(top.Map("start"), nm);
  s.goal = ReadEnd(top.Map("goal"), nm);
  if (top.Has("planner")) {
    Fields p = top.Map("planner");
    planner::RoadmapOptions& r = s.roadmap;
    r.placements_per_deformation = p.Count("placements_per_deformation", r.placements_per_deformation, 1);
    r.neighbors = p.Count("neighbors", r.neighbors, 1);
    r.enhancement_nodes = p.Count("enhancement_nodes", r.enhancement_nodes, 0);
    r.walk_reflections = p.Count("walk_reflections", r.walk_reflections, 0);
    r.walk_steps = p.Count("walk_steps", r.walk_steps, 1);
    r.query_connections = p.Count("query_connections", r.query_connections, 1);
    r.shortcut_attempts = p.Count("shortcut_attempts", r.shortcut_attempts, 0);
    if (p.Has("check_step")) r.check_step = p.Positive("check_step", 0.0);
    if (p.Has("cell_size")) r.cell_size = p.Positive("cell_size", 0.0);
    s.seed = static_cast<std::uint64_t>(p.Count("seed", 1, 0));
    p.Done();
  }
  if (top.Has("library")) {
    Fields l = top.Map("library");
    s.library.samples = l.Count("samples", s.library.samples, 1);
    s.library.neighbors = l.Count("neighbors", s.library.neighbors, 1);
    s.library.max_step_displacement = l.Positive("max_step_displacement", s.library.max_step_displacement);
    s.library.seed = static_cast<std::uint64_t>(l.Count("seed", 1, 0));
    l.Done();
  }
  if (top.Has("budget")) {
    Fields b = top.Map("budget");
    s.budget.max_collision_checks =
        static_cast<std::size_t>(b.Count("max_collision_checks", 200000, 1));
    s.budget.max_nodes = static_cast<std::size_t>(b.Count("max_nodes", 100000, 2));
    b.Done();
  }
  s.limits.m_velocity = Eigen::VectorXd::Constant(nm, 0.05);
  s.limits.m_acceleration = Eigen::VectorXd::Constant(nm, 0.1);
  if (top.Has("limits")) {
    Fields l = top.Map("limits");
    if (l.Has("m_velocity")) s.limits.m_velocity = l.Numbers("m_velocity", nm);
    if (l.Has("m_acceleration")) s.limits.m_acceleration = l.Numbers("m_acceleration", nm);
    if (l.Has("placement_velocity")) s.limits.placement_velocity = l.Numbers("placement_velocity", 6);
    if (l.Has("placement_acceleration")) {
      s.limits.placement_acceleration = l.Numbers("placement_acceleration", 6);
    }
    s.sample_rate_hz = l.Positive("sample_rate_hz", s.sample_rate_hz);
    l.Done();
    for (const Eigen::VectorXd* v : {&s.limits.m_velocity, &s.limits.m_acceleration}) {
      if ((v->array() <= 0.0).any()) l.Fail("limits", "every velocity and acceleration limit must be positive");
    }
    if ((s.limits.placement_velocity.array() <= 0.0).any() ||
        (s.limits.placement_acceleration.array() <= 0.0).any()) {
      l.Fail("limits", "every velocity and acceleration limit must be positive");
    }
  }
  top.Done();
  return s;
}

}  // namespace deformd::service
