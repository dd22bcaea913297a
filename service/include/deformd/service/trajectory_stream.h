// The DDS-free half of trajectory streaming (DESIGN.md §7): a StreamRequest turned into the wire
// messages it will send (every TrajectoryChunk and the JointTrajectory built once, before the first
// sample goes out), and the schedule the streaming thread keeps of the streams in flight. Sending
// from a prepared stream allocates nothing; tests drive the schedule with a clock of their own.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "deformd/msg/TrajectoryChunk.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "trajectory_msgs/msg/JointTrajectory.h"

namespace deformd::service {

struct StreamRequest;

/// Chunks are sent at most this often per stream: up to this rate one sample per chunk, each at
/// its own time (the controller gets every sample when it is due, with no batching delay); above
/// it, ceil(rate / kMaxChunkRateHz) samples per chunk, sent when the first of them is due, so the
/// rest arrive ahead of their time and the writes stay at 1 kHz.
inline constexpr double kMaxChunkRateHz = 1000.0;

/// The header frame_id of the chunks and of the MultiDOFJointTrajectory: the world frame W.
inline constexpr const char* kWorldFrame = "world";

/// The header frame_id of a JointTrajectory, which names its trajectory instead of a frame
/// (joint positions have none; joint_trajectory_controller reads only the stamp):
/// "deformd/<object_id>/trajectory/<trajectory_id>", the id the plan reply gave.
std::string TrajectoryFrameId(const std::string& object_id, std::uint64_t trajectory_id);
/// The trajectory id in a frame_id made by TrajectoryFrameId; nullopt for any other text.
std::optional<std::uint64_t> TrajectoryIdOfFrameId(const std::string& frame_id);

/// X as a geometry_msgs Pose (position, then orientation as a unit quaternion).
geometry_msgs::msg::Pose PoseMessage(const planner::Pose& X);

/// Samples per TrajectoryChunk at `rate_hz` (see kMaxChunkRateHz). @pre rate_hz > 0.
std::size_t SamplesPerChunk(double rate_hz);

/// The JointTrajectory joint names: the constraint parameter names, then the object pose X_WO as
/// "object_x", "object_y", "object_z" (m) and its rotation vector "object_rx", "object_ry",
/// "object_rz" (rad, axis times angle).
std::vector<std::string> JointNames(const std::vector<std::string>& parameter_names);

/// The joint positions of `sample`: m, then the translation and the rotation vector of X_WO.
Eigen::VectorXd JointPositions(const planner::TrajectorySample& sample);

/// One trajectory's messages, built before it is streamed, and how far it has gone.
struct PreparedStream {
  std::string client;
  std::string object_id;
  std::uint64_t trajectory_id = 0;
  /// Chunk k goes out at start + send_offsets[k]; chunks[k].sequence_number() == k and only the
  /// last has is_final set.
  std::vector<deformd::msg::TrajectoryChunk> chunks;
  std::vector<std::chrono::nanoseconds> send_offsets;
  /// The whole trajectory for ros2_control, sent once when the stream begins.
  trajectory_msgs::msg::JointTrajectory joint_trajectory;
  /// Sent when the stream is ended early: a chunk with no samples and is_final set (its sequence
  /// number is filled in then), and, when it is stopped rather than replaced, a JointTrajectory
  /// that holds the last sample sent.
  deformd::msg::TrajectoryChunk end_marker;
  trajectory_msgs::msg::JointTrajectory hold;
  /// Index of the last sample of each chunk, into the request's samples.
  std::vector<std::size_t> chunk_last_sample;
  /// The request's samples, as planned.
  std::vector<planner::TrajectorySample> samples;
  std::chrono::steady_clock::time_point start;
  /// The next chunk to send.
  std::size_t next = 0;
  bool began = false;
  /// Stopped before it began (TrajectoryStreamer::StopAll): only its end marker goes out.
  bool cancelled = false;

  bool done() const { return next >= chunks.size(); }
  /// The last sample sent so far (the first one before any was sent).
  const planner::TrajectorySample& last_sent() const {
    return next == 0 ? samples.front()
                     : samples[chunk_last_sample[std::min(next, chunks.size()) - 1]];
  }
};

/// Builds the messages of `request`, whose first sample is due at `start` (steady clock).
/// @throws std::invalid_argument when the request has no samples, a rate that is not a positive
///   finite number, sample times that are not finite and non-decreasing from 0, or samples whose
///   constraint size differs from parameter_names.
std::unique_ptr<PreparedStream> PrepareStream(const StreamRequest& request,
                                              std::chrono::steady_clock::time_point start);

/// Where a schedule's messages go: the streamer's DDS writers, or a test's recorder.
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  virtual void SendChunk(const deformd::msg::TrajectoryChunk& chunk) = 0;
  virtual void SendJointTrajectory(const trajectory_msgs::msg::JointTrajectory& trajectory) = 0;
  /// A stream ended: after its last chunk, or, `early` when it was replaced or stopped, just
  /// before its end marker is sent.
  virtual void Ended(const PreparedStream& /*stream*/, bool /*early*/) {}
};

/// The streams in flight, one per client, as the streaming thread keeps them. Not thread-safe.
class StreamSchedule {
 public:
  /// Takes `stream` in; a stream in flight for the same client is ended first (its end marker
  /// is sent) and counted as replaced. The new stream's JointTrajectory is sent at once.
  void Adopt(std::unique_ptr<PreparedStream> stream, StreamSink& sink);
  /// Sends every chunk due at `now`, in time order per stream; drops the streams that finished.
  /// Allocates nothing.
  void SendDue(std::chrono::steady_clock::time_point now, StreamSink& sink);
  /// Ends every stream in flight with its end marker, and tells each controller to hold the last
  /// sample it was sent (a one-point JointTrajectory).
  void EndAll(StreamSink& sink);
  /// Ends `stream`, which was never adopted, with its end marker alone (sequence number 0).
  void Cancel(PreparedStream& stream, StreamSink& sink);
  /// When the next chunk is due, if any stream is in flight.
  std::optional<std::chrono::steady_clock::time_point> NextDue() const;

  std::size_t in_flight() const { return streams_.size(); }
  std::uint64_t replaced() const { return replaced_; }
  std::uint64_t samples_sent() const { return samples_sent_; }

 private:
  void EndEarly(PreparedStream& stream, bool hold, StreamSink& sink);

  std::vector<std::unique_ptr<PreparedStream>> streams_;
  std::uint64_t replaced_ = 0;
  std::uint64_t samples_sent_ = 0;
};

}  // namespace deformd::service
