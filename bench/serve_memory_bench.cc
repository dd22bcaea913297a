// serve_memory_bench: deformd's planning core (Planners, as `deformd serve` runs it, without the
// DDS layer) serving the steel plate and the cable on a real scan, through a run of requests of
// which a third cannot be solved: their goal lies inside a closed crate (a shell of occupied
// voxels, its inside marked free) added to the scan beyond its far end. Reports the process's
// peak resident memory (VmHWM, /proc/self/status) against 512 MB, each roadmap's memory estimate
// and bound, and the outcome of every third of the run. A plain program with a table, not a test.
//   serve_memory_bench [--map FILE.bt] [--plate-library F] [--cable-library F] [--requests N]
//                      [--deadline-s S] [--max-memory-mb MB] [--max-new-nodes N] [--json]
// Missing libraries are built first (200 plate samples, 120 cable samples without edge states).
#include <octomap/OcTree.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/deformation_set.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/config.h"
#include "deformd/service/object_file.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/planners.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using planner::Box3;
using planner::Pose;

constexpr double kLimitMb = 512.0;

struct Options {
  std::string map = DEFORMD_SOURCE_DIR "/data/octomap/geb079.bt";
  std::string plate_library;
  std::string cable_library;
  int requests = 100;
  double deadline_s = 5.0;
  int max_memory_mb = static_cast<int>(kDefaultMaxMemoryMb);
  long long max_new_nodes = 0;  // 0: the default budget.
  bool json = false;
  bool probe = false;
};

// kB of a "VmHWM:" / "VmRSS:" line of /proc/self/status, in MB.
double StatusMb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      std::istringstream s(line.substr(key.size() + 1));
      double kb = 0.0;
      s >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

// The scan with a closed crate beyond its far end in x: a one-voxel shell of occupied voxels
// around `inside`, every voxel inside it marked free (as a sensor would).
perception::OccupancyMap WithCrate(const perception::OccupancyMap& scan, const Box3& inside) {
  auto tree = std::make_shared<octomap::OcTree>(scan.octree());
  const double r = tree->getResolution();
  // Voxel by voxel (centres (k + 1/2) r): `inside` is snapped to the grid by the caller.
  const Eigen::Array3i lo = (inside.min().array() / r).round().cast<int>() - 1;
  const Eigen::Array3i hi = (inside.max().array() / r).round().cast<int>() + 1;
  for (int x = lo.x(); x < hi.x(); ++x) {
    for (int y = lo.y(); y < hi.y(); ++y) {
      for (int z = lo.z(); z < hi.z(); ++z) {
        const bool shell = x == lo.x() || y == lo.y() || z == lo.z() || x == hi.x() - 1 ||
                           y == hi.y() - 1 || z == hi.z() - 1;
        tree->updateNode(
            octomap::point3d(static_cast<float>((x + 0.5) * r), static_cast<float>((y + 0.5) * r),
                             static_cast<float>((z + 0.5) * r)),
            shell);
      }
    }
  }
  tree->updateInnerOccupancy();
  return perception::OccupancyMap(tree, "OcTree");
}

octomap_msgs::msg::Octomap Message(const perception::OccupancyMap& map) {
  const std::string bytes = perception::EncodeOctomapBinary(map);
  octomap_msgs::msg::Octomap m;
  m.binary(true);
  m.id("OcTree");
  m.resolution(map.resolution());
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

ObjectConfig Object(const std::string& id, const std::string& object_file,
                    const std::string& library, int samples, const Box3& workspace,
                    const Options& o) {
  ObjectConfig c;
  c.id = id;
  c.object_file = object_file;
  c.spec = LoadObjectFile(object_file);
  c.library = library;
  c.build_missing_library = true;
  c.library_options.samples = samples;
  c.library_options.keep_edge_states = c.spec.type != planner::ModelType::kElasticRod;
  c.roadmap = (fs::temp_directory_path() / ("serve_memory_bench-" + id + ".roadmap")).string();
  fs::remove(c.roadmap);
  fs::remove(c.roadmap + ".bt");
  c.bounds.workspace = workspace;
  c.bounds.origin = workspace;
  c.budget.max_memory_bytes = static_cast<std::size_t>(o.max_memory_mb) << 20;
  if (o.max_new_nodes > 0) c.budget.max_new_nodes = static_cast<std::size_t>(o.max_new_nodes);
  const auto n = static_cast<Eigen::Index>(c.spec.constraints.size());
  c.limits.m_velocity = Eigen::VectorXd::Constant(n, 0.05);
  c.limits.m_acceleration = Eigen::VectorXd::Constant(n, 0.1);
  return c;
}

struct Request {
  const ObjectConfig* object = nullptr;
  bool solvable = true;
  Eigen::VectorXd m;
  Pose start = Pose::Identity(), goal = Pose::Identity();
};

// Free placements of one library deformation of each object: starts anywhere in the scan, a
// solvable goal within 3 m of its start, an unsolvable one in the crate.
class RequestMaker {
 public:
  // `options`: the served objects' own (their clearance and unknown space), so that a start or
  // goal found free here is one deformd accepts.
  RequestMaker(const perception::OccupancyMap& map, const perception::SnapshotOptions& options,
               const Box3& scan, const Box3& workspace, const Box3& crate)
      : world_(perception::WorldSnapshot::Build(map, {}, options, nullptr)),
        checker_(world_, std::make_shared<perception::ShapeBvhCache>(std::size_t{32} << 20)),
        scan_(scan),
        workspace_(workspace),
        crate_(crate) {}

  std::vector<Request> Make(const ObjectConfig& object, int count, std::mt19937_64& rng) {
    const auto model = planner::MakeModel(object.spec);
    const planner::DeformationLibrary library =
        planner::DeformationLibrary::Load(object.library, model);
    // The deformation whose shape is flattest in z (its bounds' height): the easiest to place.
    std::size_t best = 0;
    double height = 1e9;
    for (std::size_t i = 0; i < library.num_deformations(); ++i) {
      const planner::Shape s = model->ComputeShape(library.deformations()[i].x);
      if (s.bounds.sizes().z() < height) {
        height = s.bounds.sizes().z();
        best = i;
      }
    }
    const Eigen::VectorXd m = library.deformations()[best].m;
    const planner::Shape shape = model->ComputeShape(library.deformations()[best].x);
    const std::uint64_t key = planner::NewShapeKeyBlock();
    auto free = [&](const Pose& X) {
      for (const auto& p : shape.vertices) {
        if (!workspace_.contains(X * p)) return false;
      }
      return !checker_.InCollision(key, shape, X);
    };
    std::uniform_real_distribution<double> unit(0.0, 1.0), yaw(-3.14159, 3.14159);
    auto sample = [&](const Box3& box) {
      Eigen::Vector3d p;
      for (int i = 0; i < 3; ++i) p[i] = box.min()[i] + unit(rng) * box.sizes()[i];
      return planner::PoseFromXyzRpy(p, Eigen::Vector3d::Zero());
    };
    auto find = [&](const Box3& box, const char* where) {
      for (int tries = 0; tries < 200000; ++tries) {
        const Pose X = sample(box);
        if (free(X)) return X;
      }
      throw std::runtime_error("no free placement of '" + object.id + "' found " + where);
    };
    const Box3 inside(scan_.min() + Eigen::Vector3d(0, 0, 0.3), scan_.max());
    const Box3 in_crate(crate_.min() + Eigen::Vector3d::Constant(0.02) - shape.bounds.min(),
                        crate_.max() - Eigen::Vector3d::Constant(0.02) - shape.bounds.max());
    // The crate is closed: the shape across each of its walls collides.
    for (int axis = 0; axis < 3; ++axis) {
      for (int side = 0; side < 2; ++side) {
        Eigen::Vector3d p = crate_.center() - shape.bounds.center();
        p[axis] =
            (side == 0 ? crate_.min()[axis] : crate_.max()[axis]) - shape.bounds.center()[axis];
        const Pose X = planner::PoseFromXyzRpy(p, Eigen::Vector3d::Zero());
        if (!checker_.InCollision(key, shape, X)) {
          std::ostringstream what;
          what << "the crate leaks: '" << object.id << "' across its wall "
               << "xyz"[axis] << (side == 0 ? " min" : " max") << " at " << p.transpose()
               << " is free";
          throw std::runtime_error(what.str());
        }
      }
    }
    std::vector<Request> out;
    for (int i = 0; i < count; ++i) {
      Request r;
      r.object = &object;
      r.m = m;
      r.solvable = i % 3 != 2;
      r.start = find(inside, "in the scan");
      if (r.solvable) {
        const Box3 near(r.start.translation() - Eigen::Vector3d(3, 3, 0.5),
                        r.start.translation() + Eigen::Vector3d(3, 3, 0.5));
        r.goal = find(near.intersection(inside), "near a start");
      } else {
        if (in_crate.isEmpty()) {
          throw std::runtime_error("'" + object.id + "' does not fit in the crate");
        }
        r.goal = find(in_crate, "in the crate");
      }
      out.push_back(r);
    }
    return out;
  }

 private:
  std::shared_ptr<const perception::WorldSnapshot> world_;
  perception::WorldCollisionChecker checker_;
  Box3 scan_, workspace_, crate_;
};

int Run(const Options& o) {
  perception::DecodeResult scan = perception::ReadOctomapFile(o.map);
  if (!scan.ok()) {
    std::cerr << "serve_memory_bench: " << o.map << ": " << scan.error << "\n";
    return 2;
  }
  const Box3 bounds = perception::ComputeMapStats(*scan.map).occupied_bounds;
  // The crate, 1 m beyond the scan's far end in x, on the voxel grid.
  const double res = scan.map->resolution();
  const Eigen::Vector3d c0 =
      (Eigen::Vector3d(bounds.max().x() + 1.0, bounds.center().y() - 0.7, bounds.min().z() + 0.3) /
       res)
          .array()
          .round()
          .matrix() *
      res;
  const Box3 crate(c0, c0 + Eigen::Vector3d(28, 18, 16) * res);  // 2.24 x 1.44 x 1.28 m
  const perception::OccupancyMap map = WithCrate(*scan.map, crate);
  Box3 workspace = bounds;
  workspace.extend(crate.max() + Eigen::Vector3d::Constant(0.5));

  const fs::path dir = fs::temp_directory_path();
  ServiceConfig config;
  config.objects.push_back(Object(
      "plate", DEFORMD_SOURCE_DIR "/deploy/objects/paper-steel-plate.yaml",
      o.plate_library.empty() ? (dir / "serve_memory_bench-plate.dlib").string() : o.plate_library,
      200, workspace, o));
  config.objects.push_back(Object(
      "cable", DEFORMD_SOURCE_DIR "/deploy/objects/cable.yaml",
      o.cable_library.empty() ? (dir / "serve_memory_bench-cable.dlib").string() : o.cable_library,
      120, workspace, o));
  std::ostringstream log;
  const double mb_start = StatusMb("VmHWM");
  std::vector<Request> requests;
  {
    // Planners builds a missing library; the requests need it loaded first.
    Planners builder(config, log);
  }
  {
    const ObjectConfig& plate = config.objects[0];
    const ObjectConfig& cable = config.objects[1];
    const perception::SnapshotOptions options = ClearanceOptions(
        plate.clearance, plate.unknown_is_occupied, plate.roadmap_options.check_step);
    if (!(ClearanceOptions(cable.clearance, cable.unknown_is_occupied,
                           cable.roadmap_options.check_step) == options)) {
      throw std::logic_error("the plate and the cable are served in different worlds");
    }
    RequestMaker maker(map, options, bounds, workspace, crate);
    std::mt19937_64 rng(1);
    const int per = (o.requests + 1) / 2;
    std::vector<Request> plates = maker.Make(plate, per, rng);
    std::vector<Request> cables = maker.Make(cable, o.requests - per, rng);
    for (int i = 0; i < o.requests; ++i) {
      requests.push_back(i % 2 == 0 ? plates[static_cast<std::size_t>(i / 2)]
                                    : cables[static_cast<std::size_t>(i / 2)]);
    }
  }
  const double mb_requests = StatusMb("VmHWM");
  if (o.probe) {
    // One crate request of each object in a roadmap of its own: a solved one must not validate.
    auto world = perception::WorldSnapshot::Build(map, {}, {}, nullptr);
    const perception::WorldCollisionChecker checker(world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    for (const ObjectConfig& c : config.objects) {
      const auto model = planner::MakeModel(c.spec);
      const planner::DeformationLibrary library =
          planner::DeformationLibrary::Load(c.library, model);
      planner::RoadmapPlanner roadmap(library, c.bounds, c.roadmap_options, map.resolution(), 1);
      for (const Request& r : requests) {
        if (r.object->id != c.id || r.solvable) continue;
        planner::PlanQuery q;
        q.start_m = q.goal_m = r.m;
        q.start_X_WO = r.start;
        q.goal_X_WO = r.goal;
        q.budget = c.budget;
        q.budget.deadline = Clock::now() + std::chrono::seconds(20);
        const planner::PlanResult res = roadmap.Plan(q, checker);
        std::cout << "probe " << c.id << ": " << res.message << "\n";
        if (res.solved()) {
          const planner::ValidationReport v =
              planner::ValidatePath(res.path, *model, checker, c.bounds.workspace);
          std::cout << "  validated: " << v.valid << " " << v.reason << "\n";
          std::cout << "  start " << r.start.translation().transpose() << " goal "
                    << r.goal.translation().transpose() << "\n";
          for (const auto& seg : res.path.segments) {
            std::cout << "   seg "
                      << (seg.kind == planner::PathSegment::Kind::kRigid ? "rigid" : "deform")
                      << " " << seg.states.front().X_WO.translation().transpose() << " -> "
                      << seg.states.back().X_WO.translation().transpose() << "\n";
          }
        }
        break;
      }
    }
    return 0;
  }

  const auto t0 = Clock::now();
  Planners planners(config, log);
  const double mb_loaded = StatusMb("VmHWM");
  const auto intake = planners.UpdateMap(Message(map));
  if (!intake.accepted) {
    std::cerr << "serve_memory_bench: the map was rejected: " << intake.error << "\n";
    return 2;
  }
  const double mb_map = StatusMb("VmHWM");

  struct Tally {
    int solved = 0, no_path = 0, deadline = 0, invalid = 0, other = 0;
    double seconds = 0.0;
    std::string first_refusal;  // the first reply that was not SOLVED, for the reader.
  };
  std::map<std::string, Tally> tally;  // "<object> solvable|crate"
  std::vector<nlohmann::json> rows;
  std::cout << "serve_memory_bench: " << o.map << " (+ crate), " << o.requests
            << " requests, deadline " << o.deadline_s << " s, max_memory_mb " << o.max_memory_mb
            << "\n\n";
  std::cout << "| after request | VmHWM MB | VmRSS MB | plate nodes | plate MB | cable nodes | "
               "cable MB |\n|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const Request& r = requests[i];
    ValidatedPlanRequest q;
    q.object = r.object;
    q.start_constraint = r.m;
    q.goal_constraint = r.m;
    q.X_WO_start = r.start;
    q.X_WO_goal = r.goal;
    q.deadline_s = o.deadline_s;
    q.stream_rate_hz = 50.0;
    const PlanOutcome out = planners.Plan(q, {"serve_memory_bench", Clock::now()});
    Tally& t = tally[r.object->id + (r.solvable ? " near" : " crate")];
    t.seconds += out.plan_time_s;
    if (out.status != deformd::srv::SOLVED && t.first_refusal.empty()) {
      t.first_refusal = out.message;
    }
    switch (out.status) {
      case deformd::srv::SOLVED:
        ++t.solved;
        break;
      case deformd::srv::NO_PATH:
        ++t.no_path;
        break;
      case deformd::srv::DEADLINE:
        ++t.deadline;
        break;
      case deformd::srv::INVALID_REQUEST:
        ++t.invalid;
        break;
      default:
        ++t.other;
        break;
    }
    if ((i + 1) % 10 == 0 || i + 1 == requests.size()) {
      const auto f = planners.object_figures();
      std::cout << "| " << i + 1 << " | " << std::fixed << std::setprecision(0) << StatusMb("VmHWM")
                << " | " << StatusMb("VmRSS") << " | " << f[0].roadmap_nodes << " | "
                << std::setprecision(1) << f[0].memory_bytes / 1048576.0 << " | "
                << f[1].roadmap_nodes << " | " << f[1].memory_bytes / 1048576.0 << " |\n";
      rows.push_back({{"requests", i + 1},
                      {"vm_hwm_mb", StatusMb("VmHWM")},
                      {"plate_nodes", f[0].roadmap_nodes},
                      {"plate_memory_bytes", f[0].memory_bytes},
                      {"cable_nodes", f[1].roadmap_nodes},
                      {"cable_memory_bytes", f[1].memory_bytes}});
    }
  }
  planners.SaveRoadmaps(log);
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double hwm = StatusMb("VmHWM");
  std::cout << "\n| requests | solved | no path | deadline | invalid | plan time s |\n"
               "|---|---|---|---|---|---|\n";
  nlohmann::json outcomes = nlohmann::json::object();
  std::ostringstream refusals;
  for (const auto& [what, t] : tally) {
    std::cout << "| " << what << " | " << t.solved << " | " << t.no_path << " | " << t.deadline
              << " | " << t.invalid << " | " << std::setprecision(1) << t.seconds << " |\n";
    if (!t.first_refusal.empty()) refusals << "- " << what << ": " << t.first_refusal << "\n";
    outcomes[what] = {{"solved", t.solved},
                      {"no_path", t.no_path},
                      {"deadline", t.deadline},
                      {"invalid", t.invalid},
                      {"seconds", t.seconds}};
  }
  if (!refusals.str().empty()) {
    std::cout << "\nFirst reply not solved, by kind:\n" << refusals.str();
  }
  std::cout << std::setprecision(0) << "\nVmHWM: " << mb_start << " MB at start, " << mb_requests
            << " MB after making the requests, " << mb_loaded << " MB with both libraries, "
            << mb_map << " MB with the map, " << hwm << " MB at the end (" << total_s
            << " s); bound " << kLimitMb << " MB: " << (hwm < kLimitMb ? "within" : "EXCEEDED")
            << "\n";
  if (o.json) {
    std::cout << nlohmann::json{{"map", o.map},
                                {"vm_hwm_mb", hwm},
                                {"vm_hwm_mb_with_map", mb_map},
                                {"outcomes", outcomes},
                                {"rows", rows}}
                     .dump(2)
              << "\n";
  }
  return hwm < kLimitMb ? 0 : 1;
}

}  // namespace
}  // namespace deformd::service

int main(int argc, char** argv) {
  deformd::service::Options o;
  CLI::App app{"deformd serving the plate and the cable on a real scan: peak memory"};
  app.add_option("--map", o.map, "OctoMap file (.bt) (default: the project's geb079.bt)");
  app.add_option("--plate-library", o.plate_library, "Plate library (built when missing)");
  app.add_option("--cable-library", o.cable_library, "Cable library (built when missing)");
  app.add_option("--requests", o.requests, "Requests, alternating plate and cable")
      ->check(CLI::Range(3, 100000));
  app.add_option("--deadline-s", o.deadline_s, "Each request's deadline, s")
      ->check(CLI::Range(0.01, 600.0));
  app.add_option("--max-memory-mb", o.max_memory_mb, "Each object's max_memory_mb")
      ->check(CLI::Range(16, 1 << 20));
  app.add_option("--max-new-nodes", o.max_new_nodes,
                 "Each request's max_new_nodes (default: the budget's)")
      ->check(CLI::Range(1LL, 1000000000LL));
  app.add_flag("--json", o.json, "Also print the figures as JSON");
  app.add_flag("--probe", o.probe, "Plan one crate request per object alone and validate it");
  CLI11_PARSE(app, argc, argv);
  try {
    return deformd::service::Run(o);
  } catch (const std::exception& e) {
    std::cerr << "serve_memory_bench: " << e.what() << "\n";
    return 2;
  }
}
