#include "deformd/service/serve.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/service/config.h"
#include "deformd/service/daemon.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/log.h"
#include "deformd/service/plan_service.h"
#include "deformd/service/planners.h"
#include "deformd/service/ros_graph.h"
#include "deformd/service/served_qos.h"
#include "deformd/service/topics.h"
#include "deformd/service/trajectory_streamer.h"
#include "deformd/service/version.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;

// deformd's participant name, by which a starting deformd finds the others on its domain.
constexpr const char* kParticipantName = "deformd";
constexpr std::chrono::seconds kPeerHeartbeatWait{2};

sigset_t StopSignalSet() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

builtin_interfaces::msg::Time NowStamp() {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  builtin_interfaces::msg::Time t;
  t.sec(static_cast<std::int32_t>(ns / 1000000000));
  t.nanosec(static_cast<std::uint32_t>(ns % 1000000000));
  return t;
}

// Waits up to `timeout` for SIGINT/SIGTERM. @return the signal, or 0 when the time ran out.
int WaitForStopSignal(std::chrono::nanoseconds timeout) {
  const sigset_t set = StopSignalSet();
  if (timeout.count() < 0) {
    timeout = std::chrono::nanoseconds(0);
  }
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout.count() / 1000000000);
  ts.tv_nsec = static_cast<long>(timeout.count() % 1000000000);
  for (;;) {
    const int sig = sigtimedwait(&set, nullptr, &ts);
    if (sig > 0) {
      return sig;
    }
    if (errno == EAGAIN) {
      return 0;
    }
    if (errno != EINTR) {
      throw std::runtime_error(std::string("waiting for signals failed: ") + std::strerror(errno));
    }
  }
}

// Listens on the status topic for ha.peer_wait_s (heartbeats are latched: a deformd already
// running is heard as soon as it is discovered) and refuses to serve beside another deformd that
// serves one of the same objects, unless the two are a primary and a standby of different
// strengths. @throws std::runtime_error naming the other deformd and the objects.
void RefuseSecondInstance(const Participant& participant,
                          Topic<deformd::msg::ServiceStatusPubSubType>& status_topic,
                          const ServiceConfig& config, std::ostream& log) {
  Reader<deformd::msg::ServiceStatusPubSubType> reader(status_topic, kStatusQos, 64,
                                                       QueueOverflow::kDropOldest);
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(config.ha.peer_wait_s));
  // A deformd discovered within the wait whose heartbeat has not come yet (endpoint discovery
  // and the latched sample take a while longer on a loaded machine) is waited for a little
  // longer; not for long, since a killed deformd stays discovered, silent, for its participant
  // lease.
  const auto at_most = until + kPeerHeartbeatWait;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, deformd::msg::ServiceStatus> heard;
  for (;;) {
    const auto now = Clock::now();
    bool pending = false;
    for (const auto& prefix : participant.events().ParticipantsNamed(kParticipantName)) {
      pending = pending || heard.count(prefix) == 0;
    }
    if (now >= (pending ? at_most : until)) break;
    if (auto received = reader.queue().PopFor(std::chrono::milliseconds(20))) {
      heard[received->sample_identity.writer_guid().guidPrefix] = std::move(received->data);
    }
  }
  for (const auto& [prefix, status] : heard) {
    if (status.state() == "stopping") continue;
    std::string shared;
    for (const auto& object : status.objects()) {
      if (config.FindObject(object.object_id()) != nullptr) {
        shared += (shared.empty() ? "'" : ", '") + object.object_id() + "'";
      }
    }
    if (shared.empty()) continue;
    const std::string other_role = status.ha_role();
    std::ostringstream other;
    other << "another deformd (participant GUID " << prefix << ", "
          << (other_role.empty() ? std::string("without ha") : "ha.role " + other_role)
          << ", ownership strength " << status.ownership_strength() << ") already serves " << shared
          << " on DDS domain " << config.domain_id;
    const bool pair = config.ha.role != HaRole::kNone && !other_role.empty() &&
                      (config.ha.role == HaRole::kStandby || other_role == "standby") &&
                      status.ownership_strength() != config.ha.ownership_strength;
    if (!pair) {
      throw std::runtime_error(
          other.str() +
          "; two instances would answer every request twice and stream under the "
          "same trajectory ids. Stop it, serve other objects, or make the two a primary and a "
          "standby (ha: {role: primary} and ha: {role: standby}, with different "
          "ha.ownership_strength)");
    }
    log << "deformd: " << other.str() << "; serving beside it as " << HaRoleName(config.ha.role)
        << " with ownership strength " << config.ha.ownership_strength << std::endl;
  }
}

std::unique_ptr<Planners> LoadPlanners(const ServiceConfig& config, std::ostream& log) {
  // A library build can take minutes: a stop signal meanwhile ends the process at once. Nothing
  // is lost: a library is saved whole by one rename after its build, and what a killed save left
  // behind is removed at the next start.
  std::atomic<bool> loaded{false};
  std::thread watch([&loaded] {
    while (!loaded) {
      if (const int sig = WaitForStopSignal(std::chrono::milliseconds(100)); sig != 0) {
        Log(LogLevel::kInfo, std::string("deformd: stopping (") + strsignal(sig) +
                                 ") while loading the objects: nothing is kept of what was "
                                 "under way");
        std::_Exit(0);
      }
    }
  });
  std::unique_ptr<Planners> planners;
  try {
    planners = std::make_unique<Planners>(config, log);
  } catch (...) {
    loaded = true;
    watch.join();
    throw;
  }
  loaded = true;
  watch.join();
  return planners;
}

}  // namespace

void BlockStopSignals() {
  const sigset_t set = StopSignalSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void ValidateServeOptions(const ServeOptions& options) {
  if (!std::isfinite(options.run_for_s) || options.run_for_s < 0.0) {
    throw std::runtime_error("--run-for must be a number of seconds >= 0 (0: until stopped)");
  }
  if (!std::isfinite(options.status_period_s) || options.status_period_s < 0.01 ||
      options.status_period_s > 3600.0) {
    throw std::runtime_error("--status-period must be between 0.01 and 3600 seconds");
  }
  if (options.domain_id > kMaxDomainId) {
    throw std::runtime_error("--domain must be between 0 and " + std::to_string(kMaxDomainId));
  }
}

int Serve(const ServeOptions& given) {
  ServeOptions options = given;
  std::optional<ServiceConfig> config;
  if (!options.config.empty()) {
    config = LoadServiceConfig(options.config);
    options.profile = config->profile;
    options.domain_id = config->domain_id;
    options.status_period_s = config->status_period_s;
    if (options.security.enabled()) {
      throw std::runtime_error(
          "--keystore and --enclave do not go with --config: set them in the "
          "configuration's security section");
    }
    options.security = config->security;
  }
  ValidateServeOptions(options);
  SetUpLog(config ? config->log_level : LogLevel::kInfo);
  LoadProfiles(options.profile);
  Daemon daemon(options, std::move(config));
  return daemon.Run();
}

Daemon::Daemon(const ServeOptions& options, std::optional<ServiceConfig> config)
    : options_(options),
      config_(std::move(config)),
      planners_(config_ ? LoadPlanners(*config_, log_) : nullptr),
      start_(Clock::now()),
      participant_(options_.domain_id, kParticipantName, options_.security),
      status_topic_(participant_, kStatusTopic) {
  if (options_.security.enabled()) {
    log_ << "deformd: DDS Security from enclave " << options_.security.enclave << " of keystore "
         << options_.security.keystore << std::endl;
  }
  if (config_) {
    RefuseSecondInstance(participant_, status_topic_, *config_, log_);
  }
  EndpointQos status_qos = kStatusQos;
  status_qos.liveliness_lease_s = config_ ? config_->liveliness_lease_s : 1.0;
  status_writer_.emplace(status_topic_, status_qos);
  if (config_) {
    map_intake_ = std::make_unique<MapIntake>(participant_, *planners_, map_log_,
                                              OctomapReaderQos(config_->map_durability));
    streamer_ = std::make_unique<TrajectoryStreamer>(participant_, *config_);
    streamer_link_.Link(*planners_, *streamer_);
    Planners* p = planners_.get();
    plan_service_ = std::make_unique<PlanService>(
        participant_, *config_,
        [p](const ValidatedPlanRequest& request, const PlanContext& context) {
          return p->Plan(request, context);
        },
        kDefaultReplyReaderWait, [p] { return p->map_figures().version; });
  }
  // Last, once every endpoint exists: ros_discovery_info lists them.
  graph_.emplace(participant_, config_ ? config_->ros2_node_namespace : "/",
                 config_ ? config_->ros2_node_name : "deformd");
  if (!graph_->Publish()) {
    Log(LogLevel::kWarning, std::string("deformd: could not publish ") + kRosDiscoveryInfoTopic);
  }
  status_.version(kVersion);
  if (config_) {
    status_.ha_role(HaRoleName(config_->ha.role));
    status_.ownership_strength(config_->ha.ownership_strength);
  }
  status_.header().frame_id("world");
}

void Daemon::LogServing() {
  log_ << "deformd " << kVersion << ": serving on DDS domain " << options_.domain_id
       << " as participant " << status_writer_->guid().guidPrefix;
  if (config_ && config_->ha.role != HaRole::kNone) {
    log_ << " (ha " << HaRoleName(config_->ha.role) << ", ownership strength "
         << config_->ha.ownership_strength << ")";
  }
  log_ << ", heartbeat on " << kStatusTopic << " every " << options_.status_period_s << " s";
  if (options_.run_for_s > 0.0) {
    log_ << " for " << options_.run_for_s << " s" << std::endl;
  } else {
    log_ << " until SIGINT or SIGTERM" << std::endl;
  }
  if (plan_service_) {
    log_ << "deformd: maps on " << kOctomapTopic << "; plan requests on " << kPlanRequestTopic
         << ", replies on " << kPlanReplyTopic << " (" << config_->workers << " workers, queue of "
         << config_->request_queue << "); trajectories on " << kTrajectoryTopic << " and "
         << kJointTrajectoryTopic << std::endl;
  } else {
    log_ << "deformd: no --config: heartbeat only, no planning" << std::endl;
  }
}

void Daemon::FillFigures() {
  if (plan_service_) {
    const PlanServiceFigures f = plan_service_->figures();
    status_.queue_depth(f.queue_depth);
    status_.queue_capacity(f.queue_capacity);
    status_.requests_received(f.requests_received);
    status_.replies_sent(f.replies_sent);
    status_.latency_p50_ms(f.latency_p50_ms);
    status_.latency_p99_ms(f.latency_p99_ms);
    status_.requests_undecodable(f.requests_undecodable);
    status_.requests_bad_header(f.requests_bad_header);
  }
  if (streamer_) {
    status_.streams_refused(streamer_->figures().streams_refused);
  }
  status_.incompatible_qos(participant_.events().incompatible_qos());
  if (planners_) {
    const MapFigures m = planners_->map_figures();
    status_.has_map(m.has_map);
    status_.map_version(m.version);
    status_.map_age_s(m.age_s);
    status_.last_map_error(m.last_error);
    status_.objects().clear();
    for (const ObjectFigures& o : planners_->object_figures()) {
      deformd::msg::ObjectStatus object;
      object.object_id(o.object_id);
      object.library_deformations(o.library_deformations);
      object.library_edges(o.library_edges);
      object.roadmap_nodes(o.roadmap_nodes);
      object.roadmap_edges(o.roadmap_edges);
      object.memory_bytes(o.memory_bytes);
      object.max_memory_bytes(o.max_memory_bytes);
      status_.objects().push_back(object);
    }
    std::string state = m.has_map ? "serving" : "serving; no map yet";
    if (config_->ha.role == HaRole::kStandby) state += "; standby";
    status_.state(state);
  } else {
    status_.state("serving; heartbeat only (no --config)");
  }
}

int Daemon::Run() {
  LogServing();
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.status_period_s));
  const auto stop_at = start_ + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(options_.run_for_s));
  auto next = start_;
  int stop_signal = 0;
  for (;;) {
    const auto now = Clock::now();
    if (options_.run_for_s > 0.0 && now >= stop_at) {
      break;
    }
    if (now >= next) {
      status_.header().stamp(NowStamp());
      status_.uptime_s(std::chrono::duration<double>(now - start_).count());
      FillFigures();
      if (!status_writer_->Write(status_)) {
        Log(LogLevel::kWarning, "deformd: could not publish a heartbeat");
      }
      ++heartbeats_;
      while (next <= now) {
        next += period;  // Absolute schedule: no drift, no burst after a stall.
      }
    }
    auto wake = next;
    if (options_.run_for_s > 0.0 && stop_at < wake) {
      wake = stop_at;
    }
    stop_signal = WaitForStopSignal(wake - Clock::now());
    if (stop_signal != 0) {
      break;
    }
  }
  // What follows is the destructor's: see the members' order.
  log_ << "deformd: stopping ("
       << (stop_signal != 0 ? std::string(strsignal(stop_signal)) : "run time over")
       << "): refusing queued requests, cancelling running plans" << std::endl;
  farewell_.Arm();
  return 0;
}

void Daemon::SayFarewell() {
  // Keep what the roadmaps learnt in this map for the next start.
  if (planners_) {
    planners_->SaveRoadmaps(log_);
  }
  status_.header().stamp(NowStamp());
  status_.state("stopping");
  status_.uptime_s(std::chrono::duration<double>(Clock::now() - start_).count());
  status_writer_->Write(status_);
  status_writer_->WaitForAcknowledgments(std::chrono::milliseconds(500));
  log_ << "deformd: stopped after " << heartbeats_ << " heartbeats" << std::endl;
}

Daemon::Farewell::~Farewell() {
  if (!armed_) return;  // Run did not end normally: an exception is on its way out.
  try {
    daemon_.SayFarewell();
  } catch (const std::exception& e) {
    Log(LogLevel::kError, std::string("deformd: stopping: ") + e.what());
  }
}

void Daemon::StreamerLink::Link(Planners& planners, TrajectoryStreamer& streamer) {
  planners_ = &planners;
  planners.SetStreamer(&streamer);
}

Daemon::StreamerLink::~StreamerLink() {
  if (planners_ != nullptr) {
    planners_->SetStreamer(nullptr);
  }
}

}  // namespace deformd::service
