#include "deformd/service/trajectory_stream.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "deformd/planner/check.h"
#include "deformd/service/trajectory_streamer.h"
#include "ros_geometry.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;

builtin_interfaces::msg::Time ToStamp(std::chrono::system_clock::time_point t) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  builtin_interfaces::msg::Time stamp;
  const std::int64_t sec = ns >= 0 ? ns / 1000000000 : (ns - 999999999) / 1000000000;
  stamp.sec(static_cast<std::int32_t>(sec));
  stamp.nanosec(static_cast<std::uint32_t>(ns - sec * 1000000000));
  return stamp;
}

builtin_interfaces::msg::Duration ToDuration(double seconds) {
  const auto ns = static_cast<std::int64_t>(std::llround(seconds * 1e9));
  builtin_interfaces::msg::Duration d;
  d.sec(static_cast<std::int32_t>(ns / 1000000000));
  d.nanosec(static_cast<std::uint32_t>(ns % 1000000000));
  return d;
}

deformd::msg::TrajectorySample ToWire(const planner::TrajectorySample& s) {
  deformd::msg::TrajectorySample w;
  w.time_from_start_s(s.t);
  w.constraint().assign(s.m.data(), s.m.data() + s.m.size());
  w.object_pose(PoseMessage(s.X_WO));
  w.grasp1_pose(PoseMessage(s.X_WA1));
  w.grasp2_pose(PoseMessage(s.X_WA2));
  w.branch(static_cast<std::uint8_t>(std::clamp(s.branch, 0, 255)));
  w.shape_points().reserve(s.p_WS.size());
  for (const Eigen::Vector3d& p : s.p_WS) {
    geometry_msgs::msg::Point point;
    SetXyz(point, p);
    w.shape_points().push_back(point);
  }
  return w;
}

void Validate(const StreamRequest& r) {
  DEFORMD_REQUIRE(!r.samples.empty(), "trajectory stream: the trajectory has no samples");
  DEFORMD_REQUIRE(std::isfinite(r.rate_hz) && r.rate_hz > 0.0,
                  "trajectory stream: rate_hz must be a positive number of Hz, got " +
                      std::to_string(r.rate_hz));
  double previous = 0.0;
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    const planner::TrajectorySample& s = r.samples[i];
    DEFORMD_REQUIRE(std::isfinite(s.t) && s.t >= previous,
                    "trajectory stream: sample " + std::to_string(i) + " has time " +
                        std::to_string(s.t) + " s; times must be finite and non-decreasing from 0");
    previous = s.t;
    DEFORMD_REQUIRE(static_cast<std::size_t>(s.m.size()) == r.parameter_names.size(),
                    "trajectory stream: sample " + std::to_string(i) + " has " +
                        std::to_string(s.m.size()) + " constraint values, but " +
                        std::to_string(r.parameter_names.size()) + " parameter names were given");
  }
}

// Joint velocities by central differences over time; zero at both ends (the parameterisation
// runs rest to rest) and across samples that share a time.
std::vector<Eigen::VectorXd> JointVelocities(const std::vector<Eigen::VectorXd>& q,
                                             const std::vector<planner::TrajectorySample>& s) {
  std::vector<Eigen::VectorXd> v(q.size(), Eigen::VectorXd::Zero(q.front().size()));
  for (std::size_t i = 1; i + 1 < q.size(); ++i) {
    const double dt = s[i + 1].t - s[i - 1].t;
    if (dt > 0.0) {
      v[i] = (q[i + 1] - q[i - 1]) / dt;
    }
  }
  return v;
}

}  // namespace

std::string TrajectoryFrameId(const std::string& object_id, std::uint64_t trajectory_id) {
  return "deformd/" + object_id + "/trajectory/" + std::to_string(trajectory_id);
}

geometry_msgs::msg::Pose PoseMessage(const planner::Pose& X) {
  geometry_msgs::msg::Pose pose;
  SetXyz(pose.position(), X.translation());
  SetRotation(pose.orientation(), X.rotation());
  return pose;
}

std::optional<std::uint64_t> TrajectoryIdOfFrameId(const std::string& frame_id) {
  static const std::string kPrefix = "deformd/";
  static const std::string kMiddle = "/trajectory/";
  const std::size_t middle = frame_id.rfind(kMiddle);
  if (frame_id.rfind(kPrefix, 0) != 0 || middle == std::string::npos || middle < kPrefix.size()) {
    return std::nullopt;
  }
  const std::string digits = frame_id.substr(middle + kMiddle.size());
  if (digits.empty() || digits.size() > 20 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  errno = 0;
  const unsigned long long id = std::strtoull(digits.c_str(), nullptr, 10);
  if (errno == ERANGE) {
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(id);
}

std::size_t SamplesPerChunk(double rate_hz) {
  return static_cast<std::size_t>(std::max(1.0, std::ceil(rate_hz / kMaxChunkRateHz - 1e-9)));
}

std::vector<std::string> JointNames(const std::vector<std::string>& parameter_names) {
  std::vector<std::string> names = parameter_names;
  for (const char* n :
       {"object_x", "object_y", "object_z", "object_rx", "object_ry", "object_rz"}) {
    names.emplace_back(n);
  }
  return names;
}

Eigen::VectorXd JointPositions(const planner::TrajectorySample& sample) {
  Eigen::VectorXd q(sample.m.size() + 6);
  q.head(sample.m.size()) = sample.m;
  q.segment<3>(sample.m.size()) = sample.X_WO.translation();
  const Eigen::AngleAxisd aa(sample.X_WO.rotation());
  q.tail<3>() = aa.angle() * aa.axis();
  return q;
}

std::unique_ptr<PreparedStream> PrepareStream(const StreamRequest& request,
                                              std::chrono::steady_clock::time_point start) {
  Validate(request);
  auto out = std::make_unique<PreparedStream>();
  out->client = request.client;
  out->object_id = request.object_id;
  out->trajectory_id = request.trajectory_id;
  out->start = start;
  out->samples = request.samples;

  std_msgs::msg::Header header;
  header.stamp(ToStamp(request.start));
  header.frame_id(kWorldFrame);

  deformd::msg::TrajectoryChunk blank;
  blank.header(header);
  blank.object_id(request.object_id);
  blank.trajectory_id(request.trajectory_id);
  blank.rate_hz(request.rate_hz);

  const std::size_t per_chunk = SamplesPerChunk(request.rate_hz);
  const std::size_t n = request.samples.size();
  const std::size_t num_chunks = (n + per_chunk - 1) / per_chunk;
  out->chunks.reserve(num_chunks);
  out->send_offsets.reserve(num_chunks);
  out->chunk_last_sample.reserve(num_chunks);
  for (std::size_t k = 0; k < num_chunks; ++k) {
    const std::size_t first = k * per_chunk;
    const std::size_t last = std::min(n, first + per_chunk) - 1;
    deformd::msg::TrajectoryChunk chunk = blank;
    chunk.sequence_number(static_cast<std::uint32_t>(k));
    chunk.is_final(k + 1 == num_chunks);
    chunk.samples().reserve(last - first + 1);
    for (std::size_t i = first; i <= last; ++i) {
      chunk.samples().push_back(ToWire(request.samples[i]));
    }
    out->chunks.push_back(std::move(chunk));
    out->send_offsets.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(request.samples[first].t)));
    out->chunk_last_sample.push_back(last);
  }
  out->end_marker = blank;
  out->end_marker.is_final(true);

  std::vector<Eigen::VectorXd> q;
  q.reserve(n);
  for (const planner::TrajectorySample& s : request.samples) {
    q.push_back(JointPositions(s));
  }
  const std::vector<Eigen::VectorXd> v = JointVelocities(q, request.samples);
  out->joint_trajectory.header(header);
  out->joint_trajectory.header().frame_id(
      TrajectoryFrameId(request.object_id, request.trajectory_id));
  out->joint_trajectory.joint_names(JointNames(request.parameter_names));
  out->joint_trajectory.points().reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    trajectory_msgs::msg::JointTrajectoryPoint point;
    point.positions().assign(q[i].data(), q[i].data() + q[i].size());
    point.velocities().assign(v[i].data(), v[i].data() + v[i].size());
    point.time_from_start(ToDuration(request.samples[i].t));
    out->joint_trajectory.points().push_back(std::move(point));
  }

  // Stamp 0 means "now" to joint_trajectory_controller: go to the last sample sent and stay.
  out->hold.header().frame_id(out->joint_trajectory.header().frame_id());
  out->hold.joint_names(out->joint_trajectory.joint_names());
  trajectory_msgs::msg::JointTrajectoryPoint hold_point;
  hold_point.positions().assign(q.front().size(), 0.0);
  hold_point.velocities().assign(q.front().size(), 0.0);
  hold_point.time_from_start(ToDuration(1.0 / request.rate_hz));
  out->hold.points().push_back(std::move(hold_point));
  return out;
}

void StreamSchedule::Adopt(std::unique_ptr<PreparedStream> stream, StreamSink& sink) {
  for (auto it = streams_.begin(); it != streams_.end(); ++it) {
    if ((*it)->client == stream->client) {
      EndEarly(**it, false, sink);
      ++replaced_;
      *it = std::move(stream);
      sink.SendJointTrajectory((*it)->joint_trajectory);
      (*it)->began = true;
      return;
    }
  }
  sink.SendJointTrajectory(stream->joint_trajectory);
  stream->began = true;
  streams_.push_back(std::move(stream));
}

void StreamSchedule::SendDue(std::chrono::steady_clock::time_point now, StreamSink& sink) {
  for (const auto& stream : streams_) {
    PreparedStream& s = *stream;
    while (!s.done() && s.start + s.send_offsets[s.next] <= now) {
      sink.SendChunk(s.chunks[s.next]);
      samples_sent_ += s.chunks[s.next].samples().size();
      ++s.next;
      if (s.done()) {
        sink.Ended(s, false);
      }
    }
  }
  streams_.erase(std::remove_if(streams_.begin(), streams_.end(),
                                [](const std::unique_ptr<PreparedStream>& s) { return s->done(); }),
                 streams_.end());
}

void StreamSchedule::EndAll(StreamSink& sink) {
  for (const auto& stream : streams_) {
    EndEarly(*stream, true, sink);
  }
  streams_.clear();
}

void StreamSchedule::Cancel(PreparedStream& stream, StreamSink& sink) {
  EndEarly(stream, false, sink);
}

std::optional<std::chrono::steady_clock::time_point> StreamSchedule::NextDue() const {
  std::optional<Clock::time_point> due;
  for (const auto& stream : streams_) {
    if (!stream->done()) {
      const Clock::time_point t = stream->start + stream->send_offsets[stream->next];
      if (!due || t < *due) {
        due = t;
      }
    }
  }
  return due;
}

void StreamSchedule::EndEarly(PreparedStream& s, bool hold, StreamSink& sink) {
  if (s.done()) {
    return;  // Its last chunk, with the final marker, already went out.
  }
  // Told first, so whoever sees the final marker also sees where the stream ended.
  sink.Ended(s, true);
  s.end_marker.sequence_number(static_cast<std::uint32_t>(s.next));
  sink.SendChunk(s.end_marker);
  if (hold) {
    const std::size_t i = s.next == 0 ? 0 : s.chunk_last_sample[s.next - 1];
    const std::vector<double>& at = s.joint_trajectory.points()[i].positions();
    std::copy(at.begin(), at.end(), s.hold.points().front().positions().begin());
    sink.SendJointTrajectory(s.hold);
  }
  s.next = s.chunks.size();
}

}  // namespace deformd::service
