// The DDS-free half of streaming: chunking, joint names, sample conversion, and the schedule's
// bookkeeping when streams end, are replaced or are stopped, driven by a clock of the test's own.
#include "deformd/service/trajectory_stream.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "allocation_counter.h"
#include "deformd/service/trajectory_streamer.h"
#include "stream_requests.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

StreamRequest MakeRequest(const std::string& client, std::uint64_t id, int n, double rate_hz) {
  testing::LinearMotion motion;
  motion.dm = 0.01;
  motion.p0 = Eigen::Vector3d(0.0, 0.0, 1.0);
  motion.dp = Eigen::Vector3d(0.1, 0.0, 0.0);
  motion.yaw_step = 0.02;
  motion.shape_points = true;
  return testing::LinearStream(
      client, id, n, rate_hz,
      std::chrono::system_clock::time_point(std::chrono::seconds(1700000000)) +
          std::chrono::nanoseconds(250000000),
      motion);
}

// Records what a schedule sends.
struct RecordingSink : StreamSink {
  struct Sent {
    std::uint64_t trajectory_id;
    std::uint32_t sequence_number;
    bool is_final;
    std::size_t samples;
  };
  void SendChunk(const deformd::msg::TrajectoryChunk& c) override {
    chunks.push_back({c.trajectory_id(), c.sequence_number(), c.is_final(), c.samples().size()});
  }
  void SendJointTrajectory(const trajectory_msgs::msg::JointTrajectory& t) override {
    joint.push_back(t);
  }
  void Ended(const PreparedStream& s, bool early) override {
    ended.push_back({s.trajectory_id, early});
    ended_at.push_back(s.last_sent().t);
  }
  std::vector<Sent> chunks;
  std::vector<trajectory_msgs::msg::JointTrajectory> joint;
  std::vector<std::pair<std::uint64_t, bool>> ended;
  std::vector<double> ended_at;
};

// Counts only, so that sending through it allocates nothing of its own.
struct CountingSink : StreamSink {
  void SendChunk(const deformd::msg::TrajectoryChunk& c) override { samples += c.samples().size(); }
  void SendJointTrajectory(const trajectory_msgs::msg::JointTrajectory&) override {}
  std::size_t samples = 0;
};

TEST(TrajectoryStream, OneSamplePerChunkUpToOneKilohertzThenSmallChunks) {
  EXPECT_EQ(SamplesPerChunk(10.0), 1u);
  EXPECT_EQ(SamplesPerChunk(500.0), 1u);
  EXPECT_EQ(SamplesPerChunk(1000.0), 1u);
  EXPECT_EQ(SamplesPerChunk(1500.0), 2u);
  EXPECT_EQ(SamplesPerChunk(4000.0), 4u);
}

TEST(TrajectoryStream, ChunksAreNumberedFromZeroAndOnlyTheLastIsFinal) {
  const auto start = Clock::now();
  auto s = PrepareStream(MakeRequest("a", 7, 9, 4000.0), start);
  ASSERT_EQ(s->chunks.size(), 3u);  // 4, 4, 1 samples.
  std::size_t total = 0;
  for (std::size_t k = 0; k < s->chunks.size(); ++k) {
    EXPECT_EQ(s->chunks[k].sequence_number(), k);
    EXPECT_EQ(s->chunks[k].is_final(), k + 1 == s->chunks.size());
    EXPECT_EQ(s->chunks[k].trajectory_id(), 7u);
    EXPECT_EQ(s->chunks[k].object_id(), "plate");
    total += s->chunks[k].samples().size();
  }
  EXPECT_EQ(total, 9u);
  EXPECT_EQ(s->chunks[2].samples().size(), 1u);
  // A chunk goes out when its first sample is due.
  EXPECT_EQ(s->send_offsets[1], std::chrono::nanoseconds(1000000));
}

TEST(TrajectoryStream, HeaderIsStampedAtThePlannedStartInTheWorldFrame) {
  auto s = PrepareStream(MakeRequest("a", 1, 3, 100.0), Clock::now());
  for (const auto& c : s->chunks) {
    EXPECT_EQ(c.header().stamp().sec(), 1700000000);
    EXPECT_EQ(c.header().stamp().nanosec(), 250000000u);
    EXPECT_EQ(c.header().frame_id(), "world");
  }
  EXPECT_EQ(s->joint_trajectory.header().stamp().sec(), 1700000000);
  EXPECT_EQ(s->joint_trajectory.header().stamp().nanosec(), 250000000u);
}

TEST(TrajectoryStream, JointTrajectoryFrameIdNamesTheObjectAndTheTrajectory) {
  auto s = PrepareStream(MakeRequest("a", 42, 3, 100.0), Clock::now());
  EXPECT_EQ(s->joint_trajectory.header().frame_id(), "deformd/plate/trajectory/42");
  EXPECT_EQ(s->hold.header().frame_id(), "deformd/plate/trajectory/42");
  EXPECT_EQ(TrajectoryIdOfFrameId(s->joint_trajectory.header().frame_id()),
            std::optional<std::uint64_t>(42));
}

TEST(TrajectoryStream, TrajectoryIdIsReadBackOnlyFromTheFrameIdsDeformdMakes) {
  EXPECT_EQ(TrajectoryIdOfFrameId(TrajectoryFrameId("a/b", 18446744073709551615ull)),
            std::optional<std::uint64_t>(18446744073709551615ull));
  EXPECT_EQ(TrajectoryIdOfFrameId("world"), std::nullopt);
  EXPECT_EQ(TrajectoryIdOfFrameId("deformd/plate/trajectory/"), std::nullopt);
  EXPECT_EQ(TrajectoryIdOfFrameId("deformd/plate/trajectory/4x"), std::nullopt);
  EXPECT_EQ(TrajectoryIdOfFrameId("deformd/plate/trajectory/18446744073709551616"), std::nullopt);
  EXPECT_EQ(TrajectoryIdOfFrameId("other/plate/trajectory/4"), std::nullopt);
}

TEST(TrajectoryStream, JointNamesAreTheParametersThenThePoseAndRotationVector) {
  EXPECT_EQ(JointNames({"xi1", "xi3", "theta"}),
            (std::vector<std::string>{"xi1", "xi3", "theta", "object_x", "object_y", "object_z",
                                      "object_rx", "object_ry", "object_rz"}));
}

TEST(TrajectoryStream, SamplesConvertToTheWireWithPosesAndShapePoints) {
  auto s = PrepareStream(MakeRequest("a", 1, 3, 100.0), Clock::now());
  const auto& w = s->chunks[2].samples().front();
  EXPECT_DOUBLE_EQ(w.time_from_start_s(), 0.02);
  ASSERT_EQ(w.constraint().size(), 1u);
  EXPECT_DOUBLE_EQ(w.constraint()[0], 0.52);
  EXPECT_DOUBLE_EQ(w.object_pose().position().x(), 0.2);
  EXPECT_DOUBLE_EQ(w.object_pose().position().z(), 1.0);
  // A rotation of 0.04 rad about z: q = (0, 0, sin 0.02, cos 0.02).
  EXPECT_NEAR(w.object_pose().orientation().z(), std::sin(0.02), 1e-12);
  EXPECT_NEAR(w.object_pose().orientation().w(), std::cos(0.02), 1e-12);
  ASSERT_EQ(w.shape_points().size(), 2u);
  EXPECT_DOUBLE_EQ(w.shape_points()[0].x(), 0.2);
  EXPECT_NEAR(w.shape_points()[1].y(), 0.1 * std::sin(0.04), 1e-12);
}

TEST(TrajectoryStream, JointTrajectoryHoldsPositionsVelocitiesAndTimes) {
  auto s = PrepareStream(MakeRequest("a", 1, 5, 100.0), Clock::now());
  const auto& jt = s->joint_trajectory;
  ASSERT_EQ(jt.joint_names().size(), 7u);
  ASSERT_EQ(jt.points().size(), 5u);
  const auto& p = jt.points()[2];
  ASSERT_EQ(p.positions().size(), 7u);
  EXPECT_DOUBLE_EQ(p.positions()[0], 0.52);
  EXPECT_DOUBLE_EQ(p.positions()[1], 0.2);
  EXPECT_NEAR(p.positions()[6], 0.04, 1e-12);  // rotation vector z.
  // Central differences: d grows 0.01 per 0.01 s, x 0.1 per 0.01 s, the rotation 0.02 per 0.01 s.
  ASSERT_EQ(p.velocities().size(), 7u);
  EXPECT_NEAR(p.velocities()[0], 1.0, 1e-9);
  EXPECT_NEAR(p.velocities()[1], 10.0, 1e-9);
  EXPECT_NEAR(p.velocities()[6], 2.0, 1e-9);
  // Rest to rest.
  for (double v : jt.points().front().velocities()) EXPECT_EQ(v, 0.0);
  for (double v : jt.points().back().velocities()) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(p.time_from_start().sec(), 0);
  EXPECT_EQ(p.time_from_start().nanosec(), 20000000u);
}

TEST(TrajectoryStream, RefusesBadRequestsSayingWhatIsWrong) {
  auto expect_refused = [](StreamRequest r, const std::string& words) {
    try {
      PrepareStream(r, Clock::now());
      ADD_FAILURE() << "accepted; expected: " << words;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_refused(MakeRequest("a", 1, 0, 100.0), "has no samples");
  expect_refused(MakeRequest("a", 1, 3, 0.0), "rate_hz must be a positive number");
  expect_refused(MakeRequest("a", 1, 3, NAN), "rate_hz must be a positive number");
  StreamRequest wrong_size = MakeRequest("a", 1, 3, 100.0);
  wrong_size.parameter_names = {"xi1", "xi3"};
  expect_refused(wrong_size, "sample 0 has 1 constraint values, but 2 parameter names");
  StreamRequest backwards = MakeRequest("a", 1, 3, 100.0);
  backwards.samples[2].t = 0.0;
  expect_refused(backwards, "sample 2 has time");
}

TEST(StreamSchedule, SendsEachChunkWhenDueAndEndsWithTheFinalMarker) {
  const auto t0 = Clock::now();
  StreamSchedule schedule;
  RecordingSink sink;
  schedule.Adopt(PrepareStream(MakeRequest("a", 1, 4, 100.0), t0), sink);
  ASSERT_EQ(sink.joint.size(), 1u);  // The whole JointTrajectory goes out when the stream begins.
  EXPECT_EQ(sink.joint[0].points().size(), 4u);
  schedule.SendDue(t0 + milliseconds(5), sink);
  EXPECT_EQ(sink.chunks.size(), 1u);
  EXPECT_EQ(*schedule.NextDue(), t0 + milliseconds(10));
  schedule.SendDue(t0 + milliseconds(30), sink);
  ASSERT_EQ(sink.chunks.size(), 4u);
  for (std::uint32_t k = 0; k < 4; ++k) EXPECT_EQ(sink.chunks[k].sequence_number, k);
  EXPECT_TRUE(sink.chunks.back().is_final);
  EXPECT_EQ(schedule.in_flight(), 0u);
  EXPECT_FALSE(schedule.NextDue());
  ASSERT_EQ(sink.ended.size(), 1u);
  EXPECT_FALSE(sink.ended[0].second);
  EXPECT_EQ(schedule.samples_sent(), 4u);
}

TEST(StreamSchedule, ANewStreamForAClientReplacesItsStreamWithAFinalMarker) {
  const auto t0 = Clock::now();
  StreamSchedule schedule;
  RecordingSink sink;
  schedule.Adopt(PrepareStream(MakeRequest("a", 1, 10, 100.0), t0), sink);
  schedule.Adopt(PrepareStream(MakeRequest("b", 2, 3, 100.0), t0), sink);
  schedule.SendDue(t0 + milliseconds(25), sink);  // a: 0, 1, 2; b: 0, 1, 2 (final).
  schedule.Adopt(PrepareStream(MakeRequest("a", 3, 2, 100.0), t0 + milliseconds(25)), sink);
  EXPECT_EQ(schedule.replaced(), 1u);
  schedule.SendDue(t0 + milliseconds(100), sink);

  std::map<std::uint64_t, std::vector<RecordingSink::Sent>> by_id;
  for (const auto& c : sink.chunks) by_id[c.trajectory_id].push_back(c);
  ASSERT_EQ(by_id.size(), 3u);
  for (const auto& [id, chunks] : by_id) {
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      EXPECT_EQ(chunks[k].sequence_number, k) << "trajectory " << id;
      EXPECT_EQ(chunks[k].is_final, k + 1 == chunks.size()) << "trajectory " << id;
    }
  }
  ASSERT_EQ(by_id[1].size(), 4u);  // Three samples, then the end marker with none.
  EXPECT_EQ(by_id[1].back().samples, 0u);
  EXPECT_EQ(by_id[2].size(), 3u);
  EXPECT_EQ(by_id[3].size(), 2u);
  // A replaced stream gets no hold: the new JointTrajectory takes its place at once.
  EXPECT_EQ(sink.joint.size(), 3u);
  EXPECT_EQ(sink.joint[2].points().size(), 2u);
}

TEST(StreamSchedule, EndAllStopsEveryStreamAndHoldsTheLastSampleSent) {
  const auto t0 = Clock::now();
  StreamSchedule schedule;
  RecordingSink sink;
  schedule.Adopt(PrepareStream(MakeRequest("a", 1, 10, 100.0), t0), sink);
  schedule.SendDue(t0 + milliseconds(15), sink);  // Samples 0 and 1.
  schedule.EndAll(sink);
  EXPECT_EQ(schedule.in_flight(), 0u);
  ASSERT_EQ(sink.chunks.size(), 3u);
  EXPECT_EQ(sink.chunks[2].sequence_number, 2u);
  EXPECT_TRUE(sink.chunks[2].is_final);
  ASSERT_EQ(sink.joint.size(), 2u);
  const auto& hold = sink.joint[1];
  EXPECT_EQ(hold.header().stamp().sec(), 0);  // "Now" to joint_trajectory_controller.
  ASSERT_EQ(hold.points().size(), 1u);
  EXPECT_DOUBLE_EQ(hold.points()[0].positions()[0], 0.51);
  EXPECT_DOUBLE_EQ(hold.points()[0].positions()[1], 0.1);
  ASSERT_EQ(sink.ended.size(), 1u);
  EXPECT_TRUE(sink.ended[0].second);
  EXPECT_DOUBLE_EQ(sink.ended_at[0], 0.01);
}

TEST(StreamSchedule, ACancelledStreamSendsOnlyItsFinalMarker) {
  StreamSchedule schedule;
  RecordingSink sink;
  auto s = PrepareStream(MakeRequest("a", 4, 10, 100.0), Clock::now());
  schedule.Cancel(*s, sink);
  ASSERT_EQ(sink.chunks.size(), 1u);
  EXPECT_EQ(sink.chunks[0].trajectory_id, 4u);
  EXPECT_EQ(sink.chunks[0].sequence_number, 0u);
  EXPECT_TRUE(sink.chunks[0].is_final);
  EXPECT_TRUE(sink.joint.empty());
}

TEST(StreamSchedule, SendingAllocatesNothingPerSample) {
  const auto t0 = Clock::now();
  StreamSchedule schedule;
  CountingSink sink;
  schedule.Adopt(PrepareStream(MakeRequest("a", 1, 500, 500.0), t0), sink);
  schedule.Adopt(PrepareStream(MakeRequest("b", 2, 500, 500.0), t0), sink);
  const long before = perception::testing::AllocationCount();
  for (int i = 0; i < 400; ++i) {
    schedule.SendDue(t0 + milliseconds(2 * i), sink);
  }
  const long after = perception::testing::AllocationCount();
  EXPECT_EQ(sink.samples, 800u);
  EXPECT_EQ(after - before, 0);
}

}  // namespace
}  // namespace deformd::service
