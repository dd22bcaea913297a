// Streams planned actuator trajectories to the controllers (DESIGN.md §7): deformd's own chunks on
// rt/deformd/trajectory (sequence numbers, a final marker) and the same samples as a ROS 2
// trajectory_msgs JointTrajectory on rt/deformd/joint_trajectory. One streaming thread sleeps to
// absolute times and allocates nothing per sample; a new stream for a client replaces its stream
// in flight, so a controller sees one consistent stream per client.
//
// Wire contract (trajectory_stream.h builds the messages): one sample per chunk up to 1 kHz, each
// sent when it is due; a stream's chunks are numbered 0, 1, ... and the last has is_final; a
// stream ended early (replaced, StopAll, destructor) gets one more chunk with no samples and
// is_final. The JointTrajectory is sent whole, once, when a stream begins (what ros2_control's
// joint_trajectory_controller expects: it replaces the one it runs); after StopAll a one-point
// JointTrajectory stamped 0 ("now") holds the last sample sent. Per configured object, the same
// JointTrajectory (under the object's joint names and stamp) and the two actuators' poses as a
// MultiDOFJointTrajectory (actuator_trajectory.h) go out right after it, on the topics of the
// object's ros2 section, for the object's streams only. Each trajectory writer sends every reader
// a heartbeat just before each trajectory, and the chunk writer one before each stream's first
// chunk (see kJointTrajectoryQos).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"

namespace deformd::service {

/// One trajectory to stream, already time-parameterised by planner::TimeParameterize.
struct StreamRequest {
  /// Who asked: the request writer's GUID as text (from the request's sample identity). A new
  /// stream for the same client ends its stream in flight (with a final marker) and takes its
  /// place.
  std::string client;
  std::string object_id;
  /// The Plan_Response.trajectory_id the client was given; from TrajectoryStreamer::NextId().
  std::uint64_t trajectory_id = 0;
  /// Samples per second; the samples are 1/rate_hz s apart (and the last one at the end).
  double rate_hz = 0.0;
  std::vector<planner::TrajectorySample> samples;
  /// The model's constraint parameter names, in order: the joint names of the JointTrajectory
  /// (followed by the object pose's x, y, z and rotation-vector components).
  std::vector<std::string> parameter_names;
  /// Wall-clock time of the first sample: the header stamp, and the absolute time base of the
  /// stream (sample i is sent at start + samples[i].t).
  std::chrono::system_clock::time_point start;
};

/// Figures for the heartbeat and the benchmarks.
struct StreamerFigures {
  std::uint64_t streams_started = 0;
  std::uint64_t streams_replaced = 0;
  std::uint64_t samples_sent = 0;
  std::uint32_t streams_in_flight = 0;
  /// Places refused by Reserve (limits.max_streams): requests answered BUSY.
  std::uint64_t streams_refused = 0;
  /// Writes Fast DDS refused or gave up on (a full history blocking past max_blocking_time): each
  /// is a chunk or JointTrajectory that no controller got.
  std::uint64_t write_failures = 0;
};

class TrajectoryStreamer;

/// A place held for one client's stream (limits.max_streams) while its request plans; given
/// back when it goes out of scope. A stream started meanwhile keeps the place for as long as it
/// is in flight. Movable, not copyable.
class StreamSlot {
 public:
  StreamSlot(StreamSlot&& other) noexcept;
  StreamSlot& operator=(StreamSlot&&) = delete;
  StreamSlot(const StreamSlot&) = delete;
  ~StreamSlot();

 private:
  friend class TrajectoryStreamer;
  StreamSlot(TrajectoryStreamer* streamer, std::string client);
  TrajectoryStreamer* streamer_;
  std::string client_;
};

class TrajectoryStreamer {
 public:
  /// Creates the writers on `participant` (the two shared ones, two per object of `config`) and
  /// starts the streaming thread. `config` must outlive the streamer. @throws std::runtime_error
  /// when Fast DDS refuses.
  TrajectoryStreamer(Participant& participant, const ServiceConfig& config);
  /// Ends every stream in flight with its final marker and joins the thread.
  ~TrajectoryStreamer();
  TrajectoryStreamer(const TrajectoryStreamer&) = delete;
  TrajectoryStreamer& operator=(const TrajectoryStreamer&) = delete;

  /// A fresh, never reused trajectory id (> 0). Thread-safe.
  std::uint64_t NextId();
  /// Queues `request` for streaming and returns at once; replaces the client's stream in flight.
  /// Thread-safe. @throws std::invalid_argument when the request has no samples, a rate <= 0, or
  /// samples whose constraint size differs from parameter_names.
  void Start(StreamRequest request);
  /// Takes a place for a stream of `client` before its request is planned, so that a request
  /// over limits.max_streams is answered BUSY before it costs planning time and memory. Granted
  /// when the client already has a stream in flight or a place held (its next stream replaces
  /// that one), otherwise only while fewer than max_streams() clients have either. Thread-safe.
  /// @return nullopt when every place is taken.
  std::optional<StreamSlot> Reserve(const std::string& client);
  /// limits.max_streams: the most clients with a stream in flight or a place held at once.
  std::size_t max_streams() const;
  /// Ends every stream in flight with its final marker; later Start calls still work.
  void StopAll();
  /// The last sample of the last trajectory given for `client` (where it ends), if any: the start
  /// of a request with start_from_last_trajectory. Thread-safe.
  std::optional<planner::TrajectorySample> LastEnd(const std::string& client) const;

  StreamerFigures figures() const;

  /// Waits until `n` subscribers of rt/deformd/trajectory are matched (tests, benchmarks, tools
  /// that must not stream into the void). @return false when fewer appeared within `timeout`.
  bool WaitForSubscribers(int n, std::chrono::milliseconds timeout) const;
  /// The same for subscribers of rt/deformd/joint_trajectory.
  bool WaitForJointTrajectorySubscribers(int n, std::chrono::milliseconds timeout) const;

 private:
  friend class StreamSlot;
  void Release(const std::string& client);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace deformd::service
