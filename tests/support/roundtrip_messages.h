// The messages the two processes of the round-trip test agree on: both build them from the same
// deterministic recipe, so the receiver can compare what arrived with what was sent, byte for byte.
#pragma once

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "deformd/srv/Plan.h"
#include "octomap_msgs/msg/Octomap.h"

namespace deformd::testing {

/// The topic of the small message (TRANSIENT_LOCAL, so it does not race discovery).
inline constexpr const char* kSmallTopic = "rt/deformd_test/small_message";
/// Size of the large OctoMap's data: 1.5 MiB and an odd tail, so fragments do not line up.
inline constexpr std::size_t kLargeOctomapBytes = 3 * 512 * 1024 + 7;

/// An OctoMap message whose `data` is `bytes` long and covers every byte value (xorshift).
inline octomap_msgs::msg::Octomap MakeLargeOctomap(std::size_t bytes) {
  octomap_msgs::msg::Octomap map;
  map.header().stamp().sec(1700000000);
  map.header().stamp().nanosec(123456789);
  map.header().frame_id("map");
  map.binary(true);
  map.id("OcTree");
  map.resolution(0.05);
  std::vector<std::int8_t> data(bytes);
  std::uint32_t x = 2463534242u;
  for (std::int8_t& b : data) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    b = static_cast<std::int8_t>(x & 0xFF);
  }
  map.data(std::move(data));
  return map;
}

/// A small plan request touching strings, sequences, nested poses and integers.
inline deformd::srv::Plan_Request MakeSmallMessage() {
  deformd::srv::Plan_Request r;
  r.object_id("plate-u-hole");
  r.start_from_last_trajectory(false);
  r.start_constraint({0.25, -0.125, 1.5});
  r.start_pose().position().x(0.5);
  r.start_pose().position().y(-0.25);
  r.start_pose().position().z(1.0);
  r.start_pose().orientation().w(1.0);
  r.goal_constraint({0.2, 0.0, -0.75});
  r.goal_pose().position().x(1.5);
  r.goal_pose().orientation().z(0.7071067811865476);
  r.goal_pose().orientation().w(0.7071067811865476);
  r.deadline_s(0.5);
  r.stream_rate_hz(500.0);
  r.velocity_scaling(0.8);
  r.acceleration_scaling(0.6);
  r.seed(42);
  return r;
}

/// The CDR bytes (encapsulation header included) that `PubSubType` writes for `data`.
template <typename PubSubType>
std::vector<std::uint8_t> Serialize(const typename PubSubType::type& data) {
  PubSubType type;
  const std::uint32_t size =
      type.getSerializedSizeProvider(const_cast<typename PubSubType::type*>(&data))();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  std::memset(payload.data, 0, size);  // Alignment padding is skipped, not written: make it 0.
  if (!type.serialize(const_cast<typename PubSubType::type*>(&data), &payload)) {
    throw std::runtime_error("serialisation failed");
  }
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

}  // namespace deformd::testing
