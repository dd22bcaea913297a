// A second stream for a client replaces its running stream, seen from a controller in another
// process (stream_driver streams; this test, or deformctl watch, subscribes): every trajectory's
// sequence numbers run from 0 without a gap, the replaced one ends early with a final marker, the
// new one and another client's stream arrive complete. Then the watch capture renders as a PNG.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "child_process.h"
#include "deformd/client.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/trajectory_capture.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr milliseconds kSafety{30000};  // Safety net only.
constexpr double kRate = 200.0;         // stream_driver's default.

std::uint32_t Domain(std::uint32_t udp, std::uint32_t shm) { return DomainForProfile(udp, shm); }

void ExpectOneConsistentStream(const service::CapturedTrajectory& t, std::size_t samples) {
  EXPECT_TRUE(t.gaps.empty()) << "trajectory " << t.trajectory_id;
  EXPECT_EQ(t.out_of_order, 0u) << "trajectory " << t.trajectory_id;
  EXPECT_TRUE(t.final_received) << "trajectory " << t.trajectory_id;
  if (samples > 0) {
    EXPECT_EQ(t.samples.size(), samples) << "trajectory " << t.trajectory_id;
  }
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    EXPECT_DOUBLE_EQ(t.samples[i].t, i / kRate) << "trajectory " << t.trajectory_id;
  }
}

TEST(StreamReplace, TheControllerSeesOneConsistentStreamPerClient) {
  service::LoadProfiles("");
  const std::uint32_t domain = Domain(kStreamReplaceUdp, kStreamReplaceShm);
  service::Client controller("", domain);
  controller.SubscribeTrajectory();
  ChildProcess driver({DEFORMD_STREAM_DRIVER, std::to_string(domain)});

  service::TrajectoryCapture capture;
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (capture.finished() < 3 && std::chrono::steady_clock::now() < until) {
    if (auto r = controller.NextTrajectoryChunk(milliseconds(200))) capture.Add(*r);
  }
  ASSERT_EQ(driver.Wait(kSafety), 0);
  ASSERT_EQ(capture.trajectories().size(), 3u);
  std::map<std::uint64_t, const service::CapturedTrajectory*> by_id;
  for (const auto& t : capture.trajectories()) by_id[t.trajectory_id] = &t;
  ASSERT_EQ(by_id.count(1), 1u);
  ASSERT_EQ(by_id.count(2), 1u);
  ASSERT_EQ(by_id.count(3), 1u);

  // cell-1's 4 s trajectory, replaced after 0.3 s: it ends early, its last chunk the end marker.
  const service::CapturedTrajectory& replaced = *by_id[1];
  ExpectOneConsistentStream(replaced, 0);
  EXPECT_GT(replaced.samples.size(), 0u);
  EXPECT_LT(replaced.samples.size(), static_cast<std::size_t>(4 * kRate));
  EXPECT_EQ(replaced.chunks, replaced.samples.size() + 1);  // One sample per chunk, then the end.
  // Its replacement and cell-2's stream, complete.
  ExpectOneConsistentStream(*by_id[2], static_cast<std::size_t>(0.3 * kRate));
  ExpectOneConsistentStream(*by_id[3], static_cast<std::size_t>(0.5 * kRate));
  // cell-1's streams do not overlap: nothing of 1 arrives after 2 began.
  EXPECT_LE(replaced.last_arrival, by_id[2]->first_arrival);
  EXPECT_EQ(controller.trajectory_chunks_refused(), 0u);
}

TEST(StreamReplace, WatchReportsEachTrajectoryAndItsCaptureRenders) {
  const std::uint32_t domain = Domain(kWatchUdp, kWatchShm);
  const std::string dir = ::testing::TempDir();
  const std::string capture = dir + "stream_watch_" + std::to_string(domain) + ".json";
  const std::string report = dir + "stream_watch_" + std::to_string(domain) + ".out";
  ChildProcess watch({DEFORMCTL_BIN, "watch", "--domain", std::to_string(domain), "--count", "3",
                      "--json", "--out", capture, "--timeout", "30"},
                     report, report + ".err");
  ChildProcess driver({DEFORMD_STREAM_DRIVER, std::to_string(domain)});
  ASSERT_EQ(driver.Wait(kSafety), 0);
  ASSERT_EQ(watch.Wait(kSafety), 0) << ReadFile(report + ".err");

  const auto doc = nlohmann::json::parse(ReadFile(report));
  ASSERT_EQ(doc.at("trajectories").size(), 3u);
  for (const auto& t : doc.at("trajectories")) {
    EXPECT_TRUE(t.at("final_received").get<bool>()) << t.dump();
    EXPECT_TRUE(t.at("gaps").empty()) << t.dump();
    EXPECT_EQ(t.at("stream_rate_hz").get<double>(), kRate);
    if (t.at("trajectory_id") != 1) {
      // A complete stream: its measured rate is the stream's (the clock of arrival, not of a test).
      EXPECT_GT(t.at("measured_rate_hz").get<double>(), 0.0);
    }
  }
  const std::string png = dir + "stream_watch_" + std::to_string(domain) + ".png";
  ChildProcess render({DEFORMCTL_BIN, "render", "--path", capture, "--trajectory", "3", "--out",
                       png, "--width", "500", "--height", "250"},
                      report + ".render", report + ".render.err");
  ASSERT_EQ(render.Wait(kSafety), 0) << ReadFile(report + ".render.err");
  EXPECT_NE(ReadFile(report + ".render").find("100 samples"), std::string::npos)
      << ReadFile(report + ".render");
  EXPECT_EQ(ReadFile(png).substr(1, 3), "PNG");
}

TEST(StreamReplace, WatchAndRenderRefuseBadInputWithAMessage) {
  const std::string dir = ::testing::TempDir();
  const std::string err = dir + "stream_bad.err";
  {
    ChildProcess watch(
        {DEFORMCTL_BIN, "watch", "--domain", std::to_string(kNobodyServes), "--timeout", "0.5"},
        dir + "stream_bad.out", err);
    EXPECT_EQ(watch.Wait(kSafety), 1);
    EXPECT_NE(ReadFile(err).find("deformctl: error: no trajectory chunk on rt/deformd/trajectory"),
              std::string::npos)
        << ReadFile(err);
  }
  {
    ChildProcess watch({DEFORMCTL_BIN, "watch", "--count", "0"}, dir + "stream_bad.out", err);
    EXPECT_EQ(watch.Wait(kSafety), 1);
    EXPECT_NE(ReadFile(err).find("--count must be between 1 and 1000000"), std::string::npos)
        << ReadFile(err);
  }
  {
    ChildProcess render(
        {DEFORMCTL_BIN, "render", "--path", dir + "no-such-path.json", "--out", dir + "x.png"},
        dir + "stream_bad.out", err);
    EXPECT_EQ(render.Wait(kSafety), 1);
    EXPECT_NE(ReadFile(err).find("no-such-path.json: cannot be read"), std::string::npos)
        << ReadFile(err);
  }
  {
    ChildProcess render({DEFORMCTL_BIN, "render", "--path", dir + "x.json", "--out", dir + "x.jpg"},
                        dir + "stream_bad.out", err);
    EXPECT_EQ(render.Wait(kSafety), 1);
    EXPECT_NE(ReadFile(err).find("--out must name a .png file"), std::string::npos)
        << ReadFile(err);
  }
}

}  // namespace
}  // namespace deformd::testing
