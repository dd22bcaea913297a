// A second stream for a client replaces its running stream, seen from a controller in another
// process (stream_driver streams; this test, or deformctl watch, subscribes): every trajectory's
// sequence numbers run from 0 without a gap, the replaced one ends early with a final marker, the
// new one and another client's stream arrive complete. Then the watch capture renders as a PNG.
// A controller that stops (SIGSTOP) while a stream runs costs the other controllers nothing.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "child_process.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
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
  ChildProcess driver({STREAM_DRIVER_BIN, std::to_string(domain)});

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

// The trajectory writer keeps the last kTrajectoryQos.depth chunks (topics.h). Two controllers stop
// (SIGSTOP) at the first chunk of a stream longer than that history and longer than Fast DDS's
// default writer max_samples (so a KEEP_ALL writer, which would keep every chunk they have not
// acknowledged, would block and fail this test). The writes never wait for them, and a third
// controller's stream arrives whole. One stopped controller is resumed while the streamer lives:
// it gets what its transport still buffered (the SHM port queue, the UDP socket buffer) and the
// chunks the writer still keeps, the final marker last, and gaps in the sequence numbers for every
// other chunk. The other is still stopped when the streamer exits: the exit does not wait on it
// (Fast DDS 2.9 could hang deleting a writer that a reader had not acknowledged).
TEST(StreamReplace, AStoppedControllerLeavesAnotherControllersStreamCompleteAndGapless) {
  service::LoadProfiles("");
  const std::uint32_t domain = Domain(kStalledControllerUdp, kStalledControllerShm);
  constexpr double kFastRate = 1000.0;  // The highest rate of the wire contract: 7 s of stream.
  constexpr int kSamples = 7000;
  static_assert(kSamples >= service::kTrajectoryQos.depth + 3000,
                "the stream must outlast the writer's history while the controllers are stopped");
  const int keep_all_limit = eprosima::fastdds::dds::DataWriterQos().resource_limits().max_samples;
  ASSERT_GE(kSamples, keep_all_limit + 1000)
      << "the stream must outlast what a KEEP_ALL writer holds by default";
  const std::string dir = ::testing::TempDir();
  const std::string name = dir + "stalled_controller_" + std::to_string(domain);

  service::Client controller("", domain);
  controller.SubscribeTrajectory();
  // The controllers that stop: deformctl watch in their own processes, waiting for one trajectory.
  auto watch = [&](const std::string& which) {
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{DEFORMCTL_BIN, "watch", "--domain", std::to_string(domain),
                                 "--count", "1", "--json", "--timeout", "60"},
        name + "_" + which + ".out", name + "_" + which + ".err");
  };
  auto resumed = watch("resumed");
  auto stalled = watch("stalled");
  // The driver streams once the three controllers are matched, then keeps its writer until
  // SIGUSR1 (or 60 s).
  ChildProcess driver(
      {STREAM_DRIVER_BIN, std::to_string(domain), "--controllers", "3", "--rate",
       std::to_string(kFastRate), "--samples", std::to_string(kSamples), "--linger-ms", "60000"},
      name + "_driver.out", name + "_driver.err");

  service::TrajectoryCapture capture;
  bool stopped = false;
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (capture.finished() < 1 && std::chrono::steady_clock::now() < until) {
    if (auto r = controller.NextTrajectoryChunk(milliseconds(200))) {
      if (!stopped) {  // The first chunk: the stream runs, all controllers matched. Stop two.
        ASSERT_FALSE(resumed->Wait(milliseconds(0)).has_value()) << ReadFile(name + "_resumed.err");
        ASSERT_FALSE(stalled->Wait(milliseconds(0)).has_value()) << ReadFile(name + "_stalled.err");
        resumed->Signal(SIGSTOP);
        stalled->Signal(SIGSTOP);
        stopped = true;
      }
      capture.Add(*r);
    }
  }
  ASSERT_TRUE(stopped) << ReadFile(name + "_driver.err");

  // This controller got every chunk in order, on the stream's clock, while two were stopped.
  ASSERT_EQ(capture.trajectories().size(), 1u);
  const service::CapturedTrajectory& t = capture.trajectories().front();
  EXPECT_EQ(t.trajectory_id, 1u);
  EXPECT_EQ(t.rate_hz, kFastRate);
  EXPECT_TRUE(t.gaps.empty()) << t.gaps.size() << " gaps, the first from "
                              << (t.gaps.empty() ? 0 : t.gaps.front().first);
  EXPECT_EQ(t.out_of_order, 0u);
  EXPECT_TRUE(t.final_received);
  ASSERT_EQ(t.samples.size(), static_cast<std::size_t>(kSamples));
  EXPECT_EQ(t.chunks, static_cast<std::uint32_t>(kSamples));  // One sample per chunk.
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    ASSERT_DOUBLE_EQ(t.samples[i].t, i / kFastRate) << "sample " << i;
  }
  EXPECT_EQ(controller.trajectory_chunks_refused(), 0u);
  // How the arrivals kept time, for the log (a figure of this machine's load, not asserted).
  std::cout << "stream beside two stopped controllers: " << t.measured_rate_hz()
            << " Hz as received, lateness p99 " << 1e3 * service::Percentile(t.lateness_s, 0.99)
            << " ms\n";

  // The first stopped controller goes on while the writer lives: it ends with the final marker,
  // having got at least the chunks the writer kept, and its gaps account for every other chunk
  // (on UDP its socket buffer may have held all that the writer dropped; SHM's port queue cannot).
  resumed->Signal(SIGCONT);
  ASSERT_EQ(resumed->Wait(kSafety), 0) << ReadFile(name + "_resumed.err");
  const auto doc = nlohmann::json::parse(ReadFile(name + "_resumed.out"));
  ASSERT_EQ(doc.at("trajectories").size(), 1u) << doc.dump();
  const auto& seen = doc.at("trajectories").front();
  EXPECT_EQ(seen.at("trajectory_id"), 1) << seen.dump();
  EXPECT_TRUE(seen.at("final_received").get<bool>()) << seen.dump();
  EXPECT_EQ(seen.at("out_of_order"), 0) << seen.dump();
  std::size_t missed = 0;
  for (const auto& gap : seen.at("gaps")) {
    missed += gap.at(1).get<std::size_t>() - gap.at(0).get<std::size_t>() + 1;
  }
  const auto got = seen.at("samples").get<std::size_t>();
  EXPECT_GE(got, static_cast<std::size_t>(service::kTrajectoryQos.depth)) << seen.dump();
  EXPECT_EQ(got + missed, static_cast<std::size_t>(kSamples)) << seen.dump();
  EXPECT_EQ(doc.at("chunks_refused"), 0) << doc.dump();

  // The streamer exits with the other controller still stopped, and every write went out.
  driver.Signal(SIGUSR1);
  ASSERT_EQ(driver.Wait(kSafety), 0) << ReadFile(name + "_driver.err");
  const std::string figures = ReadFile(name + "_driver.out");
  EXPECT_NE(figures.find("samples sent " + std::to_string(kSamples)), std::string::npos) << figures;
  EXPECT_NE(figures.find("write failures 0\n"), std::string::npos) << figures;
  EXPECT_FALSE(stalled->Wait(milliseconds(0)).has_value());  // Stopped the whole time.

  // The stopped controller goes on and is ended, by its pid: SIGTERM ends a watch cleanly (it
  // reports what arrived), so no Fast DDS shared-memory port is left locked by a dead process.
  stalled->Signal(SIGCONT);
  stalled->Signal(SIGTERM);
  EXPECT_EQ(stalled->Wait(kSafety), 0) << ReadFile(name + "_stalled.err");
}

TEST(StreamReplace, WatchReportsEachTrajectoryAndItsCaptureRenders) {
  const std::uint32_t domain = Domain(kWatchUdp, kWatchShm);
  const std::string dir = ::testing::TempDir();
  const std::string capture = dir + "stream_watch_" + std::to_string(domain) + ".json";
  const std::string report = dir + "stream_watch_" + std::to_string(domain) + ".out";
  ChildProcess watch({DEFORMCTL_BIN, "watch", "--domain", std::to_string(domain), "--count", "3",
                      "--json", "--out", capture, "--timeout", "30"},
                     report, report + ".err");
  ChildProcess driver({STREAM_DRIVER_BIN, std::to_string(domain)});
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
