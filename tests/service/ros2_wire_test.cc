// ROS 2 wire compatibility of the generated types: the registered type names are the ones
// rmw_fastrtps uses, and an Octomap message serialises to exactly the CDR bytes a ROS 2 Humble
// node puts on the wire (written out by hand below), and those bytes read back to the message.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "builtin_interfaces/msg/DurationPubSubTypes.h"
#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/msg/TrajectoryChunkPubSubTypes.h"
#include "deformd/msg/TrajectorySamplePubSubTypes.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "geometry_msgs/msg/PointPubSubTypes.h"
#include "geometry_msgs/msg/PosePubSubTypes.h"
#include "geometry_msgs/msg/QuaternionPubSubTypes.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"
#include "roundtrip_messages.h"
#include "std_msgs/msg/HeaderPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPointPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace deformd::testing {
namespace {

template <typename PubSubType>
std::string RegisteredName() {
  PubSubType type;
  return type.getName();
}

TEST(Ros2Wire, RegisteredTypeNamesAreTheRos2Ones) {
  EXPECT_EQ(RegisteredName<builtin_interfaces::msg::TimePubSubType>(),
            "builtin_interfaces::msg::dds_::Time_");
  EXPECT_EQ(RegisteredName<builtin_interfaces::msg::DurationPubSubType>(),
            "builtin_interfaces::msg::dds_::Duration_");
  EXPECT_EQ(RegisteredName<std_msgs::msg::HeaderPubSubType>(), "std_msgs::msg::dds_::Header_");
  EXPECT_EQ(RegisteredName<geometry_msgs::msg::PointPubSubType>(),
            "geometry_msgs::msg::dds_::Point_");
  EXPECT_EQ(RegisteredName<geometry_msgs::msg::QuaternionPubSubType>(),
            "geometry_msgs::msg::dds_::Quaternion_");
  EXPECT_EQ(RegisteredName<geometry_msgs::msg::PosePubSubType>(),
            "geometry_msgs::msg::dds_::Pose_");
  EXPECT_EQ(RegisteredName<octomap_msgs::msg::OctomapPubSubType>(),
            "octomap_msgs::msg::dds_::Octomap_");
  EXPECT_EQ(RegisteredName<trajectory_msgs::msg::JointTrajectoryPointPubSubType>(),
            "trajectory_msgs::msg::dds_::JointTrajectoryPoint_");
  EXPECT_EQ(RegisteredName<trajectory_msgs::msg::JointTrajectoryPubSubType>(),
            "trajectory_msgs::msg::dds_::JointTrajectory_");
  EXPECT_EQ(RegisteredName<deformd::srv::Plan_RequestPubSubType>(),
            "deformd::srv::dds_::Plan_Request_");
  EXPECT_EQ(RegisteredName<deformd::srv::Plan_ResponsePubSubType>(),
            "deformd::srv::dds_::Plan_Response_");
  EXPECT_EQ(RegisteredName<deformd::msg::TrajectorySamplePubSubType>(),
            "deformd::msg::dds_::TrajectorySample_");
  EXPECT_EQ(RegisteredName<deformd::msg::TrajectoryChunkPubSubType>(),
            "deformd::msg::dds_::TrajectoryChunk_");
  EXPECT_EQ(RegisteredName<deformd::msg::ServiceStatusPubSubType>(),
            "deformd::msg::dds_::ServiceStatus_");
}

octomap_msgs::msg::Octomap SmallOctomap() {
  octomap_msgs::msg::Octomap m;
  m.header().stamp().sec(1);
  m.header().stamp().nanosec(2);
  m.header().frame_id("map");
  m.binary(true);
  m.id("OcTree");
  m.resolution(0.05);
  m.data({-128, 0, 127});
  return m;
}

// octomap_msgs/msg/Octomap as plain little-endian CDR (what rmw_fastrtps sends). Alignment is
// counted from the end of the 4-byte encapsulation header; padding bytes are zero here.
const std::vector<std::uint8_t> kOctomapCdr = {
    0x00, 0x01, 0x00, 0x00,                          // encapsulation: CDR_LE, options 0
    0x01, 0x00, 0x00, 0x00,                          // header.stamp.sec = 1 (int32)
    0x02, 0x00, 0x00, 0x00,                          // header.stamp.nanosec = 2 (uint32)
    0x04, 0x00, 0x00, 0x00, 'm',  'a',  'p',  0x00,  // header.frame_id: length 4 with NUL
    0x01,                                            // binary = true (1 byte)
    0x00, 0x00, 0x00,                                // pad to 4
    0x07, 0x00, 0x00, 0x00,                          // id: length 7 with NUL
    'O',  'c',  'T',  'r',  'e',  'e',  0x00,        //
    0x00,                                            // pad to 8 for the double
    0x9A, 0x99, 0x99, 0x99, 0x99, 0x99, 0xA9, 0x3F,  // resolution = 0.05 (IEEE 754 binary64)
    0x03, 0x00, 0x00, 0x00,                          // data: 3 elements
    0x80, 0x00, 0x7F,                                // data = {-128, 0, 127} (int8)
};

TEST(Ros2Wire, OctomapSerialisesToTheRos2CdrBytes) {
  EXPECT_EQ(Serialize<octomap_msgs::msg::OctomapPubSubType>(SmallOctomap()), kOctomapCdr);
}

TEST(Ros2Wire, Ros2CdrBytesDeserialiseToTheOctomap) {
  octomap_msgs::msg::OctomapPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      static_cast<std::uint32_t>(kOctomapCdr.size()));
  std::memcpy(payload.data, kOctomapCdr.data(), kOctomapCdr.size());
  payload.length = static_cast<std::uint32_t>(kOctomapCdr.size());
  octomap_msgs::msg::Octomap m;
  ASSERT_TRUE(type.deserialize(&payload, &m));
  EXPECT_TRUE(m == SmallOctomap());
}

}  // namespace
}  // namespace deformd::testing
