#include "deformd/service/planners.h"

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iomanip>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <utility>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/planner/check.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/roadmap/workspace_roadmap.h"
#include "deformd/service/log.h"
#include "deformd/service/plan_validation.h"
#include "deformd/service/scenario_run.h"
#include "deformd/service/topics.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Shape BVHs of every object share one cache; bounded well inside the 512 MB the daemon may use.
constexpr std::size_t kBvhCacheBytes = std::size_t{96} << 20;

bool Stopping(const PlanContext& context) {
  return context.stopping != nullptr && context.stopping->load();
}

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Prints a library build's progress at most once per tenth of each phase.
class BuildProgress {
 public:
  BuildProgress(std::ostream& log, std::string id) : log_(log), id_(std::move(id)) {}
  void operator()(const planner::LibraryBuildProgress& p) {
    if (p.total == 0) return;
    const int tenth = static_cast<int>(10 * p.done / p.total);
    if (phase_ == p.phase && tenth <= last_tenth_) return;
    phase_ = p.phase;
    last_tenth_ = tenth;
    std::ostringstream line;  // its own stream: the log's number format stays as it was.
    line << "deformd: building the library of '" << id_ << "': " << p.phase << " " << p.done << "/"
         << p.total << " (" << std::fixed << std::setprecision(1) << p.seconds << " s)";
    log_ << line.str() << std::endl;
  }

 private:
  std::ostream& log_;
  std::string id_;
  std::string phase_;
  int last_tenth_ = -1;
};

planner::DeformationLibrary ObtainObjectLibrary(const ObjectConfig& o, std::size_t index,
                                                std::ostream& log) {
  const std::string who = "objects[" + std::to_string(index) + "] '" + o.id + "'";
  auto model = planner::MakeModel(o.spec);
  std::error_code ec;
  if (fs::exists(o.library, ec)) {
    try {
      const auto t0 = Clock::now();
      planner::DeformationLibrary library = planner::DeformationLibrary::Load(o.library, model);
      log << "deformd: object '" << o.id << "' (" << planner::ModelTypeName(o.spec.type)
          << "): library " << o.library << " loaded (" << library.num_deformations()
          << " deformations, " << library.num_edges() << " edges) in " << SecondsSince(t0) << " s"
          << std::endl;
      return library;
    } catch (const std::exception& e) {
      throw std::runtime_error(who + ": library file " + o.library + " does not load: " + e.what());
    }
  }
  if (!o.build_missing_library) {
    throw std::runtime_error(who + ": library file " + o.library +
                             " does not exist and build_missing_library is false (build it with "
                             "deformctl precompute, or set build_missing_library: true)");
  }
  planner::LibraryBuildOptions options = o.library_options;
  options.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  log << "deformd: object '" << o.id << "': library " << o.library << " missing; building it ("
      << options.samples << " samples, " << options.neighbors << " neighbours, " << options.jobs
      << " threads)" << std::endl;
  const auto t0 = Clock::now();
  planner::DeformationLibrary library =
      planner::BuildLibrary(model, options, BuildProgress(log, o.id));
  fs::create_directories(fs::path(o.library).parent_path(), ec);
  try {
    library.Save(o.library);
  } catch (const std::exception& e) {
    throw std::runtime_error(who + ": the library was built but cannot be saved: " + e.what());
  }
  log << "deformd: object '" << o.id << "': library built (" << library.num_deformations()
      << " deformations, " << library.num_edges() << " edges) in " << SecondsSince(t0)
      << " s and saved to " << o.library << std::endl;
  return library;
}

// The request field a planner refusal of the start or goal is about: the pose when the object
// cannot be there (collision, workspace, clearance, unknown space, a pose not finite), else the
// constraint values (their number or range, an equilibrium unstable, beyond the limit, ...).
std::string FieldOfRefusal(const std::string& end, planner::EndRefusal refusal) {
  switch (refusal) {
    case planner::EndRefusal::kNonFinitePose:
    case planner::EndRefusal::kOutsideWorkspace:
    case planner::EndRefusal::kInCollision:
    case planner::EndRefusal::kInUnknownSpace:
    case planner::EndRefusal::kTooClose:
      return end + "_pose";
    case planner::EndRefusal::kNone:
    case planner::EndRefusal::kWrongSize:
    case planner::EndRefusal::kOutOfRange:
    case planner::EndRefusal::kNoEquilibrium:
    case planner::EndRefusal::kUnstable:
    case planner::EndRefusal::kBeyondElasticLimit:
      break;
  }
  return end + "_constraint";
}

// The validation cache's share of an object's memory bound: an eighth, at most 16 MB.
std::size_t ValidationCacheBytes(std::size_t max_memory_bytes) {
  constexpr std::size_t kMax = std::size_t{16} << 20;
  return max_memory_bytes == 0 ? kMax : std::min(kMax, max_memory_bytes / 8);
}

}  // namespace

struct Planners::Object {
  Object(const ObjectConfig& c, std::shared_ptr<const planner::DeformationLibrary> lib)
      : config(c),
        shared_library(std::move(lib)),
        library(*shared_library),
        roadmap_memory_bytes(c.budget.max_memory_bytes == 0
                                 ? 0
                                 : c.budget.max_memory_bytes -
                                       ValidationCacheBytes(c.budget.max_memory_bytes)),
        validation_cache(4, ValidationCacheBytes(c.budget.max_memory_bytes)) {}

  const ObjectConfig& config;
  // Shared by every object that names the same library file for the same object.
  const std::shared_ptr<const planner::DeformationLibrary> shared_library;
  const planner::DeformationLibrary& library;
  // The object's memory bound less what the validation cache may hold: the roadmap's bound.
  const std::size_t roadmap_memory_bytes;
  std::vector<std::string> parameter_names;
  std::size_t variant = 0;  // which of the world state's snapshots holds this object's clearance.

  // RoadmapPlanner is not thread-safe: one plan or repair at a time. Timed, so that a request
  // waits for it no longer than its own deadline.
  std::timed_mutex mutex;
  std::unique_ptr<planner::RoadmapPlanner> roadmap;  // made at the first map.
  std::shared_ptr<const perception::WorldSnapshot>
      world;  // the snapshot the roadmap is repaired for.
  // A roadmap loaded at start and the occupied voxels of the map it was saved with, until the
  // first map arrives and the difference between the two re-opens what changed.
  std::unique_ptr<planner::RoadmapPlanner> saved_roadmap;
  std::optional<perception::OccupancyMap> saved_map;
  // saved_roadmap is a workspace roadmap grown with no map: the first map is a change from the
  // empty map, whose occupied and unknown space re-open every item they may meet.
  bool saved_is_workspace = false;
  bool used = false;  // planned or repaired since loaded or made: worth saving.
  // Verdicts of the trajectories streamed lately, by snapshot: a reply that streams one of them
  // again in the same snapshot reuses its verdict (its own lock: validation runs unlocked).
  ValidationCache validation_cache;

  // Mirrors for the heartbeat, written under `mutex`, read without it.
  std::atomic<std::uint32_t> roadmap_nodes{0}, roadmap_edges{0};
  std::atomic<std::uint64_t> memory_bytes{0};

  void UpdateFigures() {
    roadmap_nodes = roadmap ? static_cast<std::uint32_t>(roadmap->num_nodes()) : 0;
    roadmap_edges = roadmap ? static_cast<std::uint32_t>(roadmap->num_edges()) : 0;
  }
  // O(roadmap): for the heartbeat, not after every plan.
  void UpdateMemory() {
    const planner::RoadmapPlanner* r = roadmap ? roadmap.get() : saved_roadmap.get();
    memory_bytes = (r != nullptr ? r->MemoryEstimate().total() : 0) + validation_cache.bytes();
  }

  std::unique_ptr<planner::RoadmapPlanner> FreshRoadmap(double resolution, std::uint64_t seed) {
    return std::make_unique<planner::RoadmapPlanner>(library, config.bounds, config.roadmap_options,
                                                     resolution, seed);
  }
};

namespace {

// Each object's world: its clearance and unknown space (one snapshot per distinct setting).
perception::SnapshotOptions ObjectWorldOptions(const ObjectConfig& o) {
  return ClearanceOptions(o.clearance, o.unknown_is_occupied, o.roadmap_options.check_step);
}

std::vector<perception::SnapshotOptions> WorldVariants(const ServiceConfig& config) {
  std::vector<perception::SnapshotOptions> variants;
  for (const ObjectConfig& o : config.objects) {
    const perception::SnapshotOptions options = ObjectWorldOptions(o);
    if (std::find(variants.begin(), variants.end(), options) == variants.end()) {
      variants.push_back(options);
    }
  }
  if (variants.empty()) variants.emplace_back();
  return variants;
}

// A map's cost for the log: what the clipped map holds and the memory it takes.
std::string Cost(const perception::MapCost& c) {
  std::ostringstream out;
  out << c.occupied_leaves << " occupied leaves (" << c.occupied_volume << " m^3), " << c.nodes
      << " nodes, about " << (c.estimated_bytes >> 20) << " MB";
  if (c.measured_bytes != 0) out << " (measured " << (c.measured_bytes >> 20) << " MB)";
  return out.str();
}

// Where occupied space matters: the service workspace and every object's placement workspace
// (an object lies inside its own), grown by the configured margin.
perception::MapAdmission MapAdmissionOf(const ServiceConfig& c) {
  perception::MapAdmission a;
  const WorkspaceBounds& w = c.workspace;
  a.workspace = planner::Box3(Eigen::Vector3d(w.min[0], w.min[1], w.min[2]),
                              Eigen::Vector3d(w.max[0], w.max[1], w.max[2]));
  for (const ObjectConfig& o : c.objects) {
    if (!o.bounds.workspace.isEmpty()) a.workspace.extend(o.bounds.workspace);
  }
  const MapLimits& m = c.map_limits;
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(m.workspace_margin_m);
  a.workspace = planner::Box3(a.workspace.min() - grow, a.workspace.max() + grow);
  a.decode.max_bytes = m.max_message_bytes;
  a.decode.max_tree_bytes = m.max_memory_bytes;
  a.cost.max_memory_bytes = m.max_memory_bytes;
  a.cost.max_nodes = m.max_nodes;
  a.cost.max_occupied_leaves = m.max_occupied_leaves;
  a.cost.max_occupied_volume = m.max_occupied_volume_m3;
  return a;
}

// The limit each refusal names, in the configuration's words.
std::string WithConfigKey(const std::string& error) {
  if (error.find(" nodes") != std::string::npos && error.find("clipped") != std::string::npos) {
    return error + " (map_limits.max_nodes)";
  }
  if (error.find("occupied leaves") != std::string::npos) {
    return error + " (map_limits.max_occupied_leaves)";
  }
  if (error.find("m^3, over the limit") != std::string::npos) {
    return error + " (map_limits.max_occupied_volume_m3)";
  }
  if (error.find("would take about") != std::string::npos) {
    return error + " (map_limits.max_memory_mb)";
  }
  if (error.find("bytes is over the limit") != std::string::npos) {
    return error + " (map_limits.max_message_mb)";
  }
  return error;
}

deformd::srv::PathQuality ToSrv(planner::ReturnedPath returned) {
  switch (returned) {
    case planner::ReturnedPath::kBest:
      return deformd::srv::BEST;
    case planner::ReturnedPath::kFirst:
      return deformd::srv::FIRST;
    case planner::ReturnedPath::kBestByDeadline:
      return deformd::srv::BEST_BY_DEADLINE;
  }
  return deformd::srv::BEST;
}

// What a solved path is, for the reply's summary.
std::string QualityText(const planner::PlanResult& r) {
  std::ostringstream out;
  switch (r.returned) {
    case planner::ReturnedPath::kBest:
      return "the best of the roadmap";
    case planner::ReturnedPath::kFirst:
      out << "the first valid path";
      break;
    case planner::ReturnedPath::kBestByDeadline:
      out << "the best found by the deadline, not proven the best";
      break;
  }
  out << ": the fewest deformation changes of the roadmap, length at most " << r.length_bound
      << " x the shortest with as few";
  return out.str();
}

}  // namespace

Planners::Planners(const ServiceConfig& config, std::ostream& log)
    : admission_(MapAdmissionOf(config)),
      world_(WorldVariants(config), perception::DecodeLimits{}),
      bvh_cache_(std::make_shared<perception::ShapeBvhCache>(kBvhCacheBytes)) {
  const std::vector<perception::SnapshotOptions> variants = WorldVariants(config);
  // One library per file and object: a second object naming them shares the first's.
  std::map<std::string, std::pair<std::string, std::shared_ptr<const planner::DeformationLibrary>>>
      libraries;
  for (std::size_t i = 0; i < config.objects.size(); ++i) {
    const ObjectConfig& o = config.objects[i];
    std::error_code canonical_ec;
    const fs::path file = fs::weakly_canonical(o.library, canonical_ec);
    const std::string key = (canonical_ec ? fs::path(o.library) : file).string() + "\n" +
                            planner::MakeModel(o.spec)->ParameterText();
    auto& [first, shared] = libraries[key];
    if (shared) {
      log << "deformd: object '" << o.id << "': library " << o.library << " shared with '" << first
          << "'" << std::endl;
    } else {
      first = o.id;
      shared = std::make_shared<const planner::DeformationLibrary>(ObtainObjectLibrary(o, i, log));
    }
    auto object = std::make_unique<Object>(o, shared);
    object->variant = static_cast<std::size_t>(
        std::find(variants.begin(), variants.end(), ObjectWorldOptions(o)) - variants.begin());
    for (const auto& p : object->library.model().constraint_parameters()) {
      object->parameter_names.push_back(p.name);
    }
    LoadSavedRoadmap(*object, log);
    object->UpdateMemory();
    objects_.push_back(std::move(object));
  }
}

Planners::~Planners() = default;

Planners::Object& Planners::ObjectFor(const ObjectConfig* config) {
  const auto it = std::find_if(objects_.begin(), objects_.end(),
                               [config](const auto& o) { return &o->config == config; });
  DEFORMD_DEMAND(it != objects_.end(), "a validated request names an object deformd does not hold");
  return **it;
}

PlanOutcome Planners::Plan(const ValidatedPlanRequest& request, const PlanContext& context) {
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuSeconds();
  Object& object = ObjectFor(request.object);
  PlanOutcome out;
  auto refuse = [&](const std::string& field, const std::string& message) {
    out.status = deformd::srv::INVALID_REQUEST;
    out.invalid_field = field;
    out.message = message;
    if (out.map_version == 0) out.map_version = world_.current()->version();
    return out;
  };

  planner::PlanQuery query;
  query.start_m = request.start_constraint;
  query.start_X_WO = request.X_WO_start;
  if (request.start_from_last_trajectory) {
    const auto last = streamer_ != nullptr ? streamer_->LastEnd(context.client) : std::nullopt;
    if (!last) {
      return refuse("start_from_last_trajectory",
                    "start_from_last_trajectory: no trajectory has been streamed to this client "
                    "yet; give start_constraint and start_pose");
    }
    if (last->m.size() != static_cast<Eigen::Index>(object.parameter_names.size())) {
      return refuse("start_from_last_trajectory",
                    "start_from_last_trajectory: the last trajectory streamed to this client was "
                    "for another object; give start_constraint and start_pose");
    }
    query.start_m = last->m;
    query.start_X_WO = last->X_WO;
  }
  query.goal_m = request.goal_constraint;
  query.goal_X_WO = request.X_WO_goal;
  query.budget = object.config.budget;
  const auto deadline = context.received + std::chrono::duration_cast<Clock::duration>(
                                               std::chrono::duration<double>(request.deadline_s));
  query.budget.max_memory_bytes = object.roadmap_memory_bytes;
  query.budget.deadline = deadline;
  query.budget.cancelled = context.stopping;
  query.quality = request.quality;

  // A place for the stream before any planning: a request over limits.max_streams costs nothing.
  const std::optional<StreamSlot> slot =
      streamer_ != nullptr ? streamer_->Reserve(context.client) : std::optional<StreamSlot>();
  if (streamer_ != nullptr && !slot) {
    out.status = deformd::srv::BUSY;
    out.message =
        "deformd is busy: all limits.max_streams = " + std::to_string(streamer_->max_streams()) +
        " places for a stream are taken by other clients' trajectories, streaming or "
        "being planned; try again when one ends";
    out.map_version = world_.current()->version();
    out.plan_time_s = SecondsSince(t0);
    return out;
  }

  planner::PlanResult result;
  {
    std::unique_lock<std::timed_mutex> lock(object.mutex, deadline);
    if (!lock.owns_lock()) {
      // Another plan or a map's repair held the roadmap all along: the deadline is kept, and the
      // worker is free for requests that need no roadmap.
      out.status = deformd::srv::DEADLINE;
      std::ostringstream message;
      message << "no path within the deadline of " << request.deadline_s << " s: object '"
              << object.config.id
              << "' was busy with another plan or a map update until the deadline";
      out.message = message.str();
      out.map_version = world_.current()->version();
      out.plan_time_s = SecondsSince(t0);
      return out;
    }
    if (!object.world || object.world->version() == 0 || !object.roadmap) {
      out.status = deformd::srv::NO_MAP;
      out.message =
          std::string("no map yet: deformd plans once an OctoMap arrives on ") + kOctomapTopic;
      return out;
    }
    // A request's seed picks the roadmap's random placements while the roadmap is still empty.
    if (request.seed != 0 && request.seed != object.roadmap->seed() &&
        object.roadmap->num_nodes() == 0) {
      object.roadmap = object.FreshRoadmap(object.world->resolution(), request.seed);
    }
    const perception::WorldCollisionChecker checker(object.world, bvh_cache_);
    result = object.roadmap->Plan(query, checker);
    object.used = true;
    object.UpdateFigures();
    out.map_version = object.world->version();
  }
  out.roadmap_nodes = static_cast<std::uint32_t>(result.stats.nodes);
  out.roadmap_edges = static_cast<std::uint32_t>(result.stats.edges);
  out.distinct_deformations = static_cast<std::uint32_t>(result.stats.distinct_deformations);

  std::ostringstream summary;
  switch (result.status) {
    case planner::PlanStatus::kInvalidStart:
    case planner::PlanStatus::kInvalidGoal: {
      const std::string field = FieldOfRefusal(
          result.status == planner::PlanStatus::kInvalidStart ? "start" : "goal", result.refusal);
      std::string message = field + ": " + result.message;  // "goal_pose: goal the object ..."
      if (result.refusal == planner::EndRefusal::kOutsideWorkspace) {
        message += " (the object's workspace is " + BoxText(object.config.bounds.workspace) + ")";
      }
      refuse(field, message);
      break;
    }
    case planner::PlanStatus::kNoPath:
      if (Stopping(context)) {
        out.status = deformd::srv::BUSY;
        summary << kStoppingMessage;
      } else if (Clock::now() >= deadline) {
        out.status = deformd::srv::DEADLINE;
        summary << "no path within the deadline of " << request.deadline_s
                << " s (the roadmap grown so far is kept for the next request)";
      } else {
        out.status = deformd::srv::NO_PATH;
        summary << result.message;
      }
      out.message = summary.str();
      break;
    case planner::PlanStatus::kSolved: {
      if (Stopping(context)) {  // Nothing is streamed by a deformd that is stopping.
        out.status = deformd::srv::BUSY;
        out.message = kStoppingMessage;
        break;
      }
      planner::MotionLimits limits = object.config.limits;
      limits.m_velocity *= request.velocity_scaling;
      limits.placement_velocity *= request.velocity_scaling;
      limits.m_acceleration *= request.acceleration_scaling;
      limits.placement_acceleration *= request.acceleration_scaling;
      StreamedTrajectory streamed =
          PrepareStreamedTrajectory(result.path, object.library, limits, request.stream_rate_hz);
      // DESIGN.md §8: the exact trajectory to stream, checked by the independent validator in
      // the newest map in force (one accepted while this request planned included).
      const auto newest = world_.current(object.variant);
      const perception::WorldCollisionChecker checker(newest, bvh_cache_);
      const TrajectoryValidation validation = ValidateStreamedTrajectory(
          streamed, object.library.model(), checker, object.config.bounds.workspace, newest,
          &object.validation_cache);
      ApplyValidation(validation, &out);
      if (!validation.validated) {
        if (newest->version() != out.map_version) {
          out.message += " (validated in map version " + std::to_string(newest->version()) +
                         ", planned in " + std::to_string(out.map_version) + ")";
        }
        break;
      }
      std::vector<planner::TrajectorySample>& samples = streamed.samples;
      out.status = deformd::srv::SOLVED;
      out.trajectory_duration_s = samples.empty() ? 0.0 : samples.back().t;
      out.quality = ToSrv(result.returned);
      out.length_bound = result.length_bound;
      summary << "solved: " << result.stats.distinct_deformations
              << " distinct deformations, path length " << result.path.length << " m ("
              << QualityText(result) << "), " << samples.size() << " samples over "
              << out.trajectory_duration_s << " s; validated (" << validation.equilibria_solved
              << " equilibria, " << validation.collision_checks << " collision checks) in "
              << validation.seconds << " s, CPU " << validation.cpu_seconds << " s of the reply's "
              << ThreadCpuSeconds() - cpu0 << " s";
      if (validation.reused) {
        summary << " (the verdict of this same trajectory, validated before in map version "
                << newest->version() << ")";
      }
      if (streamer_ != nullptr) {
        StreamRequest stream;
        stream.client = context.client;
        stream.object_id = object.config.id;
        stream.trajectory_id = streamer_->NextId();
        stream.rate_hz = request.stream_rate_hz;
        stream.samples = std::move(samples);
        stream.parameter_names = object.parameter_names;
        stream.start = std::chrono::system_clock::now();
        out.trajectory_id = stream.trajectory_id;
        streamer_->Start(std::move(stream));
        summary << ", streamed as trajectory " << out.trajectory_id;
      }
      out.message = summary.str();
      break;
    }
  }
  out.plan_time_s = SecondsSince(t0);
  return out;
}

MapUpdateResult Planners::UpdateMap(const octomap_msgs::msg::Octomap& m) {
  const auto& data = m.data();
  const std::string_view bytes(reinterpret_cast<const char*>(data.data()), data.size());
  perception::AdmittedMap admitted =
      perception::AdmitMessage(m.id(), m.resolution(), m.binary(), bytes, admission_);
  MapUpdateResult r;
  if (admitted.ok()) {
    static_cast<perception::WorldState::UpdateResult&>(r) =
        world_.UpdateMap(std::move(*admitted.map));
    admitted.map.reset();
  } else {
    r.error = "map refused: " + WithConfigKey(admitted.error);
    r.version = world_.current()->version();
  }
  r.decode_seconds = admitted.decode_seconds;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    map_figures_.cost = admitted.cost;
    if (!r.accepted) {
      map_figures_.last_error = r.error;
      ++map_figures_.rejected;
      return r;
    }
    map_figures_.last_error.clear();
    ++map_figures_.accepted;
  }
  const auto repair_start = Clock::now();
  // Objects that are not planning first: each repair waits for its object's running plan, and
  // one object's plan holds up no other object's new map.
  std::vector<Object*> order;
  order.reserve(objects_.size());
  for (auto& object : objects_) order.push_back(object.get());
  std::stable_partition(order.begin(), order.end(), [](Object* object) {
    const bool free = object->mutex.try_lock();
    if (free) object->mutex.unlock();
    return free;
  });
  for (Object* object : order) {
    const auto world = world_.current(object->variant);
    // A roadmap not yet in use (saved at the last stop, or fresh) is repaired before its object's
    // lock is taken; the lock then guards the swap, or the repair of the roadmap in use alone.
    std::unique_ptr<planner::RoadmapPlanner> next;
    if (object->saved_roadmap &&
        std::abs(object->saved_roadmap->map_resolution() - world->resolution()) >= 1e-9) {
      std::ostringstream line;
      line << "deformd: warning: object '" << object->config.id << "': the "
           << (object->saved_is_workspace ? "workspace roadmap" : "saved roadmap") << " was grown "
           << "for voxels of " << object->saved_roadmap->map_resolution() << " m and the map has "
           << world->resolution() << " m voxels; not used, a roadmap is grown for this map";
      Log(LogLevel::kWarning, line.str());
      object->saved_roadmap.reset();
    }
    if (object->saved_roadmap) {
      // The roadmap saved at the last stop: re-open what differs from the map it was saved with
      // (everything, when that map is missing).
      next = std::move(object->saved_roadmap);
      if (object->saved_is_workspace) {
        // A workspace roadmap: every item that may meet what the new map counts as an obstacle
        // re-opens, for the search to check when it asks.
        ApplyToWorkspaceRoadmap(*next, *world);
      } else {
        planner::ChangedRegion region;
        region.from_version = next->map_version();
        region.to_version = world->version();
        if (object->saved_map) {
          // The change from the saved map to this one, as a snapshot of this map built after one
          // of the saved map reports it (sided, under this object's clearance and unknown space):
          // a free item re-opens only where voxels filled, a blocked one only where its witness
          // was freed.
          const auto saved =
              perception::WorldSnapshot::Build(*object->saved_map, {}, world->options(), nullptr);
          const auto again =
              perception::WorldSnapshot::Build(world->map(), {}, world->options(), saved.get());
          const planner::ChangedRegion& diff = again->changed_region();
          region.filled = diff.filled;
          region.freed = diff.freed;
          region.boxes = diff.boxes;
          region.sided = true;
        } else {
          region.from_version = region.to_version + 1;  // not the roadmap's: a full reset.
        }
        next->ApplyChange(region);
      }
    } else {
      const bool fresh = [&] {
        std::lock_guard<std::timed_mutex> lock(object->mutex);
        return !object->roadmap ||
               std::abs(object->roadmap->map_resolution() - world->resolution()) > 1e-9;
      }();
      if (fresh) {
        // First map, or one of another resolution: a roadmap of its own.
        next = object->FreshRoadmap(world->resolution(), object->config.seed);
        next->ApplyChange(world->changed_region());
      }
    }
    object->saved_roadmap.reset();
    object->saved_map.reset();
    object->saved_is_workspace = false;
    std::lock_guard<std::timed_mutex> lock(object->mutex);
    if (next) {
      object->roadmap = std::move(next);
    } else {
      // DESIGN.md §5: only what it touches, decided against the new map where it can be.
      object->roadmap->ApplyChange(world->changed_region(),
                                   perception::WorldCollisionChecker(world, bvh_cache_));
      object->used = true;
    }
    object->world = world;
    object->UpdateFigures();
    object->UpdateMemory();
  }
  r.repair_seconds = SecondsSince(repair_start);
  std::lock_guard<std::mutex> lock(map_mutex_);
  map_figures_.has_map = true;
  map_figures_.version = world_.current()->version();
  map_accepted_at_ = Clock::now();
  return r;
}

void Planners::LoadSavedRoadmap(Object& object, std::ostream& log) {
  const ObjectConfig& o = object.config;
  for (const std::string& path : {o.roadmap, o.library}) {
    if (const int n = planner::RemoveTemporaryFiles(path); n > 0) {
      log << "deformd: object '" << o.id << "': removed " << n << " temporary file(s) of " << path
          << " left by a write that did not finish" << std::endl;
    }
  }
  std::error_code ec;
  if (!fs::exists(o.roadmap, ec)) {
    LoadWorkspaceRoadmap(object, log);
    return;
  }
  try {
    std::string map;
    object.saved_roadmap =
        planner::RoadmapPlanner::Load(o.roadmap, object.library, o.bounds, o.roadmap_options, &map);
    // A file saved under other bounds (or by an older deformd) loads within this one's.
    object.saved_roadmap->EnforceLimits(o.budget.max_nodes, object.roadmap_memory_bytes);
    std::string why;
    if (map.empty()) {
      why = "its file carries no map (saved by an older deformd), so every check is redone";
    } else {
      perception::AdmittedMap saved = perception::AdmitSavedMap(map, admission_);
      if (saved.ok()) {
        object.saved_map = std::move(saved.map);
      } else {
        why = "the map saved with it is refused (" + WithConfigKey(saved.error) +
              "), so every check is redone";
      }
    }
    log << "deformd: " << (why.empty() ? "" : "warning: ") << "object '" << o.id << "': roadmap "
        << o.roadmap << " loaded (" << object.saved_roadmap->num_nodes() << " nodes, "
        << object.saved_roadmap->num_edges() << " edges; "
        << (why.empty() ? "its checks stand where the next map is unchanged" : why) << ")"
        << std::endl;
  } catch (const std::exception& e) {
    object.saved_roadmap.reset();
    object.saved_map.reset();
    log << "deformd: warning: object '" << o.id << "': roadmap " << o.roadmap
        << " not loaded, starting a new one: " << e.what() << std::endl;
  }
  if (!object.saved_roadmap) {
    LoadWorkspaceRoadmap(object, log);
  } else if (!o.workspace_roadmap.empty()) {
    log << "deformd: object '" << o.id << "': workspace roadmap " << o.workspace_roadmap
        << " not loaded: the roadmap saved at the last stop is used instead" << std::endl;
  }
}

void Planners::LoadWorkspaceRoadmap(Object& object, std::ostream& log) {
  const ObjectConfig& o = object.config;
  if (o.workspace_roadmap.empty()) return;
  try {
    const auto t0 = Clock::now();
    planner::WorkspaceRoadmapInfo info;
    object.saved_roadmap = planner::LoadWorkspaceRoadmap(o.workspace_roadmap, object.library,
                                                         o.bounds, o.roadmap_options, &info);
    const std::size_t evicted =
        object.saved_roadmap->EnforceLimits(o.budget.max_nodes, object.roadmap_memory_bytes);
    object.saved_is_workspace = true;
    log << "deformd: object '" << o.id << "': workspace roadmap " << o.workspace_roadmap
        << " loaded (" << object.saved_roadmap->num_nodes() << " nodes, "
        << object.saved_roadmap->num_edges() << " edges, grown with no map at " << info.resolution
        << " m";
    if (evicted > 0) log << "; " << evicted << " nodes evicted to stay within max_memory_mb";
    log << ") in " << SecondsSince(t0) << " s; the first map is applied to it as a change"
        << std::endl;
  } catch (const std::exception& e) {
    object.saved_roadmap.reset();
    object.saved_is_workspace = false;
    log << "deformd: warning: object '" << o.id << "': " << e.what()
        << "; not used: the roadmap is grown in each new map" << std::endl;
  }
}

void Planners::SaveRoadmaps(std::ostream& log) {
  for (auto& object : objects_) {
    std::lock_guard<std::timed_mutex> lock(object->mutex);
    if (!object->roadmap || !object->used || !object->world || !object->world->map()) continue;
    try {
      // What is saved loads within the cap and the memory bound.
      object->roadmap->EnforceLimits(object->config.budget.max_nodes, object->roadmap_memory_bytes);
      object->roadmap->Save(object->config.roadmap,
                            perception::EncodeSavedMap(*object->world->map()));
      // The map file an older deformd wrote beside the roadmap: the roadmap file holds it now.
      std::error_code ec;
      fs::remove(object->config.roadmap + ".bt", ec);
      log << "deformd: object '" << object->config.id << "': roadmap saved to "
          << object->config.roadmap << " (" << object->roadmap->num_nodes() << " nodes, "
          << object->roadmap->num_edges() << " edges, map version " << object->world->version()
          << ")" << std::endl;
    } catch (const std::exception& e) {
      log << "deformd: warning: object '" << object->config.id
          << "': the roadmap could not be saved: " << e.what() << std::endl;
    }
  }
}

MapFigures Planners::map_figures() const {
  std::lock_guard<std::mutex> lock(map_mutex_);
  MapFigures f = map_figures_;
  if (f.has_map) f.age_s = SecondsSince(map_accepted_at_);
  return f;
}

std::vector<ObjectFigures> Planners::object_figures() const {
  std::vector<ObjectFigures> out;
  for (const auto& o : objects_) {
    ObjectFigures f;
    f.object_id = o->config.id;
    f.library_deformations = static_cast<std::uint32_t>(o->library.num_deformations());
    f.library_edges = static_cast<std::uint32_t>(o->library.num_edges());
    {
      // Never waits for a plan: while one runs, the figure of the last heartbeat stands.
      std::unique_lock<std::timed_mutex> lock(o->mutex, std::try_to_lock);
      if (lock.owns_lock()) o->UpdateMemory();
    }
    f.roadmap_nodes = o->roadmap_nodes;
    f.roadmap_edges = o->roadmap_edges;
    f.memory_bytes = o->memory_bytes;
    f.max_memory_bytes = o->config.budget.max_memory_bytes;
    out.push_back(std::move(f));
  }
  return out;
}

MapIntake::MapIntake(Participant& participant, Planners& planners, std::ostream& log,
                     const EndpointQos& reader_qos)
    : planners_(planners),
      log_(log),
      topic_(participant, kOctomapTopic),
      reader_(topic_, reader_qos, 1, QueueOverflow::kDropOldest),
      thread_([this] { Run(); }) {}

MapIntake::~MapIntake() {
  reader_.queue().Close();
  if (thread_.joinable()) thread_.join();
}

void MapIntake::Run() {
  while (auto received = reader_.queue().Pop()) {
    try {
      const MapUpdateResult r = planners_.UpdateMap(received->data);
      std::ostringstream line;  // its own stream: the log's number format stays as it was.
      if (r.accepted) {
        line << "deformd: map version " << r.version << " accepted (" << received->data.id() << ", "
             << received->data.resolution() << " m, " << received->data.data().size()
             << " bytes; decoded and clipped in " << std::fixed << std::setprecision(4)
             << r.decode_seconds << " s, snapshot in " << r.build_seconds
             << " s, roadmaps repaired in " << r.repair_seconds
             << " s; clipped to the workspace: " << Cost(planners_.map_figures().cost) << ")";
      } else {
        line << "deformd: warning: map rejected, version " << r.version
             << " stays in force: " << r.error;
      }
      log_ << line.str() << std::endl;
    } catch (const std::exception& e) {
      log_ << "deformd: warning: map update failed: " << e.what() << std::endl;
    }
    // The decode, the clipped tree and the snapshot it replaced are freed by now, but glibc keeps
    // freed pages in each thread's arena: without this, resident memory climbs with every large
    // map (and every plan's scratch between them) while the heap in use stays flat.
    malloc_trim(0);
  }
}

}  // namespace deformd::service
