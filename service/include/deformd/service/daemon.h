// The deformd daemon while it serves: the objects' planners, the DDS participant and every
// endpoint, and the heartbeat. Its members are declared in the order they start, so C++ destroys
// them, and so shuts the service down, in the reverse order (see the comments at each member).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "deformd/msg/ServiceStatus.h"
#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/log.h"
#include "deformd/service/plan_service.h"
#include "deformd/service/planners.h"
#include "deformd/service/ros_graph.h"
#include "deformd/service/serve.h"
#include "deformd/service/trajectory_streamer.h"

namespace deformd::service {

class Daemon {
 public:
  /// Loads (or builds) every object of `config` (a stop signal meanwhile ends the process at
  /// once), joins `options.domain_id`, refuses to serve beside another deformd that serves one of
  /// the same objects, and opens the heartbeat and, with a configuration, the map intake, the
  /// trajectory streamer and the plan service. `options` are checked (ValidateServeOptions) and
  /// hold the configuration's domain, profile and status period; its profile is loaded.
  /// @throws std::runtime_error as Serve says.
  Daemon(const ServeOptions& options, std::optional<ServiceConfig> config);
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Publishes the heartbeat every status period until SIGINT/SIGTERM (blocked by
  /// BlockStopSignals) or run_for_s. @return the process exit code: 0.
  int Run();

  /// Stops taking requests (refusing the queued ones, cancelling the running ones), ends the
  /// streams, stops taking maps, saves the roadmaps and publishes a last "stopping" heartbeat when
  /// Run ended, then leaves the domain: the destruction of the members below, in that order.
  ~Daemon() = default;

 private:
  using Clock = std::chrono::steady_clock;

  // Destroyed after the map intake and before the ROS graph: when Run has ended, saves the
  // roadmaps (nothing plans or takes maps any more) and publishes the "stopping" heartbeat,
  // so that a watcher does not wait for a lease to run out.
  class Farewell {
   public:
    explicit Farewell(Daemon& daemon) : daemon_(daemon) {}
    ~Farewell();
    Farewell(const Farewell&) = delete;
    Farewell& operator=(const Farewell&) = delete;
    void Arm() { armed_ = true; }

   private:
    Daemon& daemon_;
    bool armed_ = false;
  };

  // Hands the planners the streamer while it lives: destroyed after the plan service (nothing
  // plans any more) and before the streamer, it takes the streamer back from the planners.
  class StreamerLink {
   public:
    StreamerLink() = default;
    ~StreamerLink();
    StreamerLink(const StreamerLink&) = delete;
    StreamerLink& operator=(const StreamerLink&) = delete;
    void Link(Planners& planners, TrajectoryStreamer& streamer);

   private:
    Planners* planners_ = nullptr;
  };

  void LogServing();
  void FillFigures();
  void SayFarewell();

  const ServeOptions options_;
  // The planners, the plan service and the streamer keep references into it: it goes last.
  const std::optional<ServiceConfig> config_;
  LogStream log_;      // the main thread's; the map intake has its own.
  LogStream map_log_;  // outlives the map intake that writes to it.
  // Loaded before the domain is joined, so that a client that sees the service can plan at once
  // (once a map arrives); outlives every endpoint that plans, streams or takes maps for it.
  std::unique_ptr<Planners> planners_;
  const Clock::time_point start_;
  // Every endpoint below is made from it and destroyed before it (dds_entities.h).
  Participant participant_;
  Topic<deformd::msg::ServiceStatusPubSubType> status_topic_;
  // Made once no other deformd serves our objects; outlives the farewell that writes to it.
  std::optional<Writer<deformd::msg::ServiceStatusPubSubType>> status_writer_;
  // Made last of all in the constructor, once every endpoint exists (ros_discovery_info lists
  // them), but kept until after the farewell heartbeat, as the node it announces still lives.
  std::optional<RosGraph> graph_;
  deformd::msg::ServiceStatus status_;
  std::uint64_t heartbeats_ = 0;
  Farewell farewell_{*this};
  // The serving endpoints, with a configuration; destroyed in reverse: the plan service refuses
  // what is queued and cancels what runs, the planners give the streamer back, the streamer ends
  // every stream, then the map intake finishes the map it is taking in.
  std::unique_ptr<MapIntake> map_intake_;
  std::unique_ptr<TrajectoryStreamer> streamer_;
  StreamerLink streamer_link_;
  std::unique_ptr<PlanService> plan_service_;
};

}  // namespace deformd::service
