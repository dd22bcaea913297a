// What a controller saw of deformd's trajectory streams (deformctl watch): per trajectory the
// samples in order, the chunks and the gaps in their sequence numbers, the final marker, and when
// each chunk arrived against when it was due; and the path files deformctl render reads (a watch
// capture, or plan-offline's JSON or CSV).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/service/client.h"

namespace deformd::service {

/// One trajectory as received.
struct CapturedTrajectory {
  std::uint64_t trajectory_id = 0;
  std::string object_id;
  double rate_hz = 0.0;
  /// The header stamp: the planned start, wall clock.
  std::chrono::system_clock::time_point start;
  std::vector<planner::TrajectorySample> samples;
  std::uint32_t chunks = 0;
  /// Missing sequence numbers, as [first, last] ranges, in order; and chunks that came again or
  /// out of order (sequence number below the next expected).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> gaps;
  std::uint32_t out_of_order = 0;
  bool final_received = false;
  /// Arrival of the first and last chunk with samples, wall clock.
  std::chrono::system_clock::time_point first_arrival;
  std::chrono::system_clock::time_point last_arrival;
  /// Per sample: arrival minus the time it was due (start + its time_from_start), s; > 0 is late.
  std::vector<double> lateness_s;

  /// Samples per second as they arrived: (samples - 1) / (last - first arrival); 0 for < 2.
  double measured_rate_hz() const;
};

/// The streams a watcher received, one CapturedTrajectory per trajectory id, in the order their
/// first chunk arrived.
class TrajectoryCapture {
 public:
  /// Adds one received chunk. Chunks of a trajectory after its final marker count as out of order.
  void Add(const ReceivedChunk& received);
  /// Trajectories whose final marker arrived.
  int finished() const;
  const std::vector<CapturedTrajectory>& trajectories() const { return trajectories_; }

 private:
  std::vector<CapturedTrajectory> trajectories_;
  std::map<std::uint64_t, std::size_t> index_;  // trajectory id -> position in trajectories_.
  std::map<std::uint64_t, std::uint32_t> next_sequence_;
};

/// The percentile q (0..1) of `values` (nearest rank); 0 when empty.
double Percentile(std::vector<double> values, double q);

/// Writes `trajectories` as a watch capture (JSON, "format": "deformd-trajectory-capture"), each
/// sample as plan-offline writes it (t, m, X_WO, X_WA1, X_WA2) plus its shape points "p_WS".
/// @throws std::runtime_error naming the file when it cannot be written.
void WriteCapture(const std::string& path, const std::vector<CapturedTrajectory>& trajectories);

/// A path read from a file: its samples (p_WS filled when the file holds shape points).
struct PathFile {
  std::string object_id;  // empty when the file does not say.
  std::vector<planner::TrajectorySample> samples;
};

/// Reads a watch capture (the trajectory `trajectory_id`, or when 0 the last one with samples),
/// or a plan-offline --out file (JSON array of samples, or CSV with a header).
/// @throws std::runtime_error naming the file and what is wrong (unreadable, not a path file, a
///   sample without a field, no samples, no trajectory with that id).
PathFile ReadPathFile(const std::string& path, std::uint64_t trajectory_id = 0);

}  // namespace deformd::service
