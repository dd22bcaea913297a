// One of the client processes of the many-clients test: joins the domain through the profile
// FASTRTPS_DEFAULT_PROFILES_FILE names, sends COUNT plan requests one after the other (even ones
// valid, odd ones with a goal out of range that only this request uses), and counts every reply
// whose related sample identity names its own request writer. Prints one line
// "replies R own O matched M" and exits 0 only when each request got exactly one reply, its own
// (for the odd ones, the message names the request's own goal value).
#include <chrono>
#include <cstdint>
#include <exception>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"

namespace {

using namespace deformd::service;  // NOLINT: a small test program.
using Clock = std::chrono::steady_clock;

constexpr std::chrono::seconds kSafety{60};  // Safety net only.

std::string GoalText(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

int Run(std::uint32_t domain, int index, int count) {
  LoadProfiles("");
  Participant participant(domain, "plan client " + std::to_string(index));
  Topic<deformd::srv::Plan_RequestPubSubType> request_topic(participant, kPlanRequestTopic);
  Topic<deformd::srv::Plan_ResponsePubSubType> reply_topic(participant, kPlanReplyTopic);
  Writer<deformd::srv::Plan_RequestPubSubType> writer(request_topic, kServiceQos);
  Reader<deformd::srv::Plan_ResponsePubSubType> reader(reply_topic, kServiceQos, 4096,
                                                       QueueOverflow::kRefuseNew);
  if (!writer.WaitForReaders(1, kSafety) || !reader.WaitForWriters(1, kSafety)) {
    std::cerr << "client " << index << ": no deformd plan service matched\n";
    return 2;
  }
  // The goal value of each odd request: unique over every client and request.
  std::map<std::int64_t, double> odd_goal;  // request sequence number -> goal value
  std::map<std::int64_t, int> replies_per_request;
  int replies = 0, own = 0, matched = 0;
  auto take = [&](const Received<deformd::srv::Plan_Response>& r) {
    ++replies;
    if (r.related_sample_identity.writer_guid() != writer.guid()) return;  // another client's
    ++own;
    const std::int64_t seq = r.related_sample_identity.sequence_number().to64long();
    ++replies_per_request[seq];
    const auto odd = odd_goal.find(seq);
    if (odd == odd_goal.end()) {
      matched += r.data.status() == deformd::srv::NO_MAP ? 1 : 0;
    } else {
      const std::string expect = "goal_constraint[0] (d): " + GoalText(odd->second) + " m";
      matched +=
          r.data.status() == deformd::srv::INVALID_REQUEST && r.data.message().rfind(expect, 0) == 0
              ? 1
              : 0;
    }
  };
  for (int k = 0; k < count; ++k) {
    deformd::srv::Plan_Request request;
    request.object_id("plate");
    request.start_constraint({0.5});
    request.start_pose().position().x(-0.25);
    request.start_pose().position().y(-0.2);
    request.start_pose().position().z(0.1);
    request.start_pose().orientation().w(1.0);
    const double goal = k % 2 == 0 ? 0.5 : 0.6 + 0.01 * index + 0.0001 * k;
    request.goal_constraint({goal});
    request.goal_pose().position().x(-0.25);
    request.goal_pose().position().y(0.2);
    request.goal_pose().position().z(0.1);
    request.goal_pose().orientation().w(1.0);
    request.deadline_s(5.0);
    request.stream_rate_hz(50.0);
    request.velocity_scaling(1.0);
    request.acceleration_scaling(1.0);
    eprosima::fastrtps::rtps::WriteParams params;
    if (!writer.Write(request, params)) {
      std::cerr << "client " << index << ": write refused\n";
      return 3;
    }
    const std::int64_t seq = params.sample_identity().sequence_number().to64long();
    if (k % 2 == 1) odd_goal[seq] = goal;
    // Wait for this request's reply before the next, taking every reply that comes.
    const auto until = Clock::now() + kSafety;
    while (replies_per_request[seq] == 0 && Clock::now() < until) {
      if (auto r = reader.queue().PopFor(std::chrono::milliseconds(100))) take(*r);
    }
  }
  // Late duplicates would arrive now.
  const auto settle = Clock::now() + std::chrono::milliseconds(500);
  while (Clock::now() < settle) {
    if (auto r = reader.queue().PopFor(std::chrono::milliseconds(50))) take(*r);
  }
  bool each_once = static_cast<int>(replies_per_request.size()) == count;
  for (const auto& [seq, n] : replies_per_request) each_once = each_once && n == 1;
  std::cout << "replies " << replies << " own " << own << " matched " << matched << std::endl;
  return each_once && own == count && matched == count ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: plan_client DOMAIN_ID CLIENT_INDEX COUNT\n";
    return 1;
  }
  try {
    return Run(static_cast<std::uint32_t>(std::stoul(argv[1])), std::stoi(argv[2]),
               std::stoi(argv[3]));
  } catch (const std::exception& e) {
    std::cerr << "plan_client: error: " << e.what() << "\n";
    return 1;
  }
}
