// What the deformd service tests share: the plate-u-hole scenario's library (built once into the
// build tree's test cache by `deformctl plan-offline`, which also gives the offline reference), a
// configuration serving it, `deformd serve` as its own process, and plan requests and maps in the
// scenario's terms.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "child_process.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "deformd/service/trajectory_stream.h"

namespace deformd::testing {

inline constexpr std::chrono::seconds kSafety{60};  // Safety net only.
inline const std::string kScenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml";

inline std::string Temp(const std::string& name) { return ::testing::TempDir() + name; }

/// `deformctl plan-offline --scenario plate-u-hole --json`, run once per test program with the
/// library cache in the build tree (so every test and run after the first reuses the library).
inline const nlohmann::json& OfflineReference() {
  static const nlohmann::json reference = [] {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    const std::string out = Temp("plan_offline_reference_" + std::to_string(getpid()) + ".json");
    ChildProcess p({DEFORMCTL_BIN, "plan-offline", "--scenario", kScenario, "--json"}, out);
    const std::optional<int> rc = p.Wait(std::chrono::seconds(300));
    if (rc != std::optional<int>(0)) {
      ADD_FAILURE() << "plan-offline failed: " << ReadFile(out);
      return nlohmann::json::object();
    }
    return nlohmann::json::parse(ReadFile(out));
  }();
  return reference;
}

/// The ha section a deformd under test gets when `top_extra` gives none: no other deformd serves
/// its object on its domain, so it listens for one only briefly (ha.peer_wait_s) instead of the
/// default status period and 3 s. A test of a second instance or of ha gives its own ha section,
/// kHaAsConfigured for the default wait without a role.
inline constexpr const char* kBriefPeerWait = "ha: {peer_wait_s: 0.3}\n";
inline constexpr const char* kHaAsConfigured = "ha: {}\n";

/// Whether top-level YAML lines `text` hold an ha section.
inline bool HasHaSection(const std::string& text) {
  return text.rfind("ha:", 0) == 0 || text.find("\nha:") != std::string::npos;
}

/// `deformd serve` as its own process, serving the plate-u-hole object as "plate" (with the
/// settings of `scenario`, plate-u-hole's unless given) on `domain` with the profile
/// FASTRTPS_DEFAULT_PROFILES_FILE names; stopped with SIGTERM by Stop().
class DeformdUnderTest {
 public:
  /// Its files are Temp(name + "_<domain>..."): runs of one test under two profiles, side by
  /// side, do not share them.
  /// `dds_extra`: more keys of the dds section (e.g. ", map_durability: volatile");
  /// `object_extra`: more lines of the object's entry (indented by 4); `top_extra`: more
  /// top-level lines; `given_library`: the library file (plate-u-hole's from OfflineReference()
  /// unless given); `workspace`: the service's workspace (plate-u-hole's room by default).
  /// Without an ha section in `top_extra`, it has kBriefPeerWait.
  DeformdUnderTest(std::uint32_t domain, const std::string& given_name, int workers = 2,
                   const std::string& roadmap = "", const std::string& dds_extra = "",
                   const std::string& object_extra = "", const std::string& top_extra = "",
                   const std::string& scenario = kScenario, const std::string& given_library = "",
                   const std::string& workspace = "{min: [-1, -1, 0], max: [1, 1, 1.5]}")
      : log_(Temp(given_name + "_" + std::to_string(domain) + "_deformd.out")),
        errors_(Temp(given_name + "_" + std::to_string(domain) + "_deformd.err")) {
    const std::string name = given_name + "_" + std::to_string(domain);
    const char* profile = std::getenv(service::kProfilesEnvVar);
    EXPECT_NE(profile, nullptr);
    const std::string library = !given_library.empty()
                                    ? given_library
                                    : OfflineReference().value("/library/path"_json_pointer, "");
    const std::string config = Temp(name + "_deformd.yaml");
    roadmap_ = roadmap.empty() ? Temp(name + ".roadmap") : roadmap;
    if (roadmap.empty()) {
      std::filesystem::remove(roadmap_);
      std::filesystem::remove(roadmap_ + ".bt");
    }
    std::ofstream out(config);
    out << "dds: {domain_id: " << domain << ", profile: " << (profile ? profile : "") << dds_extra
        << "}\n"
        << "objects:\n"
        << "  - id: plate\n"
        << "    scenario: " << scenario << "\n"
        << "    library: " << library << "\n"
        << "    roadmap: " << roadmap_ << "\n"
        << object_extra << "workspace: " << workspace << "\n"
        << "workers: " << workers << "\n"
        << "status_period_s: 0.1\n"
        << (HasHaSection(top_extra) ? "" : kBriefPeerWait) << top_extra;
    out.close();
    process_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{DEFORMD_BIN, "serve", "--config", config}, log_, errors_);
  }

  /// SIGTERM; @return the exit code (nothing if it did not end within the safety net).
  std::optional<int> Stop() {
    process_->Signal(SIGTERM);
    return process_->Wait(kSafety);
  }
  /// SIGKILL, as a crash would end it; @return the exit code (-9). Only over UDP: a process
  /// killed while it holds a Fast DDS shared-memory port's lock leaves the port locked.
  std::optional<int> Kill() {
    process_->Signal(SIGKILL);
    return process_->Wait(kSafety);
  }
  /// Waits for the process to end by itself. @return its exit code, nothing after `timeout`.
  std::optional<int> Wait(std::chrono::milliseconds timeout) { return process_->Wait(timeout); }
  /// The participant GUID prefix deformd logs when it starts serving ("" before).
  std::string Participant() const {
    const std::string log = Log();
    const std::string key = " as participant ";
    const auto at = log.find(key);
    if (at == std::string::npos) return "";
    const auto begin = at + key.size();
    return log.substr(begin, log.find_first_of(" ,\n", begin) - begin);
  }
  /// True while the process runs.
  bool Running() { return !process_->Wait(std::chrono::milliseconds(0)).has_value(); }
  /// What it wrote: its log (stdout), then its errors (stderr).
  std::string Log() const { return ReadFile(log_) + ReadFile(errors_); }
  const std::string& roadmap() const { return roadmap_; }

 private:
  std::string log_;
  std::string errors_;
  std::string roadmap_;
  std::unique_ptr<ChildProcess> process_;
};

/// The first heartbeat for which `wanted` holds, or the last one seen when none did within the
/// safety net (nothing when none came at all).
template <typename Predicate>
std::optional<deformd::msg::ServiceStatus> WaitForStatusWhere(service::Client& client,
                                                              Predicate wanted) {
  std::optional<deformd::msg::ServiceStatus> last;
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (std::chrono::steady_clock::now() < until) {
    if (auto status = client.WaitForStatus(std::chrono::milliseconds(1000))) {
      last = std::move(status);
      if (wanted(*last)) break;
    }
  }
  return last;
}

/// A plan request from the start to the goal of `scenario` (plate-u-hole's unless given):
/// start_pose/goal_pose from the file.
inline deformd::srv::Plan_Request ScenarioRequest(double deadline_s = 30.0,
                                                  const std::string& scenario = kScenario) {
  const service::Scenario s = service::LoadScenario(scenario);
  deformd::srv::Plan_Request r;
  r.object_id("plate");
  r.start_constraint(std::vector<double>(s.start.m.data(), s.start.m.data() + s.start.m.size()));
  r.start_pose(service::PoseMessage(s.start.X_WO));
  r.goal_constraint(std::vector<double>(s.goal.m.data(), s.goal.m.data() + s.goal.m.size()));
  r.goal_pose(service::PoseMessage(s.goal.X_WO));
  r.deadline_s(deadline_s);
  r.stream_rate_hz(s.sample_rate_hz);
  r.velocity_scaling(1.0);
  r.acceleration_scaling(1.0);
  r.seed(s.seed);
  return r;
}

/// `v` as the shortest text that reads back as the same double ("0.5", "-0.25").
inline std::string ShortestNumber(double v) {
  char text[32];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(text, sizeof(text), "%.*g", digits, v);
    if (std::strtod(text, nullptr) == v) break;
  }
  return text;
}

/// `m` comma separated, as deformctl's list options take it.
inline std::string CommaList(const Eigen::VectorXd& m) {
  std::string text;
  for (Eigen::Index i = 0; i < m.size(); ++i) text += (i ? "," : "") + ShortestNumber(m[i]);
  return text;
}

/// A pose as `deformctl plan --start-pose` takes it: x,y,z, and qx,qy,qz,qw unless unrotated.
inline std::string PoseList(const planner::Pose& X_WO) {
  const Eigen::Vector3d p = X_WO.translation();
  std::string text =
      ShortestNumber(p.x()) + "," + ShortestNumber(p.y()) + "," + ShortestNumber(p.z());
  if (!X_WO.linear().isIdentity(0.0)) {
    const Eigen::Quaterniond q(X_WO.linear());
    text += "," + ShortestNumber(q.x()) + "," + ShortestNumber(q.y()) + "," +
            ShortestNumber(q.z()) + "," + ShortestNumber(q.w());
  }
  return text;
}

/// The command line of `deformctl plan` (the program `deformctl`) on `domain` for object "plate"
/// from the start to the goal of `scenario` (plate-u-hole's unless given), the file's values as
/// ScenarioRequest reads them, then `options` (e.g. --deadline 30 --json).
inline std::vector<std::string> ScenarioPlanCommand(const std::string& deformctl,
                                                    std::uint32_t domain,
                                                    const std::vector<std::string>& options,
                                                    const std::string& scenario = kScenario) {
  const service::Scenario s = service::LoadScenario(scenario);
  std::vector<std::string> command = {deformctl,
                                      "plan",
                                      "--domain",
                                      std::to_string(domain),
                                      "--object",
                                      "plate",
                                      "--start",
                                      CommaList(s.start.m),
                                      "--start-pose=" + PoseList(s.start.X_WO),
                                      "--goal",
                                      CommaList(s.goal.m),
                                      "--goal-pose=" + PoseList(s.goal.X_WO)};
  command.insert(command.end(), options.begin(), options.end());
  return command;
}

/// The scenario's obstacles (and `extra`) rasterised at its resolution with the space around its
/// workspace free, as an octomap_msgs binary map: what `deformctl publish-map --scenario` sends.
inline octomap_msgs::msg::Octomap ScenarioMap(const perception::Scene& extra = {}) {
  const service::Scenario s = service::LoadScenario(kScenario);
  const std::string bytes = perception::EncodeOctomapBinary(service::ScenarioMap(s, extra));
  octomap_msgs::msg::Octomap m;
  m.header().frame_id("map");
  m.binary(true);
  m.id("OcTree");
  m.resolution(s.resolution);
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

}  // namespace deformd::testing
