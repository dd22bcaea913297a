// What deformctl watch records and deformctl render reads: gaps, repeats and the final marker of
// received chunks, lateness against the schedule, the capture file round trip, plan-offline's
// JSON and CSV paths, and bad path files refused with a message naming the file and the fault.
#include "deformd/service/trajectory_capture.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace deformd::service {
namespace {

using std::chrono::milliseconds;

const std::chrono::system_clock::time_point kStart(std::chrono::seconds(1700000000));

ReceivedChunk Chunk(std::uint64_t id, std::uint32_t seq, int samples, bool final_marker,
                    milliseconds arrival) {
  ReceivedChunk r;
  r.chunk.trajectory_id(id);
  r.chunk.object_id("plate");
  r.chunk.sequence_number(seq);
  r.chunk.is_final(final_marker);
  r.chunk.rate_hz(100.0);
  r.chunk.header().stamp().sec(1700000000);
  for (int i = 0; i < samples; ++i) {
    deformd::msg::TrajectorySample s;
    s.time_from_start_s(0.01 * seq);
    s.constraint({0.5});
    s.object_pose().orientation().w(1.0);
    s.object_pose().position().x(0.01 * seq);
    s.grasp1_pose().orientation().w(1.0);
    s.grasp2_pose().orientation().w(1.0);
    s.branch(static_cast<std::uint8_t>(seq % 2));
    geometry_msgs::msg::Point p;
    p.x(0.01 * seq);
    s.shape_points().push_back(p);
    r.chunk.samples().push_back(s);
  }
  r.received = kStart + arrival;
  return r;
}

std::string TempFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

void ExpectReadFails(const std::string& path, const std::string& words) {
  try {
    ReadPathFile(path);
    ADD_FAILURE() << "read " << path << "; expected: " << words;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(TrajectoryCapture, RecordsSamplesRateAndTheFinalMarker) {
  TrajectoryCapture capture;
  for (std::uint32_t k = 0; k < 5; ++k) {
    capture.Add(Chunk(7, k, 1, k == 4, milliseconds(10 * k + 1)));
  }
  ASSERT_EQ(capture.trajectories().size(), 1u);
  const CapturedTrajectory& t = capture.trajectories()[0];
  EXPECT_EQ(capture.finished(), 1);
  EXPECT_EQ(t.samples.size(), 5u);
  EXPECT_TRUE(t.gaps.empty());
  EXPECT_TRUE(t.final_received);
  EXPECT_NEAR(t.measured_rate_hz(), 100.0, 1e-6);
  ASSERT_EQ(t.lateness_s.size(), 5u);
  EXPECT_NEAR(t.lateness_s[3], 0.001, 1e-9);  // Due at 30 ms, arrived at 31 ms.
}

TEST(TrajectoryCapture, FindsGapsRepeatsAndKeepsTrajectoriesApart) {
  TrajectoryCapture capture;
  capture.Add(Chunk(1, 0, 1, false, milliseconds(0)));
  capture.Add(Chunk(2, 0, 1, false, milliseconds(1)));
  capture.Add(Chunk(1, 3, 1, false, milliseconds(30)));  // 1 and 2 missing.
  capture.Add(Chunk(1, 3, 1, false, milliseconds(31)));  // Again.
  capture.Add(Chunk(1, 6, 0, true, milliseconds(60)));   // 4 and 5 missing; the end marker.
  capture.Add(Chunk(1, 7, 1, false, milliseconds(70)));  // After the final marker.
  ASSERT_EQ(capture.trajectories().size(), 2u);
  const CapturedTrajectory& t = capture.trajectories()[0];
  EXPECT_EQ(t.trajectory_id, 1u);
  ASSERT_EQ(t.gaps.size(), 2u);
  EXPECT_EQ(t.gaps[0], std::make_pair(1u, 2u));
  EXPECT_EQ(t.gaps[1], std::make_pair(4u, 5u));
  EXPECT_EQ(t.out_of_order, 2u);
  EXPECT_EQ(t.samples.size(), 2u);
  EXPECT_EQ(t.chunks, 5u);
  EXPECT_TRUE(t.final_received);
  EXPECT_FALSE(capture.trajectories()[1].final_received);
  EXPECT_EQ(capture.finished(), 1);
}

TEST(TrajectoryCapture, PercentileIsTheNearestRank) {
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  EXPECT_EQ(Percentile({3, 1, 2, 4}, 0.5), 2.0);
  EXPECT_EQ(Percentile({3, 1, 2, 4}, 0.99), 4.0);
  EXPECT_EQ(Percentile({5}, 0.0), 5.0);
}

TEST(TrajectoryCapture, ACaptureFileReadsBackWithItsShapePointsAndBranches) {
  TrajectoryCapture capture;
  for (std::uint32_t k = 0; k < 3; ++k) capture.Add(Chunk(4, k, 1, k == 2, milliseconds(10 * k)));
  capture.Add(Chunk(5, 0, 0, true, milliseconds(40)));  // Replaced before it began: no samples.
  const std::string path = ::testing::TempDir() + "capture.json";
  WriteCapture(path, capture.trajectories());
  const PathFile read = ReadPathFile(path);  // The last trajectory with samples: 4.
  EXPECT_EQ(read.object_id, "plate");
  ASSERT_EQ(read.samples.size(), 3u);
  EXPECT_DOUBLE_EQ(read.samples[2].t, 0.02);
  EXPECT_DOUBLE_EQ(read.samples[2].X_WO.translation().x(), 0.02);
  ASSERT_EQ(read.samples[2].p_WS.size(), 1u);
  EXPECT_DOUBLE_EQ(read.samples[2].p_WS[0].x(), 0.02);
  EXPECT_EQ(read.samples[1].branch, 1);  // a plate bowed towards -z, as it was streamed
  EXPECT_EQ(read.samples[2].branch, 0);
  EXPECT_EQ(ReadPathFile(path, 4).samples.size(), 3u);
  try {
    ReadPathFile(path, 9);
    ADD_FAILURE() << "found trajectory 9";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no trajectory 9"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryCapture, ReadsPlanOfflineJsonAndCsv) {
  const std::string pose = R"({"xyz": [0.1, 0.2, 0.3], "quat_wxyz": [1, 0, 0, 0]})";
  const std::string json = TempFile(
      "path.json", "[{\"t\": 0, \"m\": [0.5], \"X_WO\": " + pose + ", \"X_WA1\": " + pose +
                       ", \"X_WA2\": " + pose + "}, {\"t\": 0.1, \"m\": [0.45], \"X_WO\": " + pose +
                       ", \"X_WA1\": " + pose + ", \"X_WA2\": " + pose + "}]");
  const PathFile from_json = ReadPathFile(json);
  ASSERT_EQ(from_json.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(from_json.samples[1].m[0], 0.45);
  EXPECT_DOUBLE_EQ(from_json.samples[1].X_WO.translation().z(), 0.3);
  EXPECT_TRUE(from_json.samples[1].p_WS.empty());

  std::string header = "t,d";
  for (const char* f : {"O", "A1", "A2"}) {
    for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) {
      header += std::string(",") + f + "_" + c;
    }
  }
  const std::string row = ",0.1,0.2,0.3,1,0,0,0,0,0,0,1,0,0,0,0,0,0,1,0,0,0\n";
  const std::string csv = TempFile("path.csv", header + "\n0,0.5" + row + "0.1,0.45" + row);
  const PathFile from_csv = ReadPathFile(csv);
  ASSERT_EQ(from_csv.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(from_csv.samples[1].t, 0.1);
  EXPECT_DOUBLE_EQ(from_csv.samples[1].m[0], 0.45);
  EXPECT_DOUBLE_EQ(from_csv.samples[0].X_WO.translation().y(), 0.2);

  ExpectReadFails(TempFile("bad.csv", header + "\n0,x" + row), "is not a number");
}

TEST(TrajectoryCapture, RefusesFilesThatAreNotPaths) {
  ExpectReadFails(::testing::TempDir() + "does-not-exist.json", "cannot be read");
  ExpectReadFails(TempFile("empty.json", "  \n"), "the file is empty");
  ExpectReadFails(TempFile("garbage.json", "{not json"), "not JSON and not a CSV path");
  ExpectReadFails(TempFile("other.json", R"({"hello": 1})"), "not a path file");
  ExpectReadFails(TempFile("none.json", "[]"), "the path has no samples");
  ExpectReadFails(TempFile("missing.json", R"([{"t": 0, "m": [0.5]}])"),
                  "samples[0]: no field 'X_WO'");
  ExpectReadFails(TempFile("nan.json", R"([{"t": "soon"}])"), "samples[0].t: expected a number");
}

}  // namespace
}  // namespace deformd::service
