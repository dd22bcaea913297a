// deformd against a peer of another vendor (tests/integration/cyclone_peer_main.cc, Eclipse Cyclone
// DDS on UDP loopback, deploy/cyclonedds/loopback.xml), as ROS 2 nodes on rmw_cyclonedds_cpp meet
// it: a Cyclone-published map is accepted; Cyclone readers of rt/deformd/joint_trajectory and
// rt/deformd/trajectory made just before the plan request (deformd having streamed to others
// before) receive the first trajectory whole (the same points as a Fast DDS reader that was there
// all along, and every chunk from the first); a request in rmw_cyclonedds_cpp's layout gets a
// reply whose header echoes the request's; a request too short for that header is refused and
// counted.
// ctest runs it with deformd on udp_loopback.xml and on shm_udp_loopback.xml.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace deformd::testing {
namespace {

/// This run's domain: `udp` with udp_loopback.xml, `shm` with shm_udp_loopback.xml.
std::uint32_t Domain(std::uint32_t udp, std::uint32_t shm) {
  const char* file = std::getenv(service::kProfilesEnvVar);
  const std::string path = file != nullptr ? file : "";
  if (path.find("/shm_udp_loopback.xml") != std::string::npos) return shm;
  EXPECT_NE(path.find("/udp_loopback.xml"), std::string::npos)
      << "set " << service::kProfilesEnvVar << " to deploy/fastdds/udp_loopback.xml or "
      << "shm_udp_loopback.xml";
  return udp;
}

/// The peer's `key=value` lines.
std::map<std::string, std::string> ParseOutput(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

struct PeerRun {
  std::optional<int> rc;
  std::map<std::string, std::string> out;
  std::string text;
};

PeerRun RunPeer(std::uint32_t domain, const std::string& tag, std::vector<std::string> args) {
  setenv("CYCLONEDDS_URI", "file://" DEFORMD_SOURCE_DIR "/deploy/cyclonedds/loopback.xml", 1);
  args.insert(args.begin(), {CYCLONE_PEER_BIN, "--domain=" + std::to_string(domain)});
  const std::string out = Temp("cyclone_peer_" + tag + "_" + std::to_string(domain) + ".out");
  const std::string err = Temp("cyclone_peer_" + tag + "_" + std::to_string(domain) + ".err");
  ChildProcess peer(args, out, err);
  PeerRun run;
  run.rc = peer.Wait(std::chrono::seconds(180));
  run.text = ReadFile(out) + ReadFile(err);
  run.out = ParseOutput(ReadFile(out));
  return run;
}

std::string List(const std::vector<double>& v) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
  return s.str();
}

std::string Pose(const geometry_msgs::msg::Pose& p) {  // x,y,z,qw,qx,qy,qz
  return List({p.position().x(), p.position().y(), p.position().z(), p.orientation().w(),
               p.orientation().x(), p.orientation().y(), p.orientation().z()});
}

/// A Cyclone-published map, then the plan asked by a Cyclone client whose trajectory reader is
/// new: what a ros2_control controller on rmw_cyclonedds_cpp does after it starts.
TEST(CyclonePeer, MapAcceptedAndFreshReaderGetsTheFirstTrajectoryWhole) {
  service::LoadProfiles("");
  const std::uint32_t domain = Domain(kCycloneFirstTrajectoryUdp, kCycloneFirstTrajectoryShm);
  DeformdUnderTest deformd(domain, "cyclone_first");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));

  // A Fast DDS reader matched long before the plan: what deformd sent, to compare with.
  service::Participant participant(domain, "reference");
  service::Topic<trajectory_msgs::msg::JointTrajectoryPubSubType> topic(
      participant, service::kJointTrajectoryTopic);
  service::Reader<trajectory_msgs::msg::JointTrajectoryPubSubType> reference(
      topic, service::kJointTrajectoryQos, 16, service::QueueOverflow::kDropOldest);
  ASSERT_TRUE(reference.WaitForWriters(1, kSafety));

  const octomap_msgs::msg::Octomap map = ScenarioMap();
  const std::string map_file = Temp("cyclone_map_" + std::to_string(domain) + ".bin");
  {
    std::ofstream f(map_file, std::ios::binary);
    f.write(reinterpret_cast<const char*>(map.data().data()),
            static_cast<std::streamsize>(map.data().size()));
  }
  std::ostringstream resolution;
  resolution.precision(17);
  resolution << map.resolution();
  const PeerRun published =
      RunPeer(domain, "map", {"map", "--file=" + map_file, "--resolution=" + resolution.str()});
  ASSERT_EQ(published.rc, std::optional<int>(0)) << published.text;
  EXPECT_EQ(published.out.at("map_acked"), "1");
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value());
  ASSERT_TRUE(status->has_map()) << status->last_map_error();

  // deformd has streamed before (to a Fast DDS client), not just now: the Cyclone reader is new
  // to a writer whose next sample is not its first.
  const auto earlier = client.Plan(ScenarioRequest(30.0), kSafety);
  ASSERT_TRUE(earlier.has_value());
  ASSERT_EQ(earlier->status(), deformd::srv::SOLVED) << earlier->message();
  ASSERT_TRUE(reference.queue().PopFor(kSafety).has_value());

  const deformd::srv::Plan_Request r = ScenarioRequest(30.0);
  const PeerRun plan = RunPeer(
      domain, "plan",
      {"plan", "--object=" + r.object_id(), "--start=" + List(r.start_constraint()),
       "--start-pose=" + Pose(r.start_pose()), "--goal=" + List(r.goal_constraint()),
       "--goal-pose=" + Pose(r.goal_pose()), "--deadline=30",
       "--rate=" + List({r.stream_rate_hz()}), "--seed=" + std::to_string(r.seed()), "--seq=41"});
  ASSERT_EQ(plan.rc, std::optional<int>(0)) << plan.text;
  EXPECT_EQ(plan.out.at("reply_header_match"), "1") << plan.text;
  ASSERT_EQ(plan.out.at("reply_status"), std::to_string(deformd::srv::SOLVED)) << plan.text;

  const auto sent = reference.queue().PopFor(kSafety);
  ASSERT_TRUE(sent.has_value());
  ASSERT_FALSE(sent->data.points().empty());
  const auto& last = sent->data.points().back().time_from_start();
  ASSERT_EQ(plan.out.at("trajectory_received"), "1") << plan.text << "\n" << deformd.Log();
  EXPECT_EQ(plan.out.at("trajectory_points"), std::to_string(sent->data.points().size()));
  // deformd's own chunks, read as fresh: the whole stream from its first chunk.
  EXPECT_EQ(plan.out.at("chunks_in_order_from_zero"), "1") << plan.text;
  EXPECT_EQ(plan.out.at("chunks_final"), "1") << plan.text;
  EXPECT_EQ(plan.out.at("chunks_samples"), std::to_string(sent->data.points().size()));
  // The trajectory says which request it answers: the reply's trajectory id.
  EXPECT_EQ(plan.out.at("trajectory_frame_id"),
            "deformd/" + r.object_id() + "/trajectory/" + plan.out.at("reply_trajectory_id"));
  EXPECT_EQ(plan.out.at("trajectory_last_time_ns"),
            std::to_string(static_cast<std::int64_t>(last.sec()) * 1000000000 + last.nanosec()));
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

/// Requests in rmw_cyclonedds_cpp's layout that do not decode: one too short for the 16-byte
/// header is refused unanswered (deformd logs why) and counted; one that is only a header is
/// answered INVALID_REQUEST behind the same header, and counted.
TEST(CyclonePeer, MalformedRequestsInCycloneLayoutAreRefusedAndCounted) {
  service::LoadProfiles("");
  const std::uint32_t domain = Domain(kCycloneRequestLayoutUdp, kCycloneRequestLayoutShm);
  DeformdUnderTest deformd(domain, "cyclone_layout");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));

  const PeerRun cut = RunPeer(domain, "cut", {"short-request", "--words=2", "--reply-wait-ms=0"});
  ASSERT_EQ(cut.rc, std::optional<int>(0)) << cut.text;
  auto status =
      WaitForStatusWhere(client, [](const auto& s) { return s.requests_bad_header() > 0; });
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->requests_bad_header(), 1u);
  EXPECT_EQ(status->requests_undecodable(), 0u);

  const PeerRun header_only = RunPeer(domain, "header", {"short-request", "--words=4"});
  ASSERT_EQ(header_only.rc, std::optional<int>(0)) << header_only.text;
  EXPECT_EQ(header_only.out.at("replied"), "1") << header_only.text;
  EXPECT_EQ(header_only.out.at("reply_header_match"), "1") << header_only.text;
  EXPECT_EQ(header_only.out.at("reply_status"), std::to_string(deformd::srv::INVALID_REQUEST));
  EXPECT_EQ(header_only.out.at("reply_message"),
            "the request does not decode as deformd/srv/Plan_Request (after an rmw_cyclonedds_cpp "
            "request header): it ends too early");
  status = WaitForStatusWhere(client, [](const auto& s) { return s.requests_undecodable() > 0; });
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->requests_undecodable(), 1u);
  EXPECT_EQ(status->requests_bad_header(), 1u);

  // A client of deformd's own (rmw_fastrtps_cpp's layout) is still answered as before.
  const auto reply = client.Plan(ScenarioRequest(5.0), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::NO_MAP) << reply->message();
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
