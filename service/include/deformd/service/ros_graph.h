// deformd in the ROS graph: what rmw implementations publish so that `ros2 node list` and
// `ros2 node info` show a node. One rmw_dds_common ParticipantEntitiesInfo on ros_discovery_info
// (RELIABLE, TRANSIENT_LOCAL, keep last 1) names deformd's node and lists the GIDs (GUIDs padded
// to 24 bytes, ROS 2 Humble) of the participant and of its readers and writers.
#pragma once

#include <string>

#include "deformd/service/dds_entities.h"
#include "rmw_dds_common/msg/ParticipantEntitiesInfoPubSubTypes.h"

namespace deformd::service {

/// ros_discovery_info, as rmw_fastrtps_cpp and rmw_cyclonedds_cpp name it (no "rt/" prefix).
inline constexpr const char* kRosDiscoveryInfoTopic = "ros_discovery_info";

/// The GID of a DDS entity: its GUID, then zeros to 24 bytes.
rmw_dds_common::msg::Gid GidOf(const eprosima::fastrtps::rtps::GUID_t& guid);

class RosGraph {
 public:
  /// Creates the ros_discovery_info writer on `participant`, which must outlive this.
  /// @throws std::runtime_error when Fast DDS refuses.
  RosGraph(Participant& participant, std::string node_namespace, std::string node_name);

  /// Publishes the node with every reader and writer the participant has now, but this one.
  /// @return false when Fast DDS refuses the write.
  bool Publish();

 private:
  Participant& participant_;
  const std::string node_namespace_;
  const std::string node_name_;
  Topic<rmw_dds_common::msg::ParticipantEntitiesInfoPubSubType> topic_;
  Writer<rmw_dds_common::msg::ParticipantEntitiesInfoPubSubType> writer_;
};

}  // namespace deformd::service
