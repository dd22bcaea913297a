// soak_bench: `deformd serve` as a child process for a bounded time (20 minutes by default) while
// N clients (threads, each its own DDS participant) send plan requests back to back and a map
// publisher sends the scenario's map with small random boxes every few seconds, every k-th map a
// hostile one (tests/support/hostile_maps.h), held until deformd's log says what became of it so
// that none is replaced unseen. Requests take turns: the scenario's start to goal and back, random
// placements (2 s), a goal in an obstacle, a constraint out of range. deformd's VmRSS and VmHWM
// (/proc/<pid>/status) are sampled every second, its heartbeat's roadmap figures as they come. It
// reports requests sent and replies received by status, lost replies (no reply by the deadline plus
// a margin), maps sent, accepted and refused (deformd's log), resident memory over the run after a
// warm-up, and whether deformd still answers and stops cleanly at the end. A plain program with
// tables, not Google Benchmark; loopback profiles only (deploy/fastdds/).
//   soak_bench [--scenario FILE] [--minutes M] [--clients N] [--map-period-s S]
//              [--hostile-every K] [--domain D] [--json FILE] ...   (--help lists every option)
// Exit code 0 only when no reply was lost, deformd never died, answered at the end and stopped
// with exit code 0.
#include <octomap/OcTree.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/planner/roadmap/placement.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "deformd/service/trajectory_stream.h"
#include "domain_ids.h"
#include "hostile_maps.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using planner::Box3;
using planner::Pose;
using std::chrono::milliseconds;

constexpr milliseconds kSafety{60000};  // Waits that are not measured: a safety net only.

struct Options {
  std::string scenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml";
  std::string library;  // empty: the scenario's cached library (built when missing).
  std::string profile = DEFORMD_SOURCE_DIR "/deploy/fastdds/udp_loopback.xml";
  std::string deformd = DEFORMD_BIN;
  std::uint32_t domain = testing::kSoakBench;
  double minutes = 20.0;
  int clients = 5;
  double map_period_s = 2.0;
  int hostile_every = 10;
  double warmup_s = 60.0;
  double margin_s = 10.0;
  double deadline_s = 10.0;
  int workers = 2;
  std::uint64_t seed = 1;
  std::string json;
  std::string keep;  // folder for deformd's config and log; empty: a temporary one, removed.
};

double Since(Clock::time_point t0, Clock::time_point t) {
  return std::chrono::duration<double>(t - t0).count();
}

// kB of a "VmRSS:" / "VmHWM:" line of /proc/<pid>/status, in MB; negative when unreadable.
double StatusMb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      std::istringstream s(line.substr(key.size() + 1));
      double kb = 0.0;
      s >> kb;
      return kb / 1024.0;
    }
  }
  return -1.0;
}

std::vector<double> Values(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// The kinds of request every client sends in turn, with what is expected of each.
enum class Kind { kScenario, kReverse, kRandom, kBlockedGoal, kInvalid };
constexpr Kind kKinds[] = {Kind::kScenario, Kind::kReverse, Kind::kRandom, Kind::kBlockedGoal,
                           Kind::kInvalid};
constexpr int kNumKinds = 5;

const char* KindName(Kind k) {
  switch (k) {
    case Kind::kScenario:
      return "scenario start -> goal";
    case Kind::kReverse:
      return "scenario goal -> start";
    case Kind::kRandom:
      return "random placements, 2 s";
    case Kind::kBlockedGoal:
      return "goal in an obstacle";
    case Kind::kInvalid:
      return "goal constraint out of range";
  }
  return "?";
}

// Plan requests of the scenario's object ("plate"), each kind in its terms.
class RequestMaker {
 public:
  RequestMaker(const Scenario& scenario, const perception::OccupancyMap& map, double deadline_s)
      : scenario_(scenario), deadline_s_(deadline_s) {
    // The occupied voxel inside the workspace nearest the scenario's goal: a goal there collides.
    const Box3& ws = scenario.bounds.workspace;
    const octomap::OcTree& tree = map.octree();
    const octomap::point3d lo(static_cast<float>(ws.min().x()), static_cast<float>(ws.min().y()),
                              static_cast<float>(ws.min().z()));
    const octomap::point3d hi(static_cast<float>(ws.max().x()), static_cast<float>(ws.max().y()),
                              static_cast<float>(ws.max().z()));
    for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
      const Eigen::Vector3d p(it.getX(), it.getY(), it.getZ());
      const Eigen::Vector3d goal = scenario.goal.X_WO.translation();
      if (tree.isNodeOccupied(*it) &&
          (!blocked_goal_ || (p - goal).norm() < (*blocked_goal_ - goal).norm())) {
        blocked_goal_ = p;
      }
    }
    if (!blocked_goal_) {
      throw std::runtime_error("the scenario's map has no occupied voxel inside its workspace");
    }
  }

  deformd::srv::Plan_Request Make(Kind kind, std::mt19937_64& rng) const {
    const Scenario& s = scenario_;
    deformd::srv::Plan_Request r;
    r.object_id("plate");
    r.stream_rate_hz(s.sample_rate_hz);
    r.velocity_scaling(1.0);
    r.acceleration_scaling(1.0);
    r.deadline_s(deadline_s_);
    r.start_constraint(Values(s.start.m));
    r.start_pose(PoseMessage(s.start.X_WO));
    r.goal_constraint(Values(s.goal.m));
    r.goal_pose(PoseMessage(s.goal.X_WO));
    switch (kind) {
      case Kind::kScenario:
        break;
      case Kind::kReverse:
        r.start_constraint(Values(s.goal.m));
        r.start_pose(PoseMessage(s.goal.X_WO));
        r.goal_constraint(Values(s.start.m));
        r.goal_pose(PoseMessage(s.start.X_WO));
        break;
      case Kind::kRandom: {
        const Eigen::Vector3d rpy = s.bounds.rpy_min;
        r.start_pose(PoseMessage(planner::PoseFromXyzRpy(s.bounds.SampleOrigin(rng), rpy)));
        r.goal_pose(PoseMessage(planner::PoseFromXyzRpy(s.bounds.SampleOrigin(rng), rpy)));
        r.deadline_s(2.0);
        break;
      }
      case Kind::kBlockedGoal: {
        Pose X = s.goal.X_WO;
        X.translation() = *blocked_goal_;
        r.goal_pose(PoseMessage(X));
        break;
      }
      case Kind::kInvalid: {
        std::vector<double> m = Values(s.goal.m);
        m[0] = 1e3;
        r.goal_constraint(m);
        break;
      }
    }
    return r;
  }

 private:
  const Scenario& scenario_;
  double deadline_s_;
  std::optional<Eigen::Vector3d> blocked_goal_;
};

// The maps the publisher sends: the scenario's map with 1-3 random boxes of 2-4 voxels a side
// inside its workspace, or, every hostile_every-th, the next of the hostile maps in turn.
struct MapToSend {
  std::string kind;  // "scenario + boxes", or the hostile map's name.
  octomap_msgs::msg::Octomap message;
};

class MapMaker {
 public:
  /// Boxes are drawn in the scenario's workspace, none meeting `keep_out` (the object at the
  /// scenario's start and goal), so that a change may block the way but never an end.
  MapMaker(const Scenario& scenario, const perception::OccupancyMap& base,
           std::vector<Box3> keep_out)
      : scenario_(scenario), base_(base), keep_out_(std::move(keep_out)) {
    truncated_ = testing::Truncated(perception::EncodeOctomapBinary(base));
  }

  static std::vector<std::string> HostileKinds() {
    return {"AA AA root",        "00 00 root alone", "far 20 m block",
            "1 MB random bytes", "truncated map",    "49.5 million free nodes"};
  }

  MapToSend Hostile(int index, std::mt19937_64& rng) const {
    const std::vector<std::string> kinds = HostileKinds();
    const std::string& kind = kinds[static_cast<std::size_t>(index) % kinds.size()];
    const double res = base_.resolution();
    std::string bytes;
    double resolution = res;
    switch (static_cast<std::size_t>(index) % kinds.size()) {
      case 0:
        bytes = testing::EightOccupiedRootChildren();
        break;
      case 1:
        bytes = testing::RootAlone();
        break;
      case 2:
        bytes = testing::FarBlock();
        break;
      case 3:
        bytes = testing::RandomBytes(std::size_t{1} << 20, rng());
        break;
      case 4:
        bytes = truncated_;
        break;
      default:
        if (free_nodes_.empty()) free_nodes_ = testing::FortyNineMillionFreeNodes();
        bytes = free_nodes_;
        resolution = 0.05;
        break;
    }
    return {kind, testing::BinaryMapMessage(bytes, resolution)};
  }

  MapToSend Changed(std::mt19937_64& rng) const {
    auto tree = std::make_shared<octomap::OcTree>(base_.octree());
    const double res = tree->getResolution();
    const Box3& ws = scenario_.bounds.workspace;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<int> boxes(1, 3), side(2, 4);
    const float occupied = tree->getClampingThresMaxLog();
    const int n = boxes(rng);
    for (int b = 0; b < n; ++b) {
      Eigen::Array3i lo, size;
      for (int tries = 0;; ++tries) {
        Eigen::Vector3d c;
        for (int i = 0; i < 3; ++i) c[i] = ws.min()[i] + unit(rng) * ws.sizes()[i];
        lo = (c.array() / res).floor().cast<int>();
        size = Eigen::Array3i(side(rng), side(rng), side(rng));
        const Box3 box(lo.cast<double>().matrix() * res, (lo + size).cast<double>().matrix() * res);
        if (std::none_of(keep_out_.begin(), keep_out_.end(),
                         [&](const Box3& k) { return k.intersects(box); })) {
          break;
        }
        if (tries == 10000) throw std::runtime_error("no room for a box beside the start and goal");
      }
      for (int x = lo.x(); x < lo.x() + size.x(); ++x) {
        for (int y = lo.y(); y < lo.y() + size.y(); ++y) {
          for (int z = lo.z(); z < lo.z() + size.z(); ++z) {
            tree->setNodeValue(octomap::point3d(static_cast<float>((x + 0.5) * res),
                                                static_cast<float>((y + 0.5) * res),
                                                static_cast<float>((z + 0.5) * res)),
                               occupied, true);
          }
        }
      }
    }
    tree->updateInnerOccupancy();
    const perception::OccupancyMap map(tree, "OcTree");
    return {"scenario + " + std::to_string(n) + " box" + (n > 1 ? "es" : ""),
            testing::BinaryMapMessage(perception::EncodeOctomapBinary(map), res)};
  }

  MapToSend Base() const {
    return {"scenario",
            testing::BinaryMapMessage(perception::EncodeOctomapBinary(base_), base_.resolution())};
  }

 private:
  const Scenario& scenario_;
  const perception::OccupancyMap& base_;
  std::vector<Box3> keep_out_;
  std::string truncated_;
  mutable std::string free_nodes_;
};

// The box in W the object takes at `end` (its library deformation nearest end.m), grown by `grow`.
Box3 ShapeBox(const planner::DeformationLibrary& library, const ScenarioEnd& end, double grow) {
  const planner::Deformation* nearest = nullptr;
  for (const planner::Deformation& d : library.deformations()) {
    if (!nearest || (d.m - end.m).norm() < (nearest->m - end.m).norm()) nearest = &d;
  }
  Box3 box;
  if (nearest == nullptr) return box;
  for (const Eigen::Vector3d& p : nearest->shape.vertices) box.extend(end.X_WO * p);
  for (const Eigen::Vector3d& p : nearest->shape.samples) box.extend(end.X_WO * p);
  box.min().array() -= grow;
  box.max().array() += grow;
  return box;
}

const char* StatusName(int status) {
  return service::PlanStatusName(static_cast<deformd::srv::PlanStatus>(status));
}

constexpr int kLost = -1;

struct Reply {
  double t = 0.0;        // s since the start of the run, when the request was sent.
  double seconds = 0.0;  // until its reply (or until the client gave up on it).
  double deadline_s = 0.0;
  Kind kind = Kind::kScenario;
  int status = kLost;
};

struct SentMap {
  double t = 0.0;
  std::string kind;
  std::size_t bytes = 0;
  bool acknowledged = false;
  double seconds = 0.0;  // until deformd's reader acknowledged it.
  // Hostile maps only: what deformd's log said of it ("accepted" or "refused: why"), and when.
  std::string outcome;
  double seen_s = 0.0;  // s from sending to the log line.
};

struct MemorySample {
  double t = 0.0;
  double rss_mb = 0.0, hwm_mb = 0.0;
};

// What deformd's heartbeat said: its roadmap's size and memory estimate (bounded by the object's
// max_memory_mb), beside which the resident memory is read.
struct Heartbeat {
  double t = 0.0;
  std::uint32_t roadmap_nodes = 0;
  double roadmap_mb = 0.0, bound_mb = 0.0;
  std::uint64_t map_version = 0;
};

// What the threads of a run record, under one lock.
struct Record {
  std::mutex mutex;
  std::vector<Reply> replies;
  std::vector<SentMap> maps;
  std::vector<MemorySample> memory;
  std::vector<Heartbeat> heartbeats;
  std::map<std::string, std::string> first_message;  // "<kind>: <status>" -> its message
  std::atomic<bool> deformd_died{false};
  std::vector<std::string> errors;
};

// The newest heartbeat: the queued ones drained, then the next.
std::optional<deformd::msg::ServiceStatus> LatestStatus(Client& client) {
  std::optional<deformd::msg::ServiceStatus> last;
  while (auto s = client.WaitForStatus(milliseconds(0))) last = std::move(s);
  if (auto s = client.WaitForStatus(milliseconds(5000))) last = std::move(s);
  return last;
}

bool IsMapLine(const std::string& line) {
  return (line.find("deformd: map version ") != std::string::npos &&
          line.find(" accepted") != std::string::npos) ||
         line.find("map rejected") != std::string::npos ||
         line.find("map update failed") != std::string::npos;
}

// deformd's log as it grows: the map lines (accepted, refused, failed) appended since last read.
class LogTail {
 public:
  explicit LogTail(std::string path) : path_(std::move(path)) {}

  std::vector<std::string> NewMapLines() {
    std::vector<std::string> out;
    std::ifstream in(path_);
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string line;
    while (std::getline(in, line) && !in.eof()) {  // a last line without its newline: next time
      offset_ += line.size() + 1;
      if (IsMapLine(line)) out.push_back(line);
    }
    return out;
  }

 private:
  std::string path_;
  std::size_t offset_ = 0;
};

// What a map line says of a hostile map of `bytes` bytes: "accepted", "refused: why", "failed:
// why"; empty when the line is about another map (the real maps are accepted, and are larger).
std::string HostileOutcome(const std::string& line, std::size_t bytes) {
  const auto tail = [&](const char* after) {
    const auto at = line.find(after);
    std::string why = at == std::string::npos ? line : line.substr(at + std::strlen(after));
    return why.size() > 150 ? why.substr(0, 150) + "..." : why;
  };
  if (line.find("map rejected") != std::string::npos) return "refused: " + tail("in force: ");
  if (line.find("map update failed") != std::string::npos) return "failed: " + tail("failed: ");
  if (line.find(", " + std::to_string(bytes) + " bytes;") != std::string::npos) return "accepted";
  return "";
}

struct LogCounts {
  int accepted = 0, refused = 0, failed = 0, errors = 0;
};

LogCounts CountLog(const std::string& log) {
  LogCounts c;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("deformd: map version ") != std::string::npos &&
        line.find(" accepted") != std::string::npos) {
      ++c.accepted;
    }
    if (line.find("map rejected") != std::string::npos) ++c.refused;
    if (line.find("map update failed") != std::string::npos) ++c.failed;
    if (line.find("[error]") != std::string::npos || line.find("[critical]") != std::string::npos) {
      ++c.errors;
    }
  }
  return c;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

int Run(const Options& o) {
  const auto wall_start = std::chrono::system_clock::now();
  LoadProfiles(o.profile);
  const Scenario scenario = LoadScenario(o.scenario);
  const ScenarioLibrary library = ObtainLibrary(
      scenario, o.library.empty() ? std::nullopt : std::optional<std::string>(o.library));
  const perception::OccupancyMap base = ScenarioMap(scenario);
  const RequestMaker requests(scenario, base, o.deadline_s);
  const double grow = 2 * base.resolution() + scenario.clearance.value_or(base.resolution());
  const MapMaker maps(scenario, base,
                      {ShapeBox(*library.library, scenario.start, grow),
                       ShapeBox(*library.library, scenario.goal, grow)});

  const bool keep = !o.keep.empty();
  const fs::path dir =
      keep ? fs::path(o.keep)
           : fs::temp_directory_path() / ("soak_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string config = (dir / "deformd.yaml").string();
  const std::string log_path = (dir / "deformd.log").string();
  const std::string roadmap = (dir / "plate.roadmap").string();
  fs::remove(roadmap);
  fs::remove(roadmap + ".bt");
  {
    Box3 ws = scenario.bounds.workspace;
    ws.min().array() -= 0.5;
    ws.max().array() += 0.5;
    std::ofstream out(config);
    out << "dds: {domain_id: " << o.domain << ", profile: " << fs::absolute(o.profile).string()
        << "}\n"
        << "objects:\n"
        << "  - id: plate\n"
        << "    scenario: " << fs::absolute(o.scenario).string() << "\n"
        << "    library: " << fs::absolute(library.path).string() << "\n"
        << "    roadmap: " << roadmap << "\n"
        << "workspace: {min: [" << ws.min().x() << ", " << ws.min().y() << ", " << ws.min().z()
        << "], max: [" << ws.max().x() << ", " << ws.max().y() << ", " << ws.max().z() << "]}\n"
        << "workers: " << o.workers << "\n"
        << "status_period_s: 1\n";
  }
  std::cerr << "soak_bench: " << scenario.name << ", deformd on domain " << o.domain << ", "
            << o.clients << " clients, a map every " << o.map_period_s << " s (1 in "
            << o.hostile_every << " hostile), " << o.minutes << " min; files in " << dir << "\n";
  testing::ChildProcess deformd({o.deformd, "serve", "--config", config}, log_path,
                                log_path + ".err");
  const pid_t pid = deformd.pid();

  Record record;
  Client publisher(o.profile, o.domain);
  if (!publisher.WaitForService(kSafety)) {
    std::cerr << "soak_bench: deformd did not serve within " << kSafety.count() / 1000
              << " s: " << testing::ReadFile(log_path) << testing::ReadFile(log_path + ".err");
    return 2;
  }
  if (!publisher.PublishMap(maps.Base().message, 1, kSafety)) {
    std::cerr << "soak_bench: the first map was not acknowledged\n";
    return 2;
  }
  const auto status0 = [&] {
    std::optional<deformd::msg::ServiceStatus> s;
    const auto until = Clock::now() + kSafety;
    while (Clock::now() < until && !(s && s->has_map())) s = publisher.WaitForStatus(kSafety);
    return s;
  }();
  if (!status0 || !status0->has_map()) {
    std::cerr << "soak_bench: deformd took no map\n";
    return 2;
  }

  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(60.0 * o.minutes));
  std::atomic<bool> stop{false};

  std::thread sampler([&] {
    for (int k = 0; !stop; ++k) {
      std::this_thread::sleep_until(t0 + std::chrono::seconds(k));
      const double rss = StatusMb(pid, "VmRSS"), hwm = StatusMb(pid, "VmHWM");
      if (rss < 0) {
        record.deformd_died = true;
        return;
      }
      std::lock_guard<std::mutex> lock(record.mutex);
      record.memory.push_back({Since(t0, Clock::now()), rss, hwm});
    }
  });

  std::thread watcher([&] {
    try {
      Client watch(o.profile, o.domain);
      while (!stop) {
        const auto s = watch.WaitForStatus(milliseconds(2000));
        if (!s || s->objects().empty()) continue;
        Heartbeat h;
        h.t = Since(t0, Clock::now());
        h.roadmap_nodes = s->objects()[0].roadmap_nodes();
        h.roadmap_mb = s->objects()[0].memory_bytes() / 1048576.0;
        h.bound_mb = s->objects()[0].max_memory_bytes() / 1048576.0;
        h.map_version = s->map_version();
        std::lock_guard<std::mutex> lock(record.mutex);
        record.heartbeats.push_back(h);
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(record.mutex);
      record.errors.push_back(std::string("heartbeat watcher: ") + e.what());
    }
  });

  std::thread map_thread([&] {
    std::mt19937_64 rng(o.seed * 7919 + 1);
    LogTail tail(log_path);
    int hostile = 0;
    for (int k = 1; Clock::now() < end && !record.deformd_died; ++k) {
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(k * o.map_period_s)));
      if (Clock::now() >= end) break;
      const bool is_hostile = o.hostile_every > 0 && k % o.hostile_every == 0;
      const MapToSend m = is_hostile ? maps.Hostile(hostile++, rng) : maps.Changed(rng);
      SentMap sent;
      sent.t = Since(t0, Clock::now());
      sent.kind = m.kind;
      sent.bytes = m.message.data().size();
      tail.NewMapLines();  // what the log says from now on is about this map or later ones
      const auto before = Clock::now();
      sent.acknowledged = publisher.PublishMap(m.message, 1, kSafety);
      sent.seconds = Since(before, Clock::now());
      // A hostile map is seen through before the next map goes: none is replaced unseen by the
      // next real one while the map intake waits for a plan.
      const auto until = before + kSafety;
      while (is_hostile && sent.outcome.empty() && Clock::now() < until && !record.deformd_died) {
        for (const std::string& line : tail.NewMapLines()) {
          if (sent.outcome.empty()) sent.outcome = HostileOutcome(line, sent.bytes);
        }
        if (sent.outcome.empty()) std::this_thread::sleep_for(milliseconds(50));
      }
      sent.seen_s = Since(before, Clock::now());
      if (is_hostile && sent.outcome.empty()) sent.outcome = "not seen within the safety net";
      std::lock_guard<std::mutex> lock(record.mutex);
      record.maps.push_back(std::move(sent));
    }
  });

  std::vector<std::thread> clients;
  for (int c = 0; c < o.clients; ++c) {
    clients.emplace_back([&, c] {
      try {
        Client client(o.profile, o.domain);
        if (!client.WaitForService(kSafety)) {
          std::lock_guard<std::mutex> lock(record.mutex);
          record.errors.push_back("client " + std::to_string(c) + " never matched deformd");
          return;
        }
        std::mt19937_64 rng(o.seed * 1000003 + static_cast<std::uint64_t>(c));
        for (int i = c; Clock::now() < end && !record.deformd_died; ++i) {
          Reply r;
          r.kind = kKinds[i % kNumKinds];
          const deformd::srv::Plan_Request request = requests.Make(r.kind, rng);
          r.deadline_s = request.deadline_s();
          const auto sent = Clock::now();
          r.t = Since(t0, sent);
          const auto reply = client.Plan(
              request, milliseconds(static_cast<long>(1000 * (r.deadline_s + o.margin_s))));
          r.seconds = Since(sent, Clock::now());
          if (reply) r.status = reply->status();
          std::lock_guard<std::mutex> lock(record.mutex);
          record.replies.push_back(r);
          if (reply) {
            record.first_message.emplace(
                std::string(KindName(r.kind)) + ": " + StatusName(r.status), reply->message());
          }
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(record.mutex);
        record.errors.push_back("client " + std::to_string(c) + ": " + e.what());
      }
    });
  }
  for (auto& t : clients) t.join();
  map_thread.join();
  const double run_s = Since(t0, Clock::now());

  // At the end: is it alive, does it take a good map and answer the scenario's request?
  const bool alive_at_end = !deformd.Wait(milliseconds(0)).has_value() && !record.deformd_died;
  std::optional<deformd::srv::Plan_Response> final_reply;
  std::optional<deformd::msg::ServiceStatus> final_status;
  if (alive_at_end) {
    const auto before = LatestStatus(publisher);
    const std::uint64_t version = before ? before->map_version() : 0;
    publisher.PublishMap(maps.Base().message, 1, kSafety);
    const auto until = Clock::now() + kSafety;
    while (Clock::now() < until) {
      final_status = publisher.WaitForStatus(milliseconds(2000));
      if (final_status && final_status->map_version() > version) break;
    }
    std::mt19937_64 rng(o.seed);
    final_reply =
        publisher.Plan(requests.Make(Kind::kScenario, rng),
                       milliseconds(static_cast<long>(1000 * (o.deadline_s + o.margin_s))));
    final_status = LatestStatus(publisher);
  }
  stop = true;
  sampler.join();
  watcher.join();
  const auto term = Clock::now();
  deformd.Signal(SIGTERM);
  const std::optional<int> exit_code = deformd.Wait(kSafety);
  const double stop_s = Since(term, Clock::now());
  const std::string log = testing::ReadFile(log_path);
  const LogCounts counts = CountLog(log);

  // Figures.
  const double warmup = std::min(o.warmup_s, 0.25 * run_s);
  std::map<std::string, std::map<std::string, int>> by_kind;  // kind -> status -> count
  std::map<std::string, int> by_status;
  int lost = 0, late = 0;
  double max_over_deadline = -1e9, max_reply = 0.0;
  for (const Reply& r : record.replies) {
    const std::string status = r.status == kLost ? "LOST" : StatusName(r.status);
    ++by_kind[KindName(r.kind)][status];
    ++by_status[status];
    if (r.status == kLost) {
      ++lost;
    } else {
      max_over_deadline = std::max(max_over_deadline, r.seconds - r.deadline_s);
      max_reply = std::max(max_reply, r.seconds);
      late += r.seconds > r.deadline_s + 1.0 ? 1 : 0;
    }
  }
  struct MapTally {
    int sent = 0, acknowledged = 0;
    double max_seen_s = 0.0;
    std::map<std::string, int> outcomes;
  };
  std::map<std::string, MapTally> maps_by_kind;
  int maps_hostile = 0, maps_acked = 0;
  std::size_t max_map_bytes = 0;
  for (const SentMap& m : record.maps) {
    const bool changed = m.outcome.empty();
    MapTally& e = maps_by_kind[changed ? "scenario + 1-3 boxes" : m.kind];
    ++e.sent;
    e.acknowledged += m.acknowledged ? 1 : 0;
    if (!changed) {
      ++e.outcomes[m.outcome];
      e.max_seen_s = std::max(e.max_seen_s, m.seen_s);
    }
    maps_hostile += changed ? 0 : 1;
    maps_acked += m.acknowledged ? 1 : 0;
    max_map_bytes = std::max(max_map_bytes, m.bytes);
  }
  double rss_min = 1e18, rss_max = 0.0, hwm_end = 0.0, rss_first = 0.0, rss_last = 0.0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const MemorySample& s : record.memory) {
    hwm_end = std::max(hwm_end, s.hwm_mb);
    if (s.t < warmup) continue;
    if (n == 0) rss_first = s.rss_mb;
    rss_last = s.rss_mb;
    rss_min = std::min(rss_min, s.rss_mb);
    rss_max = std::max(rss_max, s.rss_mb);
    const double x = s.t / 60.0;
    sx += x, sy += s.rss_mb, sxx += x * x, sxy += x * s.rss_mb, ++n;
  }
  const double slope = n > 1 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0.0;  // MB/min
  const bool answered_at_end = final_reply.has_value();
  const bool ok = lost == 0 && alive_at_end && answered_at_end &&
                  exit_code == std::optional<int>(0) && record.errors.empty();

  // Tables.
  std::cout << "soak_bench: " << scenario.name << " (" << o.scenario << "), " << o.clients
            << " clients, deadline " << o.deadline_s << " s (random placements 2 s), margin "
            << o.margin_s << " s; a map every " << o.map_period_s << " s, 1 in " << o.hostile_every
            << " hostile; " << Fixed(run_s / 60.0, 1) << " min, warm-up " << Fixed(warmup, 0)
            << " s\n\n";
  std::cout << "| minute | requests | lost | maps sent | VmRSS min MB | VmRSS max MB | VmHWM MB | "
               "roadmap nodes | roadmap MB (estimate) |\n|---|---|---|---|---|---|---|---|---|\n";
  const int minutes = static_cast<int>(std::ceil(run_s / 60.0));
  for (int m = 0; m < minutes; ++m) {
    int req = 0, lo = 0, ms = 0;
    double mn = 1e18, mx = 0, hw = 0;
    for (const Reply& r : record.replies) {
      if (static_cast<int>(r.t / 60.0) != m) continue;
      ++req;
      lo += r.status == kLost ? 1 : 0;
    }
    for (const SentMap& s : record.maps) ms += static_cast<int>(s.t / 60.0) == m ? 1 : 0;
    for (const MemorySample& s : record.memory) {
      if (static_cast<int>(s.t / 60.0) != m) continue;
      mn = std::min(mn, s.rss_mb);
      mx = std::max(mx, s.rss_mb);
      hw = std::max(hw, s.hwm_mb);
    }
    const Heartbeat* last = nullptr;  // the minute's last heartbeat
    for (const Heartbeat& h : record.heartbeats) {
      if (static_cast<int>(h.t / 60.0) == m) last = &h;
    }
    std::cout << "| " << m + 1 << " | " << req << " | " << lo << " | " << ms << " | "
              << Fixed(mn, 1) << " | " << Fixed(mx, 1) << " | " << Fixed(hw, 1) << " | "
              << (last ? std::to_string(last->roadmap_nodes) : "") << " | "
              << (last ? Fixed(last->roadmap_mb, 1) + " of " + Fixed(last->bound_mb, 0) : "")
              << " |\n";
  }
  std::vector<std::string> statuses = {"SOLVED", "NO_PATH", "DEADLINE",          "INVALID_REQUEST",
                                       "NO_MAP", "BUSY",    "VALIDATION_FAILED", "INTERNAL",
                                       "LOST"};
  std::cout << "\n| request | sent";
  for (const auto& s : statuses) std::cout << " | " << s;
  std::cout << " |\n|---|---";
  for (std::size_t i = 0; i < statuses.size(); ++i) std::cout << "|---";
  std::cout << "|\n";
  for (Kind k : kKinds) {
    const auto& row = by_kind[KindName(k)];
    int sent = 0;
    for (const auto& [s, c] : row) sent += c;
    std::cout << "| " << KindName(k) << " | " << sent;
    for (const auto& s : statuses) {
      const auto it = row.find(s);
      std::cout << " | " << (it == row.end() ? 0 : it->second);
    }
    std::cout << " |\n";
  }
  std::cout << "\n| map | sent | acknowledged | deformd's log said | seen within s |\n"
               "|---|---|---|---|---|\n";
  for (const auto& [kind, e] : maps_by_kind) {
    std::string said;
    for (const auto& [outcome, count] : e.outcomes) {
      said += (said.empty() ? "" : "; ") + std::to_string(count) + "x " + outcome;
    }
    std::cout << "| " << kind << " | " << e.sent << " | " << e.acknowledged << " | "
              << (said.empty() ? "(see below)" : said) << " | "
              << (e.outcomes.empty() ? "" : Fixed(e.max_seen_s, 2)) << " |\n";
  }
  std::cout << "\nfirst reply of each kind and status:\n";
  for (const auto& [what, message] : record.first_message) {
    std::cout << "  " << what << ": "
              << (message.size() > 200 ? message.substr(0, 200) + "..." : message) << "\n";
  }
  std::cout << "\nrequests sent " << record.replies.size() << ", replies "
            << record.replies.size() - static_cast<std::size_t>(lost) << ", lost " << lost
            << "; slowest reply " << Fixed(max_reply, 2) << " s, at most "
            << Fixed(max_over_deadline, 2) << " s past its deadline (" << late
            << " more than 1 s past it)\n";
  std::cout << "maps sent " << record.maps.size() + 2 << " (the first, " << record.maps.size()
            << " during the run of which " << maps_hostile << " hostile, the last), acknowledged "
            << maps_acked + 2 << "; deformd's log: " << counts.accepted << " accepted, "
            << counts.refused << " refused, " << counts.failed << " failed, "
            << (record.maps.size() + 2) -
                   static_cast<std::size_t>(counts.accepted + counts.refused + counts.failed)
            << " replaced unseen by a newer one; largest " << Fixed(max_map_bytes / 1048576.0, 1)
            << " MB\n";
  std::cout << "deformd VmRSS after the warm-up: " << Fixed(rss_min, 1) << " - "
            << Fixed(rss_max, 1) << " MB (first " << Fixed(rss_first, 1) << ", last "
            << Fixed(rss_last, 1) << ", trend " << Fixed(slope, 3) << " MB/min over " << n
            << " samples); VmHWM " << Fixed(hwm_end, 1) << " MB\n";
  if (final_status) {
    std::cout << "deformd's heartbeat at the end: " << final_status->requests_received()
              << " requests received, " << final_status->replies_sent() << " replies sent, map "
              << "version " << final_status->map_version() << "\n";
  }
  std::cout << "deformd " << (alive_at_end ? "alive" : "DEAD") << " at the end; the scenario's "
            << "request then: " << (final_reply ? StatusName(final_reply->status()) : "NO REPLY")
            << "; SIGTERM -> exit "
            << (exit_code ? std::to_string(*exit_code) : std::string("none")) << " in "
            << Fixed(stop_s, 2) << " s; " << counts.errors << " error lines in its log\n";
  for (const auto& e : record.errors) std::cout << "error: " << e << "\n";
  std::cout << (ok ? "PASS" : "FAIL") << ": no lost reply, no crash, answering at the end\n";

  if (!o.json.empty()) {
    nlohmann::json j;
    j["scenario"] = scenario.name;
    j["started_utc"] = std::chrono::duration<double>(wall_start.time_since_epoch()).count();
    j["options"] = {{"minutes", o.minutes},
                    {"clients", o.clients},
                    {"map_period_s", o.map_period_s},
                    {"hostile_every", o.hostile_every},
                    {"deadline_s", o.deadline_s},
                    {"margin_s", o.margin_s},
                    {"warmup_s", warmup},
                    {"workers", o.workers}};
    j["requests"] = record.replies.size();
    j["lost"] = lost;
    j["by_status"] = by_status;
    j["by_kind"] = by_kind;
    j["max_reply_s"] = max_reply;
    j["max_past_deadline_s"] = max_over_deadline;
    j["replies_over_1s_past_deadline"] = late;
    j["first_message"] = record.first_message;
    nlohmann::json hostile = nlohmann::json::object();
    for (const auto& [kind, e] : maps_by_kind) {
      hostile[kind] = {{"sent", e.sent}, {"outcomes", e.outcomes}, {"max_seen_s", e.max_seen_s}};
    }
    j["maps_by_kind"] = hostile;
    j["maps"] = {{"sent", record.maps.size() + 2},
                 {"hostile", maps_hostile},
                 {"accepted", counts.accepted},
                 {"refused", counts.refused},
                 {"failed", counts.failed}};
    j["rss_mb"] = {{"min", rss_min},
                   {"max", rss_max},
                   {"first", rss_first},
                   {"last", rss_last},
                   {"trend_mb_per_min", slope}};
    j["vm_hwm_mb"] = hwm_end;
    nlohmann::json mem = nlohmann::json::array();
    for (const MemorySample& s : record.memory) mem.push_back({s.t, s.rss_mb, s.hwm_mb});
    j["memory"] = mem;
    nlohmann::json beats = nlohmann::json::array();
    for (const Heartbeat& h : record.heartbeats) {
      beats.push_back({h.t, h.roadmap_nodes, h.roadmap_mb, h.map_version});
    }
    j["heartbeats"] = beats;
    j["alive_at_end"] = alive_at_end;
    j["final_reply"] = final_reply ? StatusName(final_reply->status()) : "none";
    j["exit_code"] = exit_code ? *exit_code : -1000;
    j["stop_s"] = stop_s;
    j["pass"] = ok;
    std::ofstream(o.json) << j.dump(1) << "\n";
  }
  if (!keep && ok) fs::remove_all(dir);
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace deformd::service

int main(int argc, char** argv) {
  deformd::service::Options o;
  CLI::App app{
      "soak_bench: deformd as a child process under N clients and a map every few seconds (a "
      "tenth of them hostile) for a bounded time: lost replies, crashes, resident memory"};
  app.add_option("--scenario", o.scenario, "Scenario file whose object and map deformd serves")
      ->check(CLI::ExistingFile);
  app.add_option("--library", o.library, "Library file (default: the scenario's cached one)");
  app.add_option("--profile", o.profile, "Fast DDS profile (a loopback one of deploy/fastdds/)")
      ->check(CLI::ExistingFile);
  app.add_option("--deformd", o.deformd, "The deformd program")->check(CLI::ExistingFile);
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--minutes", o.minutes, "Length of the run, min (default 20)")
      ->check(CLI::Range(0.05, 1440.0));
  app.add_option("--clients", o.clients, "Client threads, each its own participant (default 5)")
      ->check(CLI::Range(1, 20));
  app.add_option("--map-period-s", o.map_period_s, "Seconds between maps (default 2)")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--hostile-every", o.hostile_every,
                 "Every k-th map is hostile (default 10; 0: none)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--warmup-s", o.warmup_s,
                 "Seconds left out of the memory range (default 60, at most a quarter of the run)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--margin-s", o.margin_s,
                 "A reply not there by its deadline plus this is lost (default 10)")
      ->check(CLI::Range(0.1, 600.0));
  app.add_option("--deadline-s", o.deadline_s, "Deadline of the scenario requests (default 10)")
      ->check(CLI::Range(0.01, 600.0));
  app.add_option("--workers", o.workers, "deformd's workers (default 2)")->check(CLI::Range(1, 16));
  app.add_option("--seed", o.seed, "Seed of the map changes and random requests (default 1)");
  app.add_option("--json", o.json, "Also write the figures (and every memory sample) as JSON");
  app.add_option("--keep", o.keep, "Keep deformd's config and log in this folder");
  CLI11_PARSE(app, argc, argv);
  try {
    return deformd::service::Run(o);
  } catch (const std::exception& e) {
    std::cerr << "soak_bench: " << e.what() << "\n";
    return 2;
  }
}
