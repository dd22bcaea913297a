// Two processes on their own DDS domain, through the profile FASTRTPS_DEFAULT_PROFILES_FILE names
// (ctest runs this once with udp_loopback.xml and once with shm.xml): a child publishes an OctoMap
// with 1.5 MiB of data (then one of 8 MB) and a small message; this process receives both and
// compares them with what was sent, byte for byte.
#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

#include "child_process.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "domain_ids.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"
#include "profile_under_test.h"
#include "roundtrip_messages.h"

namespace deformd::testing {
namespace {

using service::EndpointQos;
using service::Participant;
using service::QueueOverflow;
using service::Reader;
using service::Topic;
using std::chrono::seconds;

// Safety net only: the test stops by itself as soon as both samples are in.
constexpr seconds kReceiveTimeout{90};

// Receives one OctoMap of `bytes` and the small message from a child process and compares both
// with what the child sent.
void ExpectRoundTrip(std::size_t bytes) {
  const std::uint32_t domain = DomainForProfile(kOctomapRoundTripUdp, kOctomapRoundTripShm);
  service::LoadProfiles("");
  Participant participant(domain, "octomap round-trip subscriber");
  Topic<octomap_msgs::msg::OctomapPubSubType> map_topic(participant, service::kOctomapTopic);
  Topic<srv::Plan_RequestPubSubType> small_topic(participant, kSmallTopic);
  Reader<octomap_msgs::msg::OctomapPubSubType> map_reader(map_topic, service::kOctomapQos, 4,
                                                          QueueOverflow::kRefuseNew);
  Reader<srv::Plan_RequestPubSubType> small_reader(small_topic, EndpointQos{true, true, 1, false},
                                                   4, QueueOverflow::kRefuseNew);
  EXPECT_EQ(map_topic.type_name(), "octomap_msgs::msg::dds_::Octomap_");

  ChildProcess publisher({OCTOMAP_PUBLISHER_BIN, std::to_string(domain), std::to_string(bytes)});

  auto map = map_reader.queue().PopFor(kReceiveTimeout);
  ASSERT_TRUE(map.has_value()) << "no OctoMap arrived";
  auto small = small_reader.queue().PopFor(kReceiveTimeout);
  ASSERT_TRUE(small.has_value()) << "no small message arrived";
  EXPECT_EQ(publisher.Wait(kReceiveTimeout), std::optional<int>(0));

  const octomap_msgs::msg::Octomap expected_map = MakeLargeOctomap(bytes);
  ASSERT_EQ(map->data.data().size(), bytes);
  EXPECT_TRUE(map->data.data() == expected_map.data()) << "OctoMap data differs";
  EXPECT_EQ(map->data.header().frame_id(), "map");
  EXPECT_EQ(map->data.id(), "OcTree");
  EXPECT_EQ(Serialize<octomap_msgs::msg::OctomapPubSubType>(map->data),
            Serialize<octomap_msgs::msg::OctomapPubSubType>(expected_map));
  EXPECT_EQ(Serialize<srv::Plan_RequestPubSubType>(small->data),
            Serialize<srv::Plan_RequestPubSubType>(MakeSmallMessage()));
  EXPECT_EQ(small->data.object_id(), "plate-u-hole");
  // Exactly one of each: nothing duplicated.
  EXPECT_FALSE(map_reader.queue().TryPop().has_value());
  EXPECT_FALSE(small_reader.queue().TryPop().has_value());
}

TEST(OctomapRoundTrip, LargeOctomapAndSmallMessageFromAnotherProcessArriveByteForByte) {
  ExpectRoundTrip(kLargeOctomapBytes);
}

// The profiles promise 8 MB messages (the SHM segment is sized for them).
TEST(OctomapRoundTrip, EightMegabyteOctomapArrivesByteForByte) {
  ExpectRoundTrip(std::size_t{8} * 1000 * 1000);
}

}  // namespace
}  // namespace deformd::testing
