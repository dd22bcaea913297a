// The planning behind deformd's plan service (DESIGN.md §5-§7): for each configured object its
// deformation library and one roadmap, the world snapshot in force built from rt/octomap_binary,
// and the plan of one validated request in them. A map update builds the next snapshot on the map
// thread, then repairs each roadmap by the changed region; requests plan on the previous snapshot
// until their object's roadmap is repaired.
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/map_intake.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/plan_service.h"
#include "deformd/service/trajectory_streamer.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"

namespace deformd::service {

/// One object's sizes, for the heartbeat.
struct ObjectFigures {
  std::string object_id;
  std::uint32_t library_deformations = 0;
  std::uint32_t library_edges = 0;
  std::uint32_t roadmap_nodes = 0;
  std::uint32_t roadmap_edges = 0;
  /// What the roadmap and its caches hold (RoadmapPlanner::MemoryEstimate), and the object's
  /// bound (max_memory_mb), bytes.
  std::uint64_t memory_bytes = 0;
  std::uint64_t max_memory_bytes = 0;
};

/// The map in force, for the heartbeat.
struct MapFigures {
  bool has_map = false;
  std::uint64_t version = 0;  // 0: no map yet.
  double age_s = 0.0;         // since the map in force was accepted.
  std::string last_error;     // why the last OctoMap was rejected; empty when it was accepted.
  std::uint64_t accepted = 0, rejected = 0;
  perception::MapCost cost;  // of the last map taken in, accepted or not.
};

/// What one map update did: the decode and snapshot of perception's update, and the time the
/// roadmaps took to be repaired by it (0 when the map was rejected).
struct MapUpdateResult : perception::WorldState::UpdateResult {
  double repair_seconds = 0.0;
};

class Planners {
 public:
  /// Loads every object's library, or builds it (progress on `log`) when the file is missing and
  /// build_missing_library allows it (once for all the objects that name one file for one
  /// object: a library is immutable, so they share it), and loads the roadmap saved at the last
  /// stop (with the map it was grown in) when it was saved for this library and these bounds.
  /// `config` must outlive this.
  /// @throws std::runtime_error naming the object and the file: a library that is missing and may
  /// not be built, or that does not load.
  Planners(const ServiceConfig& config, std::ostream& log);
  ~Planners();
  Planners(const Planners&) = delete;
  Planners& operator=(const Planners&) = delete;

  /// Where solved plans are streamed; nullptr (the default): answered without a stream
  /// (trajectory_id 0). Call before planning starts; `streamer` must outlive this.
  void SetStreamer(TrajectoryStreamer* streamer) { streamer_ = streamer; }

  /// Plans one request in its object's roadmap and the snapshot that roadmap is repaired for:
  /// NO_MAP before the first map; SOLVED (the trajectory handed to the streamer), NO_PATH,
  /// DEADLINE (no path before received + deadline_s), or INVALID_REQUEST when the start or goal is
  /// in collision, outside the workspace, unstable or beyond the elastic limit, or when
  /// start_from_last_trajectory finds no trajectory streamed to this client. Thread-safe: requests
  /// for one object take turns, requests for different objects run side by side.
  PlanOutcome Plan(const ValidatedPlanRequest& request, const PlanContext& context);

  /// Decodes one octomap_msgs/Octomap, clips its occupied space to the workspace the objects can
  /// reach and bounds what it costs (config map_limits); when it is valid and within them, makes
  /// it the map in force and repairs every roadmap (ApplyChange by the changed region, each under
  /// its object's lock for the repair alone); when it is not, keeps the map in force and records
  /// why. One caller at a time (the map thread).
  MapUpdateResult UpdateMap(const octomap_msgs::msg::Octomap& message);

  /// Saves each roadmap used since it was loaded or made, with the map it holds checks for, to
  /// the object's roadmap file (one file, one atomic rename). Reports on `log`; a failed save is
  /// reported and skipped. Call when no request is planning.
  void SaveRoadmaps(std::ostream& log);

  MapFigures map_figures() const;
  std::vector<ObjectFigures> object_figures() const;

 private:
  struct Object;
  Object& ObjectFor(const ObjectConfig* config);
  // Removes what killed writes left of the object's files, and loads its saved roadmap with the
  // map it was saved with (taken in as any map); reports on `log`.
  void LoadSavedRoadmap(Object& object, std::ostream& log);
  // Loads the object's workspace roadmap (config workspace_roadmap) as its saved roadmap, or
  // reports on `log` why it is refused.
  void LoadWorkspaceRoadmap(Object& object, std::ostream& log);

  perception::MapAdmission admission_;  // before objects_: the saved maps are taken in by it.
  std::vector<std::unique_ptr<Object>> objects_;
  perception::WorldState world_;
  std::shared_ptr<perception::ShapeBvhCache> bvh_cache_;
  TrajectoryStreamer* streamer_ = nullptr;

  mutable std::mutex map_mutex_;  // guards the figures below.
  MapFigures map_figures_;
  std::chrono::steady_clock::time_point map_accepted_at_;
};

/// Subscribes rt/octomap_binary (RELIABLE, depth 1, TRANSIENT_LOCAL or VOLATILE as configured:
/// OctomapReaderQos) and hands each map to Planners::UpdateMap on its own thread: the listener only
/// queues, and only the newest map waits (an older one still waiting is dropped). Reports each map
/// on `log`.
class MapIntake {
 public:
  /// `planners` and `log` must outlive this. @throws std::runtime_error when Fast DDS refuses.
  MapIntake(Participant& participant, Planners& planners, std::ostream& log,
            const EndpointQos& reader_qos);
  /// Stops taking maps, finishes the one being built, and joins the thread.
  ~MapIntake();
  MapIntake(const MapIntake&) = delete;
  MapIntake& operator=(const MapIntake&) = delete;

 private:
  void Run();

  Planners& planners_;
  std::ostream& log_;
  Topic<octomap_msgs::msg::OctomapPubSubType> topic_;
  Reader<octomap_msgs::msg::OctomapPubSubType> reader_;
  std::thread thread_;  // Last: started once everything it uses exists.
};

}  // namespace deformd::service
