// The deformd service configuration (`deformd serve --config FILE`, deploy/config/deformd.yaml):
// DDS domain and profile, the objects served with their object and library files, the workspace,
// worker threads, request and rate limits, log level. Every field is checked when it is read;
// a wrong one is refused with its name and what is wrong.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/service/security.h"

namespace deformd::service {

/// One object deformd plans for. Its planning settings (placement bounds, roadmap options, seed,
/// library build options, work budget, motion limits) come from the scenario file it names, so a
/// plan over DDS in the scenario's map is the plan `deformctl plan-offline` makes; without a
/// scenario they are the scenario defaults with placements anywhere in the service workspace.
/// An object's memory bound unless its entry or its scenario gives one: two objects served with
/// the default configuration stay well inside 512 MB.
constexpr std::size_t kDefaultMaxMemoryMb = 128;
/// What a ROS 2 cell's controllers subscribe to for one object (its `ros2` section): the
/// JointTrajectory of rt/deformd/joint_trajectory under the controller's own topic and joint
/// names, and the two actuators' poses as a MultiDOFJointTrajectory.
struct ObjectRos2Outputs {
  /// DDS topic names: "rt" and the ROS 2 topic name (default /deformd/<id>/joint_trajectory and
  /// /deformd/<id>/actuator_trajectory, with every character of the id but letters, digits and _
  /// as _).
  std::string joint_trajectory_topic;
  std::string actuator_trajectory_topic;
  /// The JointTrajectory's joint names, one per constraint parameter then six for X_WO (see
  /// JointNames); empty: those of rt/deformd/joint_trajectory.
  std::vector<std::string> joint_names;
  /// The MultiDOFJointTrajectory's joint names: actuator 1, actuator 2.
  std::array<std::string, 2> actuator_names{"actuator_1", "actuator_2"};
  /// The header stamp: zero ("start on receipt", as joint_trajectory_controller reads it), or
  /// the planned start in wall-clock time.
  bool stamp_zero = false;
};

struct ObjectConfig {
  /// The name clients use in Plan_Request.object_id.
  std::string id;
  /// The object file (deploy/objects/*.yaml), absolute, and what it holds.
  std::string object_file;
  planner::ObjectSpec spec;
  /// The deformation library file, absolute. It may not exist yet.
  std::string library;
  /// When the library file is missing: build it at start (true) or refuse to start (false).
  bool build_missing_library = false;
  /// The scenario file the settings below come from, absolute; empty when none is named.
  std::string scenario;
  /// Where the roadmap grown in the current map is saved at stop and loaded at start, absolute
  /// (default: the library's path with ".roadmap" appended).
  std::string roadmap;
  /// A workspace roadmap (`deformctl precompute --scenario`), absolute; empty when none is named.
  /// Loaded at start when no saved roadmap loads, refused with the reason when it was grown for
  /// another library or other bounds; the first map is then applied to it as a change from the
  /// empty map.
  std::string workspace_roadmap;
  planner::PlacementBounds bounds;
  planner::RoadmapOptions roadmap_options;
  /// Seed of the roadmap's random placements (Plan_Request.seed may replace it on a fresh roadmap).
  std::uint64_t seed = 1;
  planner::LibraryBuildOptions library_options;
  /// Collision checks one request may spend and the growth it may add, the roadmap's cap in
  /// nodes, and its memory bound (max_memory_bytes, from max_memory_mb: the roadmap and its
  /// caches, enforced by eviction, and the verdicts of recent trajectories, which keep an eighth
  /// of it, at most 16 MB); the request's deadline bounds it too. The scenario's, with
  /// the object's `budget:` and `max_memory_mb` keys over them.
  planner::WorkBudget budget;
  /// Per-parameter velocity and acceleration limits before the request's scaling.
  planner::MotionLimits limits;
  ObjectRos2Outputs ros2;
  /// m: the least distance between the object's surface and anything occupied that a plan may
  /// come to; unset: one voxel of the map in force.
  std::optional<double> clearance;
  /// Space the map does not know (never observed, or outside its bounds) is an obstacle.
  bool unknown_is_occupied = true;
};

/// An axis-aligned box in the world frame W, m.
struct WorkspaceBounds {
  std::array<double, 3> min{};
  std::array<double, 3> max{};
  bool Contains(double x, double y, double z) const {
    return x >= min[0] && x <= max[0] && y >= min[1] && y <= max[1] && z >= min[2] && z <= max[2];
  }
};

/// What one map may cost (`map_limits:`), each bound after the map is clipped to the workspace
/// the objects can reach; defaults sized for a daemon of 512 MB, which holds two maps while the
/// next one is taken in.
struct MapLimits {
  std::size_t max_message_bytes = std::size_t{64} << 20;  // map_limits.max_message_mb
  std::size_t max_memory_bytes = std::size_t{160} << 20;  // map_limits.max_memory_mb
  std::size_t max_nodes = 4'000'000;                      // map_limits.max_nodes
  std::size_t max_occupied_leaves = 2'000'000;            // map_limits.max_occupied_leaves
  double max_occupied_volume_m3 = 1000.0;                 // map_limits.max_occupied_volume_m3
  /// m: what is clipped is the union of `workspace` and every object's placement workspace,
  /// grown by this on every side (clearance, check steps).
  double workspace_margin_m = 0.25;  // map_limits.workspace_margin_m
};

enum class LogLevel { kDebug, kInfo, kWarning, kError };

/// The durability of deformd's map reader: TRANSIENT_LOCAL gets a latched map at start and
/// matches only latched writers (octomap_server with latch: true); VOLATILE matches every writer
/// (octomap_server with latch: false) and gets only maps published after it matched.
enum class MapDurability { kTransientLocal, kVolatile };

/// ha.role: how this deformd shares its objects with other instances on its domain.
enum class HaRole {
  kNone,     ///< No ha section: it refuses to start beside another deformd serving its objects.
  kPrimary,  ///< Answers and streams with the higher ownership strength.
  kStandby,  ///< Answers and streams too; clients take its samples only when no primary lives.
};

/// `ha:`: a primary and standbys serving the same objects on one domain (DESIGN.md §9). With a
/// role, the reply and trajectory writers use EXCLUSIVE ownership at `ownership_strength`, and
/// the readers of deformd's clients must ask for EXCLUSIVE ownership too.
struct HaConfig {
  HaRole role = HaRole::kNone;
  /// ha.ownership_strength: 100 for a primary, 10 for a standby unless given.
  std::uint32_t ownership_strength = 0;
  /// ha.peer_wait_s: how long deformd listens for another deformd's heartbeat before it serves
  /// (a heartbeat is latched, so this bounds discovery, which can take Fast DDS's participant
  /// announcement period of 3 s); status_period_s + 3 s unless given.
  double peer_wait_s = 0.0;
};

const char* HaRoleName(HaRole role);

struct ServiceConfig {
  std::uint32_t domain_id = 0;
  /// Fast DDS profile file, absolute.
  std::string profile;
  /// dds.map_durability: transient_local (default) or volatile.
  MapDurability map_durability = MapDurability::kTransientLocal;
  /// dds.liveliness_lease_s: the liveliness lease deformd's writers declare; a reader asking for
  /// a lease (deformctl --liveliness-lease) reports deformd lost once it passes without word.
  double liveliness_lease_s = 1.0;
  HaConfig ha;
  std::vector<ObjectConfig> objects;
  WorkspaceBounds workspace;
  /// Planner worker threads.
  int workers = 1;
  /// Requests that may wait for a worker; one more is answered BUSY.
  std::size_t request_queue = 16;
  /// limits.max_streams: clients that may have a trajectory in flight (or planning toward one) at
  /// once; a request from one more is answered BUSY before it is planned. A stream's prepared
  /// messages cost tens of MB at 1 kHz, so the default keeps 8 within the 512 MB bound.
  std::size_t max_streams = 8;
  /// Accepted Plan_Request.stream_rate_hz, Hz.
  double min_stream_rate_hz = 1.0;
  double max_stream_rate_hz = 1000.0;
  /// Largest accepted Plan_Request.deadline_s, s.
  double max_deadline_s = 60.0;
  MapLimits map_limits;
  /// Time between two heartbeats on rt/deformd/status, s.
  double status_period_s = 1.0;
  /// ros2.node_name, ros2.node_namespace: deformd's node in the ROS graph (ros_discovery_info).
  std::string ros2_node_name = "deformd";
  std::string ros2_node_namespace = "/";
  LogLevel log_level = LogLevel::kInfo;
  /// security: {keystore, enclave, strict}: DDS Security from the enclave (default /deformd) of a
  /// keystore; absent: security off. The enclave's files are checked at load when strict.
  SecurityOptions security;

  /// The object called `id`, or nullptr.
  const ObjectConfig* FindObject(const std::string& id) const;
};

/// Parses configuration text; relative paths are taken from `base_dir`. Object files are read.
/// @throws std::runtime_error "<field>: <what is wrong>", e.g. "limits.request_queue: must be an
///   integer between 1 and 10000, got 0" or "objects[1].id: 'plate' is used twice".
ServiceConfig ParseServiceConfig(const std::string& yaml_text, const std::string& base_dir);

/// Reads and parses a file. @throws std::runtime_error "<path>: <field>: <what is wrong>".
ServiceConfig LoadServiceConfig(const std::string& path);

const char* LogLevelName(LogLevel level);

}  // namespace deformd::service
