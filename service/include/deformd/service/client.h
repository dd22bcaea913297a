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

/// What a client's readers ask of deformd's writers.
struct ClientQos {
  /// EXCLUSIVE ownership on replies and trajectories, as a deformd with an ha role offers them
  /// (a reader asking for SHARED, the default, matches only a deformd without ha).
  bool exclusive_ownership = false;
  /// The liveliness lease asked of deformd's writers, s: a deformd that says nothing for this
  /// long is reported lost (services_lost). At least deformd's dds.liveliness_lease_s, or the
  /// readers do not match. 0: none asked, nothing reported.
  double liveliness_lease_s = 1.0;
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
  /// The same, with readers asking `qos`. @throws also std::invalid_argument for a negative or
  ///   non-finite lease.
  Client(const std::string& profile, std::uint32_t domain_id, const ClientQos& qos,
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
  /// The participant GUID of the deformd whose reply Plan returned last, as text ("" before).
  const std::string& last_replier() const;

  /// The next heartbeat on rt/deformd/status (the latest one at once, if deformd runs).
  std::optional<deformd::msg::ServiceStatus> WaitForStatus(std::chrono::milliseconds timeout);

  /// Times a deformd's heartbeat writer missed its liveliness lease (ClientQos) since this client
  /// was made: the deformd died, hung or lost its network. A deformd that stops normally is not
  /// counted (its last heartbeat says "stopping").
  std::uint64_t services_lost() const;
  /// Waits until services_lost() exceeds `seen`. @return false when it did not within `timeout`.
  bool WaitForServiceLost(std::uint64_t seen, std::chrono::milliseconds timeout);
  /// The GUID of the deformd lost last, as text ("" before any).
  std::string last_service_lost() const;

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
