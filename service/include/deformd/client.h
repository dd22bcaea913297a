// The C++ client of deformd: ask for plans over the ROS 2 style service (rq/deformd/planRequest,
// rr/deformd/planReply), read the status heartbeat, publish OctoMaps on rt/octomap_binary. It joins
// the DDS domain through a deformd Fast DDS profile, like deformd itself. deformctl is built on it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "deformd/msg/ServiceStatus.h"
#include "deformd/msg/TrajectoryChunk.h"
#include "deformd/service/security.h"
#include "deformd/srv/Plan.h"
#include "octomap_msgs/msg/Octomap.h"

namespace deformd::service {

/// A chunk of a trajectory stream as a controller received it.
struct ReceivedChunk {
  deformd::msg::TrajectoryChunk chunk;
  /// When it arrived, on the wall clock (the clock of the chunk's header stamp).
  std::chrono::system_clock::time_point received;
};

/// One client of one deformd. Not thread-safe: use it from one thread at a time. Move-only.
class Client {
 public:
  /// Joins `domain_id` with the profile file `profile` (empty: FASTRTPS_DEFAULT_PROFILES_FILE),
  /// with DDS Security from `security`'s enclave when it names a keystore (what the enclave's
  /// permissions deny, e.g. PublishMap for a client enclave, fails).
  /// @throws std::runtime_error when no deformd profile can be loaded, the domain id is out of
  ///   range, the enclave is incomplete, or Fast DDS refuses.
  Client(const std::string& profile, std::uint32_t domain_id,
         const SecurityOptions& security = SecurityOptions());
  ~Client();
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  /// Waits until a deformd plan service is matched (its request reader and reply writer).
  /// @return false when none appeared within `timeout`.
  bool WaitForService(std::chrono::milliseconds timeout);

  /// Sends `request` and waits for the reply to it (the one whose related sample identity is this
  /// request's; replies to earlier requests that timed out are skipped).
  /// @return nothing when no reply came within `timeout`.
  std::optional<deformd::srv::Plan_Response> Plan(const deformd::srv::Plan_Request& request,
                                                  std::chrono::milliseconds timeout);

  /// The next heartbeat on rt/deformd/status (the latest one at once, if deformd runs).
  std::optional<deformd::msg::ServiceStatus> WaitForStatus(std::chrono::milliseconds timeout);

  /// Subscribes to rt/deformd/trajectory (RELIABLE, VOLATILE, keep all): from now on every chunk
  /// received waits for NextTrajectoryChunk, up to `queue_capacity` chunks; past that new chunks
  /// are refused and counted (trajectory_chunks_refused). Calling it again does nothing.
  /// @throws std::invalid_argument when queue_capacity is 0, std::runtime_error when Fast DDS
  ///   refuses.
  void SubscribeTrajectory(std::size_t queue_capacity = 65536);
  /// Waits until `writers` trajectory writers (deformd streamers) are matched.
  /// @return false when fewer appeared within `timeout`. @throws std::logic_error before
  ///   SubscribeTrajectory.
  bool WaitForTrajectoryWriters(int writers, std::chrono::milliseconds timeout);
  /// The next chunk received, in arrival order; nothing when none came within `timeout`.
  /// @throws std::logic_error before SubscribeTrajectory.
  std::optional<ReceivedChunk> NextTrajectoryChunk(std::chrono::milliseconds timeout);
  /// Chunks refused because the queue was full (0 before SubscribeTrajectory).
  std::size_t trajectory_chunks_refused() const;

  /// Publishes `map` on rt/octomap_binary (RELIABLE, TRANSIENT_LOCAL, depth 1) once `readers`
  /// subscribers are matched, and waits until they acknowledged it.
  /// @return false when fewer readers appeared or acknowledged within `timeout`.
  /// @throws std::runtime_error when Fast DDS refuses the map writer (under DDS Security: the
  ///   enclave may not publish maps).
  bool PublishMap(const octomap_msgs::msg::Octomap& map, int readers,
                  std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace deformd::service
