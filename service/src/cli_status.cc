#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/service/cli.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_options.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/message_text.h"
#include "deformd/service/topics.h"

namespace deformd::service {
namespace {

struct StatusOptions {
  DdsOptions dds;
  double timeout_s = 5.0;
  bool json = false;
};

nlohmann::json ToJson(const deformd::msg::ServiceStatus& s) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : s.objects()) {
    objects.push_back({{"object_id", o.object_id()},
                       {"library_deformations", o.library_deformations()},
                       {"library_edges", o.library_edges()},
                       {"roadmap_nodes", o.roadmap_nodes()},
                       {"roadmap_edges", o.roadmap_edges()},
                       {"memory_bytes", o.memory_bytes()},
                       {"max_memory_bytes", o.max_memory_bytes()}});
  }
  return {{"version", s.version()},
          {"state", s.state()},
          {"uptime_s", s.uptime_s()},
          {"has_map", s.has_map()},
          {"map_version", s.map_version()},
          {"map_age_s", s.map_age_s()},
          {"last_map_error", s.last_map_error()},
          {"objects", objects},
          {"queue_depth", s.queue_depth()},
          {"queue_capacity", s.queue_capacity()},
          {"requests_received", s.requests_received()},
          {"replies_sent", s.replies_sent()},
          {"latency_p50_ms", s.latency_p50_ms()},
          {"latency_p99_ms", s.latency_p99_ms()}};
}

void RunStatus(const StatusOptions& options) {
  if (!std::isfinite(options.timeout_s) || options.timeout_s <= 0.0 || options.timeout_s > 600.0) {
    throw std::runtime_error("--timeout must be between 0 and 600 seconds");
  }
  LoadProfiles(options.dds.profile);
  Participant participant(options.dds.domain_id, "deformctl status", options.dds.security);
  Topic<deformd::msg::ServiceStatusPubSubType> topic(participant, kStatusTopic);
  Reader<deformd::msg::ServiceStatusPubSubType> reader(topic, kStatusQos, 4,
                                                       QueueOverflow::kDropOldest);
  auto received = reader.queue().PopFor(std::chrono::duration<double>(options.timeout_s));
  if (!received) {
    std::ostringstream what;
    what << "no deformd heartbeat on " << kStatusTopic << " within " << options.timeout_s
         << " s on DDS domain " << options.dds.domain_id
         << ": is deformd running there, with the same kind of profile?";
    throw std::runtime_error(what.str());
  }
  if (options.json) {
    std::cout << ToJson(received->data).dump(2) << "\n";
  } else {
    std::cout << FormatStatus(received->data);
  }
}

}  // namespace

void AddStatusCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<StatusOptions>();
  CLI::App* cmd = app.add_subcommand(
      "status", "Wait for one heartbeat of a running deformd on rt/deformd/status and print it");
  AddDdsOptions(*cmd, options->dds);
  cmd->add_option("--timeout", options->timeout_s,
                  "Seconds to wait for a heartbeat before giving up (default 5)");
  cmd->add_flag("--json", options->json, "Print the heartbeat as JSON");
  cmd->callback([options, &exit_code] {
    RunStatus(*options);
    exit_code = 0;
  });
}

}  // namespace deformd::service
