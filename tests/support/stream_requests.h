// Streams for the streaming tests, the stream driver and service_bench: n samples at a rate, the
// constraint and the object placement moving by a fixed step per sample, so a test can say what
// each sample holds.
#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <string>

#include "deformd/service/trajectory_streamer.h"

namespace deformd::testing {

struct LinearMotion {
  double m0 = 0.5;                                        // d of sample 0, m.
  double dm = 0.001;                                      // d grows by this per sample.
  Eigen::Vector3d p0 = Eigen::Vector3d(0.0, 0.0, 0.1);    // origin of O at sample 0, m.
  Eigen::Vector3d dp = Eigen::Vector3d(0.001, 0.0, 0.0);  // it moves by this per sample.
  double yaw_step = 0.0;                                  // rad per sample about z.
  /// Two shape points per sample: O's origin and 0.1 m along its x.
  bool shape_points = false;
};

/// A stream for `client` of `n` samples 1/rate_hz apart from `start`, object "plate" with the one
/// parameter "d" (the paper's steel plate).
inline service::StreamRequest LinearStream(const std::string& client, std::uint64_t id, int n,
                                           double rate_hz,
                                           std::chrono::system_clock::time_point start,
                                           const LinearMotion& motion = {}) {
  service::StreamRequest r;
  r.client = client;
  r.object_id = "plate";
  r.trajectory_id = id;
  r.rate_hz = rate_hz;
  r.parameter_names = {"d"};
  r.start = start;
  for (int i = 0; i < n; ++i) {
    planner::TrajectorySample s;
    s.t = i / rate_hz;
    s.m = Eigen::VectorXd::Constant(1, motion.m0 + motion.dm * i);
    s.X_WO = planner::Pose::Identity();
    s.X_WO.translation() = motion.p0 + motion.dp * i;
    s.X_WO.rotate(Eigen::AngleAxisd(motion.yaw_step * i, Eigen::Vector3d::UnitZ()));
    s.X_WA1 = s.X_WO;
    s.X_WA2 = s.X_WO;
    if (motion.shape_points) {
      s.p_WS = {s.X_WO.translation(), s.X_WO * Eigen::Vector3d(0.1, 0.0, 0.0)};
    }
    r.samples.push_back(s);
  }
  return r;
}

}  // namespace deformd::testing
