// The deformd daemon's main loop: joins a DDS domain through a deformd profile, publishes the
// status heartbeat on rt/deformd/status, serves plan requests when given a configuration, and ends
// cleanly on SIGINT/SIGTERM (answering what is queued, ending streams, saving the roadmaps grown in
// the current map) or after a set time.
#pragma once

#include <cstdint>
#include <string>

#include "deformd/service/security.h"

namespace deformd::service {

struct ServeOptions {
  /// Service configuration (deploy/config/deformd.yaml); when given, its dds.domain_id,
  /// dds.profile and status_period_s are used instead of the three fields below, and the plan
  /// service runs. Empty: only the heartbeat runs.
  std::string config;
  /// Fast DDS profile file (deploy/fastdds/*.xml); empty: FASTRTPS_DEFAULT_PROFILES_FILE.
  std::string profile;
  std::uint32_t domain_id = 0;
  /// DDS Security (--keystore, --enclave); with a configuration, its security section instead.
  SecurityOptions security;
  /// Stop by itself after this long, s; 0: run until SIGINT or SIGTERM.
  double run_for_s = 0.0;
  /// Time between two heartbeats, s.
  double status_period_s = 1.0;
};

/// Blocks SIGINT and SIGTERM in the calling thread and in every thread it starts later, so that
/// Serve can wait for them synchronously. Call first thing in main, before any thread exists.
void BlockStopSignals();

/// Runs the daemon until SIGINT/SIGTERM (needs BlockStopSignals first) or run_for_s.
/// @return the process exit code: 0 after a clean stop.
/// @throws std::runtime_error for bad options (saying which), a missing profile, or DDS failure.
int Serve(const ServeOptions& options);

/// Checks the options; @throws std::runtime_error naming the option that is wrong.
void ValidateServeOptions(const ServeOptions& options);

}  // namespace deformd::service
