#include "deformd/service/plan_service.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <variant>
#include <vector>

#include "deformd/planner/check.h"
#include "deformd/service/log.h"
#include "deformd/service/served_qos.h"
#include "deformd/service/topics.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using deformd::srv::Plan_Response;

constexpr std::size_t kLatencyWindow = 256;
// Requests taken off the wire wait here for the dispatcher; it answers them at once (refusal,
// BUSY or queued), so this only fills if the dispatcher stalls.
constexpr std::size_t kIntakeCapacity = 1024;
// Replies that may wait for their requester's reply reader at once; one more is written at once.
constexpr std::size_t kLateReplyCapacity = 256;
// How often replies that wait for their requester's reply reader look again.
constexpr std::chrono::milliseconds kLateSlice{5};
// How long, at most, replies still wait for their requesters' reply readers once the service
// closes (so a stop stays well within a second).
constexpr std::chrono::milliseconds kClosingReaderWait{500};
// A standby remembers this many of the primary's latest replies, and looks at them this often.
constexpr std::size_t kAnsweredWindow = 1024;
constexpr std::chrono::milliseconds kStandbySlice{10};
// How often the queue is searched for requests whose deadline passed while they waited: a
// reply to such a request is at most this late.
constexpr std::chrono::milliseconds kExpirySlice{10};

Plan_Response FromRefusal(const RequestRefusal& refusal) {
  Plan_Response r;
  r.status(refusal.status);
  r.message(refusal.message);
  r.invalid_field(refusal.status == deformd::srv::INVALID_REQUEST ? refusal.field : "");
  return r;
}

Plan_Response FromOutcome(const PlanOutcome& o) {
  Plan_Response r;
  r.status(o.status);
  r.message(o.message);
  r.invalid_field(o.status == deformd::srv::INVALID_REQUEST ? o.invalid_field : "");
  r.map_version(o.map_version);
  r.plan_time_s(o.plan_time_s);
  r.roadmap_nodes(o.roadmap_nodes);
  r.roadmap_edges(o.roadmap_edges);
  r.trajectory_duration_s(o.trajectory_duration_s);
  r.distinct_deformations(o.distinct_deformations);
  r.trajectory_id(o.trajectory_id);
  r.validated(o.status == deformd::srv::SOLVED && o.validated);
  r.min_clearance_m(r.validated() ? o.min_clearance_m : 0.0);
  r.quality(o.status == deformd::srv::SOLVED ? o.quality : deformd::srv::BEST);
  r.length_bound(o.status == deformd::srv::SOLVED ? o.length_bound : 0.0);
  return r;
}

// One line per reply, so a user can find what deformd answered whom and in which map.
void LogReply(const std::string& client, const std::string& object, const Plan_Response& r) {
  std::ostringstream line;
  line << "deformd: plan " << (object.empty() ? "" : "for '" + object + "' ") << "from " << client
       << ": " << PlanStatusName(r.status());
  if (!r.invalid_field().empty()) line << " (" << r.invalid_field() << ")";
  line << " in map version " << r.map_version() << ": " << r.message();
  const bool trouble =
      r.status() == deformd::srv::INTERNAL || r.status() == deformd::srv::VALIDATION_FAILED;
  Log(trouble ? LogLevel::kWarning : LogLevel::kInfo, line.str());
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  const std::size_t i = std::min(k, v.size() - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

}  // namespace

PlanService::PlanService(Participant& participant, const ServiceConfig& config, PlanFunction plan,
                         std::chrono::milliseconds reply_reader_wait,
                         std::function<std::uint64_t()> map_version)
    : config_(config),
      plan_(std::move(plan)),
      map_version_(std::move(map_version)),
      domain_(participant.events()),
      request_topic_(participant, kPlanRequestTopic),
      reply_topic_(participant, kPlanReplyTopic),
      reply_writer_(reply_topic_, ServedQos(kServiceReplyQos, config, true)),
      request_reader_(request_topic_, kServiceQos, kIntakeCapacity, QueueOverflow::kRefuseNew),
      jobs_(config.request_queue),
      reply_reader_wait_(reply_reader_wait),
      late_replies_(kLateReplyCapacity) {
  DEFORMD_REQUIRE(reply_reader_wait.count() >= 0,
                  "the wait for a requester's reply reader must not be negative, got " +
                      std::to_string(reply_reader_wait.count()) + " ms");
  latencies_ms_.reserve(kLatencyWindow);
  if (config.ha.role == HaRole::kStandby) {
    EndpointQos qos = ServedQos(kServiceReplyQos, config, true);
    qos.depth = static_cast<std::int32_t>(kAnsweredWindow);
    primary_replies_ = std::make_unique<Reader<PlanReplyOnWireType>>(
        reply_topic_, qos, kAnsweredWindow, QueueOverflow::kDropOldest);
  }
  try {
    if (primary_replies_) {
      standby_ = std::thread([this] { Stand(); });
    }
    late_replier_ = std::thread([this] { WriteLateReplies(); });
    expirer_ = std::thread([this] { ExpireQueued(); });
    dispatcher_ = std::thread([this] { Dispatch(); });
    workers_.reserve(static_cast<std::size_t>(config.workers));
    for (int i = 0; i < config.workers; ++i) {
      workers_.emplace_back([this] { Work(); });
    }
  } catch (...) {
    StopThreads();  // No destructor runs for a half-built object: join what did start.
    throw;
  }
}

PlanService::~PlanService() { StopThreads(); }

void PlanService::StopThreads() {
  stopping_ = true;  // What is queued is refused, what runs ends at its next deadline check.
  request_reader_.queue().Close();  // The dispatcher drains what was taken, then ends.
  if (dispatcher_.joinable()) {
    dispatcher_.join();
  }
  jobs_.Close();  // Workers answer every queued job, then end.
  for (std::thread& t : workers_) {
    if (t.joinable()) {
      t.join();
    }
  }
  if (expirer_.joinable()) {
    expirer_.join();  // It ends once jobs_ is closed; its replies may still need the late replier.
  }
  late_replies_.Close();  // The late replier writes what waits, without waiting further.
  if (late_replier_.joinable()) {
    late_replier_.join();
  }
  // The last replies (the refusals of a stop among them) reach their readers before the writer
  // goes: a reliable sample not yet acknowledged is lost with its writer.
  reply_writer_.WaitForAcknowledgments(kClosingReaderWait);
  if (primary_replies_) {
    primary_replies_->queue().Close();  // What is held goes: a standby that stops answers nothing.
  }
  if (standby_.joinable()) {
    standby_.join();
  }
}

bool PlanService::PrimaryHolds(Clock::time_point now) {
  const auto& own = reply_writer_.guid().guidPrefix;
  for (const auto& guid : primary_replies_->writers_alive()) {
    if (guid.guidPrefix != own) {
      return true;
    }
  }
  // A writer matched but not yet asserted (its first assertion is up to a third of its lease
  // away) holds for one lease: a standby that has just come up must not answer beside a primary
  // it has not heard yet.
  const auto lease = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.liveliness_lease_s));
  for (const auto& guid : primary_replies_->writers_unheard(lease)) {
    if (guid.guidPrefix != own) {
      return true;
    }
  }
  const auto margin = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.liveliness_lease_s / 2.0));
  const auto gone = primary_replies_->last_writer_gone();
  return gone && now < *gone + margin;
}

void PlanService::Stand() {
  const auto& own = reply_writer_.guid().guidPrefix;
  for (;;) {
    auto seen = primary_replies_->queue().PopFor(kStandbySlice);
    if (!seen && primary_replies_->queue().closed()) {
      return;
    }
    std::vector<HeldReply> due;
    {
      std::lock_guard<std::mutex> lock(held_mutex_);
      for (; seen; seen = primary_replies_->queue().TryPop()) {
        if (seen->sample_identity.writer_guid().guidPrefix == own) continue;
        const auto& answered = seen->related_sample_identity;
        held_.erase(std::remove_if(held_.begin(), held_.end(),
                                   [&](const HeldReply& h) { return h.identity == answered; }),
                    held_.end());
        if (answered_.size() < kAnsweredWindow) {
          answered_.push_back(answered);
        } else {
          answered_[answered_next_] = answered;
        }
        answered_next_ = (answered_next_ + 1) % kAnsweredWindow;
      }
      const auto now = Clock::now();
      if (!held_.empty() && !PrimaryHolds(now)) {
        due.swap(held_);
      }
      // A reply the primary's answer to which was not seen here (a layout this reader does not
      // decode) goes once the primary lived past its request's longest deadline.
      const auto longest = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(config_.max_deadline_s + config_.liveliness_lease_s));
      held_.erase(std::remove_if(held_.begin(), held_.end(),
                                 [&](const HeldReply& h) { return now - h.received > longest; }),
                  held_.end());
    }
    for (const HeldReply& h : due) {
      Log(LogLevel::kInfo, "deformd: standby: the primary is lost; answering a request it left");
      Write(h.identity, h.reply, h.received, h.header);
    }
  }
}

void PlanService::Dispatch() {
  while (auto received = request_reader_.queue().Pop()) {
    const auto now = Clock::now();
    {
      std::lock_guard<std::mutex> lock(figures_mutex_);
      ++requests_received_;
    }
    std::optional<DecodedPlanRequest> decoded = Decode(*received, now);
    if (!decoded) {
      continue;
    }
    const ReplyHeader header = decoded->header;
    auto checked = ValidatePlanRequest(decoded->request, config_);
    if (auto* refusal = std::get_if<RequestRefusal>(&checked)) {
      Plan_Response reply = FromRefusal(*refusal);
      if (map_version_) reply.map_version(map_version_());
      std::ostringstream client;
      client << received->sample_identity.writer_guid();
      LogReply(client.str(), decoded->request.object_id(), reply);
      Reply(received->sample_identity, reply, now, header);
      continue;
    }
    auto& validated = std::get<ValidatedPlanRequest>(checked);
    std::ostringstream client;
    client << received->sample_identity.writer_guid();
    Job job{std::move(validated), received->sample_identity,
            PlanContext{client.str(), now, &stopping_}, header};
    const auto identity = job.identity;
    if (!jobs_.TryPush(std::move(job))) {
      Plan_Response busy;
      busy.status(deformd::srv::BUSY);
      if (map_version_) busy.map_version(map_version_());
      busy.message("deformd is busy: " + std::to_string(jobs_.capacity()) +
                   " requests are already waiting; try again later");
      LogReply(client.str(), decoded->request.object_id(), busy);
      Reply(identity, busy, now, header);
    }
  }
}

std::optional<DecodedPlanRequest> PlanService::Decode(
    const Received<SerializedPlanRequest>& received, Clock::time_point now) {
  const auto& writer = received.sample_identity.writer_guid();
  const auto vendor = domain_.VendorOf(writer.guidPrefix);
  const RequestLayout layout = vendor ? LayoutOfVendor(*vendor) : RequestLayout::kSampleIdentity;
  auto decoded = DecodePlanRequest(received.data.bytes, layout);
  if (auto* ok = std::get_if<DecodedPlanRequest>(&decoded)) {
    return std::move(*ok);
  }
  const auto& bad = std::get<UndecodableRequest>(decoded);
  if (bad.header_malformed) {
    std::ostringstream line;
    line << "deformd: refused a plan request from " << writer << " unanswered: " << bad.why
         << "; a reply could not be matched by its client";
    Log(LogLevel::kWarning, line.str());
    std::lock_guard<std::mutex> lock(figures_mutex_);
    ++requests_bad_header_;
    return std::nullopt;
  }
  {
    std::lock_guard<std::mutex> lock(figures_mutex_);
    ++requests_undecodable_;
  }
  Plan_Response r;
  r.status(deformd::srv::INVALID_REQUEST);
  r.message(bad.why);
  Reply(received.sample_identity, r, now, bad.header);
  return std::nullopt;
}

void PlanService::Work() {
  while (auto job = jobs_.Pop()) {
    PlanOutcome outcome;
    if (stopping_) {
      outcome.status = deformd::srv::BUSY;
      outcome.message = kStoppingMessage;
      if (map_version_) outcome.map_version = map_version_();
    } else if (!plan_) {
      outcome.status = deformd::srv::INTERNAL;
      outcome.message = kPlanningNotAvailable;
    } else {
      try {
        outcome = plan_(job->validated, job->context);
      } catch (const std::exception& e) {
        outcome = PlanOutcome{};
        outcome.status = deformd::srv::INTERNAL;
        outcome.message = std::string("planning failed: ") + e.what();
      }
    }
    const Plan_Response reply = FromOutcome(outcome);
    LogReply(job->context.client, job->validated.object->id, reply);
    Reply(job->identity, reply, job->context.received, job->header);
  }
}

void PlanService::ExpireQueued() {
  while (!jobs_.closed()) {
    std::this_thread::sleep_for(kExpirySlice);
    if (stopping_) {
      continue;  // A stop answers what is queued BUSY, as it says (the workers do).
    }
    const auto now = Clock::now();
    std::vector<Job> expired = jobs_.TakeIf([now](const Job& job) {
      return job.context.received + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(job.validated.deadline_s)) <=
             now;
    });
    for (const Job& job : expired) {
      PlanOutcome outcome;
      outcome.status = deformd::srv::DEADLINE;
      std::ostringstream message;
      message << "no path within the deadline of " << job.validated.deadline_s
              << " s: the request waited in the queue all along, every worker (" << config_.workers
              << ") busy with other plans; nothing was planned (raise the deadline, or the "
                 "workers in deformd's configuration)";
      outcome.message = message.str();
      if (map_version_) outcome.map_version = map_version_();
      const Plan_Response reply = FromOutcome(outcome);
      LogReply(job.context.client, job.validated.object->id, reply);
      Reply(job.identity, reply, job.context.received, job.header);
    }
  }
}

void PlanService::Reply(const eprosima::fastrtps::rtps::SampleIdentity& identity,
                        const Plan_Response& reply, Clock::time_point received,
                        const ReplyHeader& header) {
  const auto& participant = identity.writer_guid().guidPrefix;
  if (reply_writer_.WaitForReaderOf(participant, std::chrono::milliseconds(0))) {
    Send(identity, reply, received, SendCause::kReaderMatched, header);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(figures_mutex_);
    ++replies_waiting_;
  }
  if (!late_replies_.TryPush(
          LateReply{identity, reply, received, Clock::now() + reply_reader_wait_, header})) {
    {
      std::lock_guard<std::mutex> lock(figures_mutex_);
      --replies_waiting_;
    }
    Send(identity, reply, received, SendCause::kQueueFull, header);
  }
}

void PlanService::WriteLateReplies() {
  // Every waiting reply is looked at on each round, so one requester that never listens holds up
  // no other: a reply goes out within a slice of its reader being matched, or at its give_up time.
  // Once the service closes, a reply still waits a little (kClosingReaderWait) for its reader:
  // the requests refused at a stop are the newest, whose requesters are the least discovered.
  std::vector<LateReply> waiting;
  bool open = true;
  std::optional<Clock::time_point> closing_until;
  while (open || !waiting.empty()) {
    std::optional<LateReply> next =
        waiting.empty() ? late_replies_.Pop() : late_replies_.PopFor(kLateSlice);
    for (; next; next = late_replies_.TryPop()) waiting.push_back(std::move(*next));
    open = !late_replies_.closed();
    const auto now = Clock::now();
    if (!open && !closing_until) closing_until = now + kClosingReaderWait;
    for (auto it = waiting.begin(); it != waiting.end();) {
      const bool matched = reply_writer_.WaitForReaderOf(it->identity.writer_guid().guidPrefix,
                                                         std::chrono::milliseconds(0));
      const bool may_wait = open || now < *closing_until;
      if (!matched && may_wait && now < it->give_up) {
        ++it;
        continue;
      }
      {
        std::lock_guard<std::mutex> lock(figures_mutex_);
        --replies_waiting_;
      }
      Send(it->identity, it->reply, it->received,
           matched ? SendCause::kReaderMatched
                   : (open ? SendCause::kWaitRanOut : SendCause::kClosing),
           it->header);
      it = waiting.erase(it);
    }
  }
}

void PlanService::Send(const eprosima::fastrtps::rtps::SampleIdentity& identity,
                       const Plan_Response& reply, Clock::time_point received, SendCause cause,
                       const ReplyHeader& header) {
  if (cause != SendCause::kReaderMatched) {
    std::ostringstream line;
    line << "deformd: the client " << identity.writer_guid() << " has no reply reader on "
         << kPlanReplyTopic;
    switch (cause) {
      case SendCause::kWaitRanOut:
        line << " after " << reply_reader_wait_.count() << " ms";
        break;
      case SendCause::kClosing:
        line << " and the service is closing";
        break;
      case SendCause::kQueueFull:
        line << " and " << kLateReplyCapacity << " other replies are already waiting";
        break;
      case SendCause::kReaderMatched:
        break;
    }
    line << "; its reply goes to whoever listens";
    Log(LogLevel::kWarning, line.str());
  }
  if (primary_replies_) {
    std::lock_guard<std::mutex> lock(held_mutex_);
    if (std::find(answered_.begin(), answered_.end(), identity) != answered_.end()) {
      return;  // The primary answered it.
    }
    if (PrimaryHolds(Clock::now())) {
      held_.push_back(HeldReply{identity, reply, received, header});
      return;
    }
  }
  Write(identity, reply, received, header);
}

void PlanService::Write(const eprosima::fastrtps::rtps::SampleIdentity& identity,
                        const Plan_Response& reply, Clock::time_point received,
                        const ReplyHeader& header) {
  // The sample identity goes with either layout: rmw_fastrtps_cpp clients then pass over the
  // replies in rmw_cyclonedds_cpp's layout, and those clients over the others, by their header.
  eprosima::fastrtps::rtps::WriteParams params;
  params.related_sample_identity(identity);
  reply_writer_.SendHeartbeat();  // Before the reply: see kServiceReplyQos.
  if (!reply_writer_.Write(PlanReplyOnWire{reply, header}, params)) {
    Log(LogLevel::kWarning, "deformd: could not write a plan reply");
    return;
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - received).count();
  std::lock_guard<std::mutex> lock(figures_mutex_);
  ++replies_sent_;
  if (latencies_ms_.size() < kLatencyWindow) {
    latencies_ms_.push_back(ms);
  } else {
    latencies_ms_[latency_next_] = ms;
  }
  latency_next_ = (latency_next_ + 1) % kLatencyWindow;
}

PlanServiceFigures PlanService::figures() const {
  PlanServiceFigures f;
  f.queue_depth = static_cast<std::uint32_t>(jobs_.size());
  f.queue_capacity = static_cast<std::uint32_t>(jobs_.capacity());
  std::vector<double> latencies;
  {
    std::lock_guard<std::mutex> lock(figures_mutex_);
    f.requests_received = requests_received_;
    f.replies_sent = replies_sent_;
    f.replies_waiting_for_reader = replies_waiting_;
    f.requests_undecodable = requests_undecodable_;
    f.requests_bad_header = requests_bad_header_;
    latencies = latencies_ms_;
  }
  f.latency_p50_ms = Percentile(latencies, 0.50);
  f.latency_p99_ms = Percentile(latencies, 0.99);
  return f;
}

}  // namespace deformd::service
