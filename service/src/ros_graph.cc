#include "deformd/service/ros_graph.h"

#include <algorithm>
#include <utility>

namespace deformd::service {
namespace {

// As rmw_dds_common's ros_discovery_info: reliable, transient local, keep last 1.
constexpr EndpointQos kRosDiscoveryInfoQos{true, true, 1, false};

}  // namespace

rmw_dds_common::msg::Gid GidOf(const eprosima::fastrtps::rtps::GUID_t& guid) {
  rmw_dds_common::msg::Gid gid;
  std::array<std::uint8_t, 24> data{};
  std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, data.begin());
  std::copy(guid.entityId.value, guid.entityId.value + 4, data.begin() + 12);
  gid.data(data);
  return gid;
}

RosGraph::RosGraph(Participant& participant, std::string node_namespace, std::string node_name)
    : participant_(participant),
      node_namespace_(std::move(node_namespace)),
      node_name_(std::move(node_name)),
      topic_(participant, kRosDiscoveryInfoTopic),
      writer_(topic_, kRosDiscoveryInfoQos) {}

bool RosGraph::Publish() {
  const DomainEvents::Endpoints endpoints = participant_.events().endpoints();
  rmw_dds_common::msg::NodeEntitiesInfo node;
  node.node_namespace(node_namespace_);
  node.node_name(node_name_);
  for (const auto& guid : endpoints.readers) {
    node.reader_gid_seq().push_back(GidOf(guid));
  }
  for (const auto& guid : endpoints.writers) {
    if (guid != writer_.guid()) {  // The graph's own endpoint belongs to no node.
      node.writer_gid_seq().push_back(GidOf(guid));
    }
  }
  rmw_dds_common::msg::ParticipantEntitiesInfo info;
  info.gid(GidOf(participant_.get().guid()));
  info.node_entities_info_seq().push_back(std::move(node));
  return writer_.Write(info);
}

}  // namespace deformd::service
