// deformd in the ROS graph: a reader of ros_discovery_info (what `ros2 node list` reads) gets
// deformd's ParticipantEntitiesInfo: its participant's GID, the node name and namespace the
// configuration gives, and the GIDs of its endpoints, among them the writer of rt/deformd/status
// (known here from a heartbeat's sample identity), all of deformd's participant.
#include "deformd/service/ros_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <string>

#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/topics.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

using InfoType = rmw_dds_common::msg::ParticipantEntitiesInfoPubSubType;

bool SameParticipant(const rmw_dds_common::msg::Gid& a, const rmw_dds_common::msg::Gid& b) {
  return std::equal(a.data().begin(), a.data().begin() + 12, b.data().begin());
}

TEST(RosGraph, DiscoveryInfoNamesTheNodeAndItsEndpoints) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kRosGraphUdp, kRosGraphShm);
  DeformdUnderTest deformd(domain, "ros_graph", 2, "", "", "",
                           "ros2: {node_name: cell_planner, node_namespace: /cell_1}\n");
  service::Participant participant(domain, "graph watcher");
  service::Topic<InfoType> info_topic(participant, service::kRosDiscoveryInfoTopic);
  service::Reader<InfoType> infos(info_topic, service::EndpointQos{true, true, 1, false}, 16,
                                  service::QueueOverflow::kDropOldest);
  service::Topic<deformd::msg::ServiceStatusPubSubType> status_topic(participant,
                                                                     service::kStatusTopic);
  service::Reader<deformd::msg::ServiceStatusPubSubType> statuses(
      status_topic, service::kStatusQos, 4, service::QueueOverflow::kDropOldest);
  const auto status = statuses.queue().PopFor(kSafety);
  ASSERT_TRUE(status.has_value());
  const rmw_dds_common::msg::Gid status_writer =
      service::GidOf(status->sample_identity.writer_guid());

  std::optional<rmw_dds_common::msg::ParticipantEntitiesInfo> deformd_info;
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (!deformd_info && std::chrono::steady_clock::now() < until) {
    auto received = infos.queue().PopFor(std::chrono::milliseconds(1000));
    if (received && SameParticipant(received->data.gid(), status_writer)) {
      deformd_info = received->data;
    }
  }
  ASSERT_TRUE(deformd_info.has_value());
  ASSERT_EQ(deformd_info->node_entities_info_seq().size(), 1u);
  const auto& node = deformd_info->node_entities_info_seq()[0];
  EXPECT_EQ(node.node_name(), "cell_planner");
  EXPECT_EQ(node.node_namespace(), "/cell_1");
  EXPECT_NE(std::find(node.writer_gid_seq().begin(), node.writer_gid_seq().end(), status_writer),
            node.writer_gid_seq().end());
  EXPECT_FALSE(node.reader_gid_seq().empty());
  for (const auto& gid : node.reader_gid_seq()) EXPECT_TRUE(SameParticipant(gid, status_writer));
  for (const auto& gid : node.writer_gid_seq()) EXPECT_TRUE(SameParticipant(gid, status_writer));
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
