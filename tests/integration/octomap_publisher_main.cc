// The publishing half of the OctoMap round-trip test, run as its own process by the test: joins
// the domain through the profile FASTRTPS_DEFAULT_PROFILES_FILE names, publishes one large OctoMap
// on rt/octomap_binary and one small message, and exits 0 once the reader acknowledged both.
#include <chrono>
#include <cstdint>
#include <exception>
#include <iostream>
#include <string>

#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"
#include "roundtrip_messages.h"

namespace {

using deformd::service::EndpointQos;
using deformd::service::Participant;
using deformd::service::Topic;
using deformd::service::Writer;
using std::chrono::seconds;

// Safety nets only; on a healthy machine each takes well under a second.
constexpr seconds kMatchTimeout{30};
constexpr seconds kAckTimeout{60};

int Run(std::uint32_t domain_id, std::size_t bytes) {
  deformd::service::LoadProfiles("");
  Participant participant(domain_id, "octomap round-trip publisher");
  Topic<octomap_msgs::msg::OctomapPubSubType> map_topic(participant,
                                                        deformd::service::kOctomapTopic);
  Topic<deformd::srv::Plan_RequestPubSubType> small_topic(participant,
                                                          deformd::testing::kSmallTopic);
  Writer<octomap_msgs::msg::OctomapPubSubType> map_writer(map_topic, deformd::service::kOctomapQos);
  Writer<deformd::srv::Plan_RequestPubSubType> small_writer(small_topic,
                                                            EndpointQos{true, true, 1, false});
  if (!map_writer.WaitForReaders(1, kMatchTimeout) ||
      !small_writer.WaitForReaders(1, kMatchTimeout)) {
    std::cerr << "publisher: no reader matched\n";
    return 2;
  }
  if (!map_writer.Write(deformd::testing::MakeLargeOctomap(bytes)) ||
      !small_writer.Write(deformd::testing::MakeSmallMessage())) {
    std::cerr << "publisher: write refused\n";
    return 3;
  }
  if (!map_writer.WaitForAcknowledgments(kAckTimeout) ||
      !small_writer.WaitForAcknowledgments(kAckTimeout)) {
    std::cerr << "publisher: reader did not acknowledge\n";
    return 4;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: octomap_publisher DOMAIN_ID OCTOMAP_DATA_BYTES\n";
    return 1;
  }
  try {
    return Run(static_cast<std::uint32_t>(std::stoul(argv[1])), std::stoul(argv[2]));
  } catch (const std::exception& e) {
    std::cerr << "publisher: error: " << e.what() << "\n";
    return 1;
  }
}
