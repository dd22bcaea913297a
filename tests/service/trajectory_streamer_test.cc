// The streamer over DDS within one process (ctest runs it once per profile): a controller
// subscribed to rt/deformd/trajectory receives every sample of a stream in order, stamped at the
// planned start, ending with the final marker; StopAll ends a stream early with its final marker;
// LastEnd says where a client's last trajectory ends; bad requests are refused with a message.
#include "deformd/service/trajectory_streamer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "deformd/service/client.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "domain_ids.h"
#include "profile_under_test.h"
#include "stream_requests.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace deformd::service {
namespace {

using std::chrono::milliseconds;

constexpr milliseconds kSafety{20000};  // Safety net only.

StreamRequest Request(const std::string& client, std::uint64_t id, int n, double rate_hz,
                      std::chrono::system_clock::time_point start) {
  return testing::LinearStream(client, id, n, rate_hz, start);
}

ServiceConfig Config() {
  ServiceConfig config;
  config.domain_id = 0;
  return config;
}

class TrajectoryStreamerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { LoadProfiles(""); }
  std::uint32_t domain() const {
    return testing::DomainForProfile(testing::kTrajectoryStreamerUdp,
                                     testing::kTrajectoryStreamerShm);
  }
};

TEST_F(TrajectoryStreamerTest, AControllerReceivesEverySampleInOrderThenTheFinalMarker) {
  const ServiceConfig config = Config();
  Participant server(domain(), "streamer");
  TrajectoryStreamer streamer(server, config);
  Client controller("", domain());
  controller.SubscribeTrajectory();
  ASSERT_TRUE(controller.WaitForTrajectoryWriters(1, kSafety));
  // Discovery is not symmetric: the writer must have matched the controller too, or the first
  // chunks of a VOLATILE stream go to nobody.
  ASSERT_TRUE(streamer.WaitForSubscribers(1, kSafety));

  const auto start = std::chrono::system_clock::now() + milliseconds(50);
  const std::uint64_t id = streamer.NextId();
  EXPECT_GT(id, 0u);
  EXPECT_NE(streamer.NextId(), id);
  streamer.Start(Request("c1", id, 50, 200.0, start));

  std::uint32_t expected_seq = 0;
  int samples = 0;
  bool final_seen = false;
  while (!final_seen) {
    auto r = controller.NextTrajectoryChunk(kSafety);
    ASSERT_TRUE(r.has_value()) << "no chunk after " << samples << " samples";
    const auto& c = r->chunk;
    EXPECT_EQ(c.trajectory_id(), id);
    EXPECT_EQ(c.sequence_number(), expected_seq++);
    EXPECT_EQ(c.object_id(), "plate");
    EXPECT_DOUBLE_EQ(c.rate_hz(), 200.0);
    const auto stamp = std::chrono::seconds(c.header().stamp().sec()) +
                       std::chrono::nanoseconds(c.header().stamp().nanosec());
    EXPECT_EQ(std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()),
              stamp);
    for (const auto& s : c.samples()) {
      EXPECT_DOUBLE_EQ(s.time_from_start_s(), samples / 200.0);
      ++samples;
    }
    final_seen = c.is_final();
  }
  EXPECT_EQ(samples, 50);
  const auto figures = streamer.figures();
  EXPECT_EQ(figures.streams_started, 1u);
  EXPECT_EQ(figures.samples_sent, 50u);

  auto end = streamer.LastEnd("c1");
  ASSERT_TRUE(end.has_value());
  EXPECT_DOUBLE_EQ(end->t, 49 / 200.0);
  EXPECT_FALSE(streamer.LastEnd("nobody").has_value());
}

TEST_F(TrajectoryStreamerTest, StopAllEndsAStreamEarlyWithItsFinalMarker) {
  const ServiceConfig config = Config();
  Participant server(domain(), "streamer");
  TrajectoryStreamer streamer(server, config);
  Client controller("", domain());
  controller.SubscribeTrajectory();
  ASSERT_TRUE(controller.WaitForTrajectoryWriters(1, kSafety));
  // Discovery is not symmetric: the writer must have matched the controller too, or the first
  // chunks of a VOLATILE stream go to nobody.
  ASSERT_TRUE(streamer.WaitForSubscribers(1, kSafety));

  // 10 s long: it is still running when StopAll comes.
  streamer.Start(Request("c1", streamer.NextId(), 1000, 100.0, std::chrono::system_clock::now()));
  auto first = controller.NextTrajectoryChunk(kSafety);
  ASSERT_TRUE(first.has_value());
  streamer.StopAll();
  std::uint32_t expected_seq = 1;
  for (;;) {
    auto r = controller.NextTrajectoryChunk(kSafety);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->chunk.sequence_number(), expected_seq++);
    if (r->chunk.is_final()) {
      EXPECT_TRUE(r->chunk.samples().empty());
      break;
    }
  }
  EXPECT_LT(expected_seq, 1000u);
  // The client's last trajectory now ends where the controller was told to stop.
  auto end = streamer.LastEnd("c1");
  ASSERT_TRUE(end.has_value());
  EXPECT_LT(end->t, 9.99);
}

TEST_F(TrajectoryStreamerTest, Ros2ControllersGetTheWholeJointTrajectoryOnce) {
  const ServiceConfig config = Config();
  Participant server(domain(), "streamer");
  TrajectoryStreamer streamer(server, config);
  Participant controller(domain(), "joint trajectory controller");
  Topic<trajectory_msgs::msg::JointTrajectoryPubSubType> topic(controller, kJointTrajectoryTopic);
  EXPECT_EQ(topic.type_name(), "trajectory_msgs::msg::dds_::JointTrajectory_");
  Reader<trajectory_msgs::msg::JointTrajectoryPubSubType> reader(topic, kJointTrajectoryQos, 8,
                                                                 QueueOverflow::kRefuseNew);
  ASSERT_TRUE(reader.WaitForWriters(1, kSafety));
  ASSERT_TRUE(streamer.WaitForJointTrajectorySubscribers(1, kSafety));

  const auto start = std::chrono::system_clock::now() + milliseconds(20);
  streamer.Start(Request("c1", streamer.NextId(), 30, 100.0, start));
  auto received = reader.queue().PopFor(kSafety);
  ASSERT_TRUE(received.has_value());
  const auto& jt = received->data;
  EXPECT_EQ(jt.joint_names(), (std::vector<std::string>{"d", "object_x", "object_y", "object_z",
                                                        "object_rx", "object_ry", "object_rz"}));
  ASSERT_EQ(jt.points().size(), 30u);
  EXPECT_DOUBLE_EQ(jt.points()[10].positions()[0], 0.51);
  EXPECT_NEAR(jt.points()[10].velocities()[0], 0.1, 1e-9);
  EXPECT_EQ(jt.points()[29].time_from_start().nanosec(), 290000000u);
  const auto stamp = std::chrono::seconds(jt.header().stamp().sec()) +
                     std::chrono::nanoseconds(jt.header().stamp().nanosec());
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()), stamp);
}

TEST_F(TrajectoryStreamerTest, PlacesForStreamsAreBoundedByMaxStreamsPerClient) {
  ServiceConfig config = Config();
  config.max_streams = 2;
  Participant server(domain(), "streamer");
  TrajectoryStreamer streamer(server, config);
  EXPECT_EQ(streamer.max_streams(), 2u);
  {
    auto a = streamer.Reserve("a");
    auto b = streamer.Reserve("b");
    ASSERT_TRUE(a.has_value());
    ASSERT_TRUE(b.has_value());
    EXPECT_FALSE(streamer.Reserve("c").has_value());
    EXPECT_TRUE(streamer.Reserve("a").has_value());  // Its next stream replaces its own.
    b.reset();
    EXPECT_TRUE(streamer.Reserve("c").has_value());
  }
  EXPECT_EQ(streamer.figures().streams_refused, 1u);

  // A stream in flight holds its client's place after the reservation is given back.
  {
    auto a = streamer.Reserve("a");
    ASSERT_TRUE(a.has_value());
    streamer.Start(Request("a", streamer.NextId(), 2000, 100.0, std::chrono::system_clock::now()));
  }
  auto b = streamer.Reserve("b");
  ASSERT_TRUE(b.has_value());
  EXPECT_FALSE(streamer.Reserve("c").has_value());
  // Once it ends, the place is free again.
  streamer.StopAll();
  bool granted = false;
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (!granted && std::chrono::steady_clock::now() < until) {
    granted = streamer.Reserve("c").has_value();
    if (!granted) std::this_thread::sleep_for(milliseconds(5));
  }
  EXPECT_TRUE(granted);
}

TEST_F(TrajectoryStreamerTest, RefusesARequestWithoutSamplesOrRate) {
  const ServiceConfig config = Config();
  Participant server(domain(), "streamer");
  TrajectoryStreamer streamer(server, config);
  const auto now = std::chrono::system_clock::now();
  EXPECT_THROW(streamer.Start(Request("c1", 1, 0, 100.0, now)), std::invalid_argument);
  EXPECT_THROW(streamer.Start(Request("c1", 1, 5, -1.0, now)), std::invalid_argument);
  EXPECT_EQ(streamer.figures().streams_started, 0u);
}

}  // namespace
}  // namespace deformd::service
