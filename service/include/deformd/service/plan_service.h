// The planning endpoint of deformd, a ROS 2 style service on rq/deformd/planRequest and
// rr/deformd/planReply: every request gets exactly one reply, carrying the request's sample
// identity (as rmw_fastrtps does). Threads (DESIGN.md §7): the reader's listener only queues; one
// dispatcher thread checks each request at the boundary and answers refusals at once, or queues it
// for the workers; a full queue answers BUSY rather than growing; a pool of workers plans; a reply
// whose requester's reply reader is not discovered yet waits on its own thread, a request whose
// deadline passes while it waits for a worker is answered DEADLINE then (not when a worker frees),
// so a client without a reply reader never holds up anyone else's replies. Requests come in the
// layout of the client's middleware (request_layout.h) and each reply goes out in the layout its
// request came in; a request that does not decode is answered INVALID_REQUEST when its layout lets
// the reply reach the client, and otherwise logged and counted.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "deformd/service/bounded_queue.h"
#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/request_layout.h"
#include "deformd/srv/PlanPubSubTypes.h"

namespace deformd::service {

/// What planning a validated request produced; becomes the reply's fields.
struct PlanOutcome {
  deformd::srv::PlanStatus status = deformd::srv::INTERNAL;
  std::string message;
  /// For INVALID_REQUEST: the request field at fault.
  std::string invalid_field;
  std::uint64_t map_version = 0;
  /// Wall time spent planning and time-parameterising, s.
  double plan_time_s = 0.0;
  std::uint32_t roadmap_nodes = 0;
  std::uint32_t roadmap_edges = 0;
  double trajectory_duration_s = 0.0;
  std::uint32_t distinct_deformations = 0;
  std::uint64_t trajectory_id = 0;
  /// The independent validator passed the trajectory streamed, and the least clearance it
  /// established along it, m (0 when not validated).
  bool validated = false;
  double min_clearance_m = 0.0;
  /// Wall time of that validation, s (part of plan_time_s).
  double validation_time_s = 0.0;
  /// For SOLVED: what the path is and its proven length bound (planner::PlanResult's).
  deformd::srv::PathQuality quality = deformd::srv::BEST;
  double length_bound = 0.0;
};

/// Who asked and when, besides what: the request writer's GUID as text (a client's identity for
/// its trajectory stream and "where the last trajectory ended"), and when the request was taken
/// from the reader (its deadline runs from then).
struct PlanContext {
  std::string client;
  std::chrono::steady_clock::time_point received;
  /// True once the service is stopping: planning ends at its next deadline check, and nothing is
  /// streamed. Null: never.
  const std::atomic<bool>* stopping = nullptr;
};

inline constexpr const char* kStoppingMessage =
    "deformd is stopping: this request was not planned; send it again to a deformd that serves "
    "(a standby takes over once this one's liveliness lease has passed)";

/// The planning itself, from a request that passed the boundary checks to its outcome. Called on
/// worker threads, several at once: it must be thread-safe. When empty, every valid request is
/// answered INTERNAL with kPlanningNotAvailable.
using PlanFunction = std::function<PlanOutcome(const ValidatedPlanRequest&, const PlanContext&)>;

/// How long a reply waits for the requester's reply reader to be discovered before it is written
/// anyway. Discovery is not symmetric: deformd can know a client's request writer before its reply
/// reader, and a VOLATILE reply written then reaches nobody. Only a requester that has no reply
/// reader at all waits this long (rmw_fastrtps guards ROS 2 services the same way).
inline constexpr std::chrono::milliseconds kDefaultReplyReaderWait{2000};

inline constexpr const char* kPlanningNotAvailable =
    "planning is not available: no planner is connected to this deformd yet";

/// Counters and recent latencies, for the heartbeat.
struct PlanServiceFigures {
  std::uint32_t queue_depth = 0;
  std::uint32_t queue_capacity = 0;
  std::uint64_t requests_received = 0;
  std::uint64_t replies_sent = 0;
  /// Replies waiting for their requester's reply reader to be discovered.
  std::uint32_t replies_waiting_for_reader = 0;
  /// Requests whose bytes did not decode as a Plan_Request (each answered INVALID_REQUEST).
  std::uint64_t requests_undecodable = 0;
  /// Requests refused unanswered: their rmw_cyclonedds_cpp request header was malformed, so no
  /// reply could be matched by the client (each logged).
  std::uint64_t requests_bad_header = 0;
  /// Request taken from the reader to reply written, over the last 256 requests, ms.
  double latency_p50_ms = 0.0;
  double latency_p99_ms = 0.0;
};

class PlanService {
 public:
  /// Creates the endpoints on `participant` and starts the dispatcher and config.workers workers.
  /// `config` must outlive the service. `reply_reader_wait` bounds how long a reply waits for its
  /// requester's reply reader. @throws std::runtime_error when Fast DDS refuses, or
  /// std::invalid_argument for a negative wait.
  /// `map_version`, when given, names the map in force in the replies the service refuses
  /// itself (malformed requests, BUSY); thread-safe.
  PlanService(Participant& participant, const ServiceConfig& config, PlanFunction plan,
              std::chrono::milliseconds reply_reader_wait = kDefaultReplyReaderWait,
              std::function<std::uint64_t()> map_version = {});
  /// Stops taking requests, answers every request already queued BUSY with kStoppingMessage,
  /// cancels the plans running (each answered at its next deadline check), writes the replies
  /// still waiting for a reader at once, and joins the threads.
  ~PlanService();
  PlanService(const PlanService&) = delete;
  PlanService& operator=(const PlanService&) = delete;

  PlanServiceFigures figures() const;

 private:
  /// The header a reply carries before it (the request's, in rmw_cyclonedds_cpp's layout).
  using ReplyHeader = std::optional<CycloneRequestHeader>;

  struct Job {
    ValidatedPlanRequest validated;
    eprosima::fastrtps::rtps::SampleIdentity identity;
    PlanContext context;
    ReplyHeader header;
  };

  /// A reply whose requester's reply reader is not matched yet.
  struct LateReply {
    eprosima::fastrtps::rtps::SampleIdentity identity;
    deformd::srv::Plan_Response reply;
    std::chrono::steady_clock::time_point received;
    std::chrono::steady_clock::time_point give_up;
    ReplyHeader header;
  };

  void Dispatch();
  void StopThreads();
  void Work();
  /// Answers DEADLINE, at its deadline, every queued request no worker took in time.
  void ExpireQueued();
  void WriteLateReplies();
  /// Writes the reply at once when the requester's reply reader is matched; otherwise hands it to
  /// the late-reply thread (or, with that queue full, writes it at once with a warning).
  void Reply(const eprosima::fastrtps::rtps::SampleIdentity& identity,
             const deformd::srv::Plan_Response& reply,
             std::chrono::steady_clock::time_point received, const ReplyHeader& header);
  /// Decodes a request in its writer's layout; answers or counts one that does not decode.
  std::optional<DecodedPlanRequest> Decode(const Received<SerializedPlanRequest>& received,
                                           std::chrono::steady_clock::time_point now);
  /// Why a reply is written: its requester's reply reader is matched, or it is written without
  /// one (the wait ran out, the service is closing, or the late-reply queue is full).
  enum class SendCause { kReaderMatched, kWaitRanOut, kClosing, kQueueFull };
  void Send(const eprosima::fastrtps::rtps::SampleIdentity& identity,
            const deformd::srv::Plan_Response& reply,
            std::chrono::steady_clock::time_point received, SendCause cause,
            const ReplyHeader& header);
  void Write(const eprosima::fastrtps::rtps::SampleIdentity& identity,
             const deformd::srv::Plan_Response& reply,
             std::chrono::steady_clock::time_point received, const ReplyHeader& header);

  /// A standby's reply, held while a primary lives: written when the primary is lost without
  /// having answered it, dropped when the primary's reply to the same request is seen. Clients
  /// take only the strongest live writer's replies (EXCLUSIVE ownership), but the first reply a
  /// client's reader ever gets makes its writer the owner: unheld, a standby faster than its
  /// primary would answer a new client first, and the primary's reply would follow.
  struct HeldReply {
    eprosima::fastrtps::rtps::SampleIdentity identity;
    deformd::srv::Plan_Response reply;
    std::chrono::steady_clock::time_point received;
    ReplyHeader header;
  };
  /// ha.role standby: keeps `held_` against the primary's replies and liveliness.
  void Stand();
  /// True while another reply writer lives, and for half a lease after it was lost (so that
  /// every client's reader has seen it lost before this one's replies arrive).
  bool PrimaryHolds(std::chrono::steady_clock::time_point now);

  const ServiceConfig& config_;
  const PlanFunction plan_;
  std::atomic<bool> stopping_{false};
  const std::function<std::uint64_t()> map_version_;
  const DomainEvents& domain_;  // The requesters' vendors, hence their layouts.
  Topic<SerializedPlanRequestType> request_topic_;
  Topic<PlanReplyOnWireType> reply_topic_;
  Writer<PlanReplyOnWireType> reply_writer_;
  Reader<SerializedPlanRequestType> request_reader_;
  BoundedQueue<Job> jobs_;
  const std::chrono::milliseconds reply_reader_wait_;
  BoundedQueue<LateReply> late_replies_;
  // ha.role standby only: the primary's replies as seen here, and the replies held.
  std::unique_ptr<Reader<PlanReplyOnWireType>> primary_replies_;
  std::mutex held_mutex_;
  std::vector<HeldReply> held_;
  std::vector<eprosima::fastrtps::rtps::SampleIdentity> answered_;  // Ring, by the primary.
  std::size_t answered_next_ = 0;

  mutable std::mutex figures_mutex_;
  std::uint64_t requests_received_ = 0;
  std::uint64_t replies_sent_ = 0;
  std::uint32_t replies_waiting_ = 0;
  std::uint64_t requests_undecodable_ = 0;
  std::uint64_t requests_bad_header_ = 0;
  std::vector<double> latencies_ms_;  // Ring of the last kLatencyWindow.
  std::size_t latency_next_ = 0;

  // Last: started after everything they use exists, joined in the destructor before it goes.
  std::thread dispatcher_;
  std::vector<std::thread> workers_;
  std::thread late_replier_;
  std::thread expirer_;
  std::thread standby_;
};

}  // namespace deformd::service
