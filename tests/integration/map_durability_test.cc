// deformd's map reader against an unlatched map publisher (octomap_server with latch: false, a
// VOLATILE writer): with the default dds.map_durability (transient_local) they do not match, and
// deformd counts the incompatible writer in its heartbeat (and logs the DURABILITY policy); with
// map_durability: volatile they match and the map is accepted.
#include <gtest/gtest.h>

#include <optional>

#include "deformd/service/client.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/topics.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

constexpr service::EndpointQos kUnlatched{true, false, 1, true};

TEST(MapDurability, UnlatchedPublisherIsCountedIncompatibleUnlessTheReaderIsVolatile) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kUnlatchedMapUdp, kUnlatchedMapShm);
  service::Participant participant(domain, "unlatched map publisher");
  service::Topic<octomap_msgs::msg::OctomapPubSubType> topic(participant, service::kOctomapTopic);
  service::Writer<octomap_msgs::msg::OctomapPubSubType> writer(topic, kUnlatched);
  {
    DeformdUnderTest latched(domain, "map_latched");
    service::Client client("", domain);
    ASSERT_TRUE(client.WaitForService(kSafety));
    const auto status =
        WaitForStatusWhere(client, [](const auto& s) { return s.incompatible_qos() > 0; });
    ASSERT_TRUE(status.has_value());
    EXPECT_EQ(status->incompatible_qos(), 1u);
    EXPECT_EQ(writer.matched_readers(), 0);
    EXPECT_EQ(latched.Stop(), std::optional<int>(0)) << latched.Log();
  }
  DeformdUnderTest unlatched(domain, "map_volatile", 2, "", ", map_durability: volatile");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(writer.WaitForReaders(1, kSafety));
  ASSERT_TRUE(writer.Write(ScenarioMap()));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(status->has_map()) << status->last_map_error();
  EXPECT_EQ(status->incompatible_qos(), 0u);
  EXPECT_EQ(unlatched.Stop(), std::optional<int>(0)) << unlatched.Log();
}

}  // namespace
}  // namespace deformd::testing
