// The plan service within one process, server and clients on separate participants (ctest runs it
// once per profile): each request gets exactly one reply, its own; refusals name the field; with no
// planner connected a valid request is INTERNAL "planning is not available"; and with the worker
// busy and the queue full, the next request is answered BUSY at once; a request whose deadline
// passes while it waits for the busy worker is answered DEADLINE then, unplanned; and a client
// whose reply reader deformd discovers only after its request still gets the reply.
#include "deformd/service/plan_service.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "deformd/service/client.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/log.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::service {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr milliseconds kSafety{30000};  // Safety net only.

ServiceConfig Config(int workers, int queue) {
  return ParseServiceConfig(
      "dds: {domain_id: 21, profile: ../fastdds/udp_loopback.xml}\n"
      "objects:\n"
      "  - {id: plate, object_file: ../objects/paper-steel-plate.yaml, library: /tmp/p.dlib}\n"
      "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
      "workers: " +
          std::to_string(workers) + "\n" + "limits: {request_queue: " + std::to_string(queue) +
          "}\n",
      DEFORMD_SOURCE_DIR "/deploy/config");
}

deformd::srv::Plan_Request Request(double goal_d, double deadline_s = 1.0) {
  deformd::srv::Plan_Request r;
  r.object_id("plate");
  r.start_constraint({0.5});
  r.start_pose().position().z(0.5);
  r.start_pose().orientation().w(1.0);
  r.goal_constraint({goal_d});
  r.goal_pose().position().z(0.5);
  r.goal_pose().orientation().w(1.0);
  r.deadline_s(deadline_s);
  r.stream_rate_hz(100.0);
  r.velocity_scaling(1.0);
  r.acceleration_scaling(1.0);
  return r;
}

// A stand-in planner that holds the worker of its first call until Release(); every call then
// answers NO_PATH naming the goal it was asked for.
struct HeldPlanner {
  std::promise<void> entered;
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> calls{0};

  PlanFunction Function() {
    return [this](const ValidatedPlanRequest& v, const PlanContext&) {
      if (calls++ == 0) entered.set_value();
      gate.wait();
      PlanOutcome o;
      o.status = deformd::srv::NO_PATH;
      o.message = "goal d = " + std::to_string(v.goal_constraint[0]);
      return o;
    };
  }
  bool WaitUntilHeld() {
    return entered.get_future().wait_for(kSafety) == std::future_status::ready;
  }
  void Release() { release.set_value(); }
};

class PlanServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { LoadProfiles(""); }
  std::uint32_t domain() const {
    return testing::DomainForProfile(testing::kPlanServiceUdp, testing::kPlanServiceShm);
  }
};

TEST_F(PlanServiceTest, WithoutAPlannerValidRequestsAreInternalAndBadOnesNameTheField) {
  const ServiceConfig config = Config(2, 4);
  Participant server(domain(), "plan service");
  PlanService service(server, config, PlanFunction{});
  Client client("", domain());
  ASSERT_TRUE(client.WaitForService(kSafety));

  auto reply = client.Plan(Request(0.4), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::INTERNAL);
  EXPECT_EQ(reply->message(), kPlanningNotAvailable);

  auto bad = Request(0.9);
  reply = client.Plan(bad, kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(reply->invalid_field(), "goal_constraint[0]");
  EXPECT_EQ(reply->message(), "goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m");

  bad = Request(0.4);
  bad.object_id("spoon");
  reply = client.Plan(bad, kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::UNKNOWN_OBJECT);

  // The counter moves just after the reply is written, so the client may be a little ahead.
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (service.figures().replies_sent < 3 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  EXPECT_EQ(service.figures().requests_received, 3u);
  EXPECT_EQ(service.figures().replies_sent, 3u);
}

TEST_F(PlanServiceTest, ReplyWaitsUntilTheRequestersReplyReaderIsDiscovered) {
  // Discovery is not symmetric: deformd may know a client's request writer before its reply
  // reader. Here the client makes its reply reader only after the request is sent; a reply
  // written at once (VOLATILE) would reach nobody and the client would wait for ever.
  const ServiceConfig config = Config(1, 4);
  Participant server(domain(), "plan service");
  PlanService service(server, config, PlanFunction{});
  Participant client(domain(), "late reader client");
  Topic<deformd::srv::Plan_RequestPubSubType> request_topic(client, kPlanRequestTopic);
  Topic<deformd::srv::Plan_ResponsePubSubType> reply_topic(client, kPlanReplyTopic);
  Writer<deformd::srv::Plan_RequestPubSubType> writer(request_topic, kServiceQos);
  ASSERT_TRUE(writer.WaitForReaders(1, kSafety));
  eprosima::fastrtps::rtps::WriteParams params;
  ASSERT_TRUE(writer.Write(Request(0.9), params));  // refused at once: goal out of range
  std::this_thread::sleep_for(milliseconds(300));
  Reader<deformd::srv::Plan_ResponsePubSubType> reader(reply_topic, kServiceQos, 16,
                                                       QueueOverflow::kRefuseNew);
  const auto reply = reader.queue().PopFor(kSafety);
  ASSERT_TRUE(reply.has_value()) << "the reply went out before deformd knew the reader";
  EXPECT_EQ(reply->related_sample_identity, params.sample_identity());
  EXPECT_EQ(reply->data.status(), deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(reply->data.invalid_field(), "goal_constraint[0]");
}

// Sends one request from a participant that has no reply reader and waits until its reply is
// held for that reader.
void SendFromAMuteClient(const PlanService& service, std::uint32_t domain, Participant& mute) {
  Topic<deformd::srv::Plan_RequestPubSubType> request_topic(mute, kPlanRequestTopic);
  Writer<deformd::srv::Plan_RequestPubSubType> writer(request_topic, kServiceQos);
  ASSERT_TRUE(writer.WaitForReaders(1, kSafety));
  eprosima::fastrtps::rtps::WriteParams params;
  ASSERT_TRUE(writer.Write(Request(0.9), params));  // refused at once: goal out of range
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (service.figures().replies_waiting_for_reader < 1 &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  ASSERT_EQ(service.figures().replies_waiting_for_reader, 1u) << "domain " << domain;
}

TEST_F(PlanServiceTest, ARequesterWithoutAReplyReaderHoldsUpNobodyElse) {
  // A client that only writes requests (no reply reader, e.g. a misconfigured node) must not stall
  // the dispatcher: its reply waits on the late-reply thread while other clients get theirs. The
  // wait is set far above the safety net's share, so "still waiting" cannot be a timing accident.
  const ServiceConfig config = Config(1, 4);
  Participant server(domain(), "plan service");
  PlanService service(server, config, PlanFunction{}, std::chrono::minutes(5));
  Participant mute(domain(), "client without a reply reader");
  SendFromAMuteClient(service, domain(), mute);

  Client client("", domain());
  ASSERT_TRUE(client.WaitForService(kSafety));
  const auto reply = client.Plan(Request(0.9), kSafety);
  ASSERT_TRUE(reply.has_value()) << "the other client's reply was held up";
  EXPECT_EQ(reply->status(), deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(reply->invalid_field(), "goal_constraint[0]");
  const PlanServiceFigures figures = service.figures();
  EXPECT_EQ(figures.requests_received, 2u);
  EXPECT_EQ(figures.replies_waiting_for_reader, 1u) << "the mute client's reply went out already";
  // Closing the service writes the waiting reply at once instead of waiting out the 5 minutes.
}

TEST_F(PlanServiceTest, AReplyWrittenAtCloseSaysTheServiceWasClosingNotThatTheWaitRanOut) {
  const ServiceConfig config = Config(1, 4);
  Participant server(domain(), "plan service");
  std::optional<PlanService> service;
  service.emplace(server, config, PlanFunction{}, std::chrono::minutes(5));
  Participant mute(domain(), "client without a reply reader");
  SendFromAMuteClient(*service, domain(), mute);
  SetUpLog();  // deformd's log: stdout, a line at a time
  ::testing::internal::CaptureStdout();
  service.reset();  // writes the waiting reply at once
  const std::string log = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(log.find("has no reply reader on " + std::string(kPlanReplyTopic) +
                     " and the service is closing; its reply goes to whoever listens"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("after 300000 ms"), std::string::npos) << log;
}

TEST_F(PlanServiceTest, AReplyWhoseWaitRanOutSaysHowLongItWaited) {
  const ServiceConfig config = Config(1, 4);
  Participant server(domain(), "plan service");
  PlanService service(server, config, PlanFunction{}, milliseconds(50));
  Participant mute(domain(), "client without a reply reader");
  SetUpLog();  // deformd's log: stdout, a line at a time
  ::testing::internal::CaptureStdout();
  SendFromAMuteClient(service, domain(), mute);
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (service.figures().replies_sent < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  const std::string log = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(service.figures().replies_sent, 1u);
  EXPECT_EQ(service.figures().replies_waiting_for_reader, 0u);
  EXPECT_NE(log.find("has no reply reader on " + std::string(kPlanReplyTopic) +
                     " after 50 ms; its reply goes to whoever listens"),
            std::string::npos)
      << log;
}

TEST(PlanServiceConstruction, RefusesANegativeReplyReaderWait) {
  LoadProfiles("");
  const ServiceConfig config = Config(1, 4);
  Participant server(testing::DomainForProfile(testing::kPlanServiceUdp, testing::kPlanServiceShm),
                     "plan service");
  try {
    PlanService service(server, config, PlanFunction{}, milliseconds(-1));
    FAIL() << "a negative wait was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "the wait for a requester's reply reader must not be negative, got -1 ms");
  }
}

TEST_F(PlanServiceTest, FullQueueAnswersBusyAndEveryRequestGetsItsOwnReply) {
  const ServiceConfig config = Config(1, 1);
  HeldPlanner held;
  Participant server(domain(), "plan service");
  PlanService service(server, config, held.Function());

  Client a("", domain());
  Client b("", domain());
  Client c("", domain());
  ASSERT_TRUE(a.WaitForService(kSafety) && b.WaitForService(kSafety) && c.WaitForService(kSafety));

  std::optional<deformd::srv::Plan_Response> reply_a;
  std::optional<deformd::srv::Plan_Response> reply_b;
  std::thread ta([&] { reply_a = a.Plan(Request(0.36), kSafety); });
  ASSERT_TRUE(held.WaitUntilHeld());
  // b's deadline outlasts the test's wait for c's reply: b is to be planned once a is done.
  std::thread tb([&] { reply_b = b.Plan(Request(0.37, 30.0), kSafety); });
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (service.figures().queue_depth < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  ASSERT_EQ(service.figures().queue_depth, 1u);  // b waits in the queue of one.

  auto reply_c = c.Plan(Request(0.38), kSafety);
  ASSERT_TRUE(reply_c.has_value());
  EXPECT_EQ(reply_c->status(), deformd::srv::BUSY);
  EXPECT_EQ(reply_c->message(), "deformd is busy: 1 requests are already waiting; try again later");

  held.Release();
  ta.join();
  tb.join();
  ASSERT_TRUE(reply_a.has_value());
  ASSERT_TRUE(reply_b.has_value());
  EXPECT_EQ(reply_a->message(), "goal d = 0.360000");
  EXPECT_EQ(reply_b->message(), "goal d = 0.370000");
  EXPECT_EQ(held.calls.load(), 2);
}

TEST_F(PlanServiceTest, ARequestWhoseDeadlinePassesInTheQueueIsAnsweredThenUnplanned) {
  const ServiceConfig config = Config(1, 4);
  HeldPlanner held;
  Participant server(domain(), "plan service");
  PlanService service(server, config, held.Function());
  Client a("", domain());
  Client b("", domain());
  ASSERT_TRUE(a.WaitForService(kSafety) && b.WaitForService(kSafety));

  std::optional<deformd::srv::Plan_Response> reply_a;
  std::thread ta([&] { reply_a = a.Plan(Request(0.36, 30.0), kSafety); });
  ASSERT_TRUE(held.WaitUntilHeld());

  // The only worker stays held until b's reply is in: b is answered at its deadline, in the
  // queue, and not when the worker frees.
  auto reply_b = b.Plan(Request(0.37, 0.2), kSafety);
  held.Release();
  ta.join();
  ASSERT_TRUE(reply_b.has_value());
  EXPECT_EQ(reply_b->status(), deformd::srv::DEADLINE);
  EXPECT_NE(reply_b->message().find("waited in the queue all along"), std::string::npos)
      << reply_b->message();
  ASSERT_TRUE(reply_a.has_value());
  EXPECT_EQ(reply_a->message(), "goal d = 0.360000");
  EXPECT_EQ(held.calls.load(), 1);  // b was never planned.
}

}  // namespace
}  // namespace deformd::service
