// deformctl watch: subscribe to rt/deformd/trajectory as a controller would, and say per
// trajectory what arrived (samples, their measured rate, sequence gaps, the final marker, lateness
// against the schedule); optionally write the capture for deformctl render.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "deformd/service/cli.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_options.h"
#include "deformd/service/topics.h"
#include "deformd/service/trajectory_capture.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;

// Set by SIGINT/SIGTERM: the watch ends and reports like --seconds. Ending by the default action
// instead could leave a Fast DDS shared-memory port locked by the dead process, and every later
// participant of that domain would block opening it.
volatile std::sig_atomic_t interrupted = 0;
extern "C" void Interrupt(int /*signal*/) { interrupted = 1; }

// Catches SIGINT/SIGTERM for one watch and puts back what was there before.
class InterruptScope {
 public:
  InterruptScope()
      : previous_int_(std::signal(SIGINT, Interrupt)),
        previous_term_(std::signal(SIGTERM, Interrupt)) {
    interrupted = 0;
  }
  ~InterruptScope() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*previous_int_)(int);
  void (*previous_term_)(int);
};

struct WatchOptions {
  DdsOptions dds;
  std::optional<int> count;
  std::optional<double> seconds;
  double timeout_s = 30.0;
  std::string out;
  bool json = false;
};

nlohmann::json ToJson(const CapturedTrajectory& t) {
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& [first, last] : t.gaps) gaps.push_back({first, last});
  return {{"trajectory_id", t.trajectory_id},
          {"object_id", t.object_id},
          {"samples", t.samples.size()},
          {"chunks", t.chunks},
          {"stream_rate_hz", t.rate_hz},
          {"measured_rate_hz", t.measured_rate_hz()},
          {"gaps", gaps},
          {"out_of_order", t.out_of_order},
          {"final_received", t.final_received},
          {"lateness_p50_ms", 1e3 * Percentile(t.lateness_s, 0.5)},
          {"lateness_p99_ms", 1e3 * Percentile(t.lateness_s, 0.99)}};
}

std::string Describe(const CapturedTrajectory& t) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1);
  s << "trajectory " << t.trajectory_id << " (" << t.object_id << "): " << t.samples.size()
    << " samples in " << t.chunks << " chunks, " << t.measured_rate_hz() << " Hz measured (stream "
    << t.rate_hz << " Hz), ";
  if (t.gaps.empty()) {
    s << "no sequence gaps";
  } else {
    s << "sequence gaps:";
    for (const auto& [first, last] : t.gaps) {
      s << " " << first;
      if (last != first) s << "-" << last;
    }
  }
  if (t.out_of_order > 0) s << ", " << t.out_of_order << " chunks out of order";
  s << ", " << (t.final_received ? "final marker received" : "NO final marker");
  s << std::setprecision(2) << ", arrival after schedule p50 "
    << 1e3 * Percentile(t.lateness_s, 0.5) << " ms, p99 " << 1e3 * Percentile(t.lateness_s, 0.99)
    << " ms";
  return s.str();
}

int RunWatch(const WatchOptions& o) {
  if (o.count && (*o.count < 1 || *o.count > 1000000)) {
    throw std::runtime_error("--count must be between 1 and 1000000 trajectories, got " +
                             std::to_string(*o.count));
  }
  if (o.seconds && (!std::isfinite(*o.seconds) || *o.seconds <= 0.0 || *o.seconds > 86400.0)) {
    throw std::runtime_error("--seconds must be between 0 and 86400, got " +
                             std::to_string(*o.seconds));
  }
  if (!std::isfinite(o.timeout_s) || o.timeout_s <= 0.0 || o.timeout_s > 3600.0) {
    throw std::runtime_error("--timeout must be between 0 and 3600 seconds");
  }
  Client client(o.dds.profile, o.dds.domain_id,
                ClientQos{o.dds.exclusive_ownership, o.dds.liveliness_lease_s}, o.dds.security);
  client.SubscribeTrajectory();
  const int wanted = o.count.value_or(1);
  const auto begin = Clock::now();
  const auto until = o.seconds
                         ? std::optional(begin + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(*o.seconds)))
                         : std::nullopt;
  const auto first_by = begin + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(o.timeout_s));
  TrajectoryCapture capture;
  std::size_t reported = 0;
  bool heard = false;
  std::uint64_t lost_reported = 0;
  const InterruptScope interrupt_scope;
  for (;;) {
    if (interrupted) break;
    // deformd's heartbeat, and its loss: a deformd whose writers miss their liveliness lease
    // (killed, hung, cut off) is reported at once, by the reader's liveliness event.
    if (!heard && client.WaitForStatus(std::chrono::milliseconds(0))) {
      heard = true;
      if (!o.json)
        std::cout << "deformd heard on DDS domain " << o.dds.domain_id << "\n" << std::flush;
    }
    if (const std::uint64_t lost = client.services_lost(); lost > lost_reported) {
      lost_reported = lost;
      std::ostringstream what;
      what << "deformd lost: " << client.last_service_lost()
           << " said nothing within its liveliness lease (" << o.dds.liveliness_lease_s << " s)";
      (o.json ? std::cerr : std::cout) << what.str() << "\n" << std::flush;
    }
    if (!o.seconds && capture.finished() >= wanted) break;
    const auto now = Clock::now();
    if (until && now >= *until) break;
    if (!until && capture.trajectories().empty() && now >= first_by) {
      std::ostringstream what;
      what << "no trajectory chunk on " << kTrajectoryTopic << " within " << o.timeout_s
           << " s on DDS domain " << o.dds.domain_id
           << ": is deformd streaming there, with the same kind of profile?";
      throw std::runtime_error(what.str());
    }
    auto received = client.NextTrajectoryChunk(std::chrono::milliseconds(100));
    if (!received) continue;
    capture.Add(*received);
    if (!o.json) {
      // Report each trajectory once, when its final marker arrives.
      const auto& all = capture.trajectories();
      for (; reported < all.size() && all[reported].final_received; ++reported) {
        std::cout << Describe(all[reported]) << "\n" << std::flush;
      }
    }
  }
  const auto& all = capture.trajectories();
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& t : all) list.push_back(ToJson(t));
    nlohmann::json doc = {{"trajectories", list},
                          {"chunks_refused", client.trajectory_chunks_refused()},
                          {"deformd_lost", client.services_lost()}};
    if (!o.out.empty()) doc["out"] = o.out;
    std::cout << doc.dump(2) << "\n";
  } else {
    for (; reported < all.size(); ++reported) std::cout << Describe(all[reported]) << "\n";
    if (all.empty()) std::cout << "no trajectory received\n";
  }
  if (!o.out.empty()) {
    WriteCapture(o.out, all);
    if (!o.json) std::cout << "written: " << o.out << "\n";
  }
  return 0;
}

}  // namespace

void AddWatchCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<WatchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "watch",
      "Subscribe to deformd's trajectory stream (rt/deformd/trajectory) and report per trajectory "
      "the samples received, their measured rate, sequence gaps and the final marker; SIGINT or "
      "SIGTERM ends the watch and reports what arrived");
  AddDdsOptions(*cmd, options->dds);
  AddClientQosOptions(*cmd, options->dds);
  auto* count = cmd->add_option("--count", options->count,
                                "Stop once this many trajectories have ended with their final "
                                "marker (default 1)");
  auto* seconds = cmd->add_option(
      "--seconds", options->seconds,
      "Watch for this many seconds, whatever arrives, instead of counting trajectories");
  count->excludes(seconds);
  cmd->add_option("--timeout", options->timeout_s,
                  "Without --seconds: give up when no chunk arrived within this many seconds "
                  "(default 30)");
  cmd->add_option("--out", options->out,
                  "Write what was received here as a capture file (JSON) for deformctl render");
  cmd->add_flag("--json", options->json, "Print the report as JSON");
  cmd->callback([options, &exit_code] { exit_code = RunWatch(*options); });
}

}  // namespace deformd::service
