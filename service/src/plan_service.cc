#include "deformd/service/plan_service.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <iostream>
#include <sstream>
#include <utility>
#include <variant>

#include "deformd/service/topics.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using deformd::srv::Plan_Response;

constexpr std::size_t kLatencyWindow = 256;
// Requests taken off the wire wait here for the dispatcher; it answers them at once (refusal,
// BUSY or queued), so this only fills if the dispatcher stalls.
constexpr std::size_t kIntakeCapacity = 1024;
// How long a reply waits for the requester's reply reader to be discovered. Discovery is not
// symmetric: deformd can know a client's request writer before its reply reader, and a VOLATILE
// reply written then goes to nobody (the client waits for a reply that never comes). Only a
// requester without any reply reader ever waits this long.
constexpr std::chrono::milliseconds kRequesterReaderWait{2000};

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
  return r;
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

PlanService::PlanService(Participant& participant, const ServiceConfig& config, PlanFunction plan)
    : config_(config),
      plan_(std::move(plan)),
      request_topic_(participant, kPlanRequestTopic),
      reply_topic_(participant, kPlanReplyTopic),
      reply_writer_(reply_topic_, kServiceQos),
      request_reader_(request_topic_, kServiceQos, kIntakeCapacity, QueueOverflow::kRefuseNew),
      jobs_(config.request_queue) {
  latencies_ms_.reserve(kLatencyWindow);
  try {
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
}

void PlanService::Dispatch() {
  while (auto received = request_reader_.queue().Pop()) {
    const auto now = Clock::now();
    {
      std::lock_guard<std::mutex> lock(figures_mutex_);
      ++requests_received_;
    }
    auto checked = ValidatePlanRequest(received->data, config_);
    if (auto* refusal = std::get_if<RequestRefusal>(&checked)) {
      Reply(received->sample_identity, FromRefusal(*refusal), now);
      continue;
    }
    auto& validated = std::get<ValidatedPlanRequest>(checked);
    std::ostringstream client;
    client << received->sample_identity.writer_guid();
    Job job{std::move(validated), received->sample_identity, PlanContext{client.str(), now}};
    const auto identity = job.identity;
    if (!jobs_.TryPush(std::move(job))) {
      Plan_Response busy;
      busy.status(deformd::srv::BUSY);
      busy.message("deformd is busy: " + std::to_string(jobs_.capacity()) +
                   " requests are already waiting; try again later");
      Reply(identity, busy, now);
    }
  }
}

void PlanService::Work() {
  while (auto job = jobs_.Pop()) {
    PlanOutcome outcome;
    if (!plan_) {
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
    Reply(job->identity, FromOutcome(outcome), job->context.received);
  }
}

void PlanService::Reply(const eprosima::fastrtps::rtps::SampleIdentity& identity,
                        const Plan_Response& reply, Clock::time_point received) {
  if (!reply_writer_.WaitForReaderOf(identity.writer_guid().guidPrefix, kRequesterReaderWait)) {
    std::cerr << "deformd: warning: the client " << identity.writer_guid()
              << " has no reply reader on " << kPlanReplyTopic
              << " after " << kRequesterReaderWait.count()
              << " ms; its reply goes to whoever listens\n";
  }
  eprosima::fastrtps::rtps::WriteParams params;
  params.related_sample_identity(identity);
  if (!reply_writer_.Write(reply, params)) {
    std::cerr << "deformd: warning: could not write a plan reply\n";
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
    latencies = latencies_ms_;
  }
  f.latency_p50_ms = Percentile(latencies, 0.50);
  f.latency_p99_ms = Percentile(latencies, 0.99);
  return f;
}

}  // namespace deformd::service
