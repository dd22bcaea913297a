// Two deformd instances on one domain, liveliness and the stop, each deformd its own process: a
// second deformd serving the same object refuses to start and names the first; a primary and a
// standby answer each request once (the primary), and when the primary is killed mid-stream the
// standby answers the next request; a killed deformd is reported lost by the client library and
// by deformctl watch (by their readers' liveliness events); at SIGTERM queued requests are
// refused as "stopping" instead of planned.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"
#include "deformd/perception/scene.h"
#include "deformd/service/client.h"
#include "deformd/service/plan_service.h"
#include "deformd_under_test.h"
#include "domain_ids.h"

namespace deformd::testing {
namespace {

using std::chrono::milliseconds;

class HighAvailability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    service::LoadProfiles("");
    ASSERT_EQ(OfflineReference().value("status", ""), "solved") << OfflineReference().dump();
  }
};

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Polls the file at `path` until it holds `part` (safety net only). @return whether it did.
bool WaitForText(const std::string& path, const std::string& part) {
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (std::chrono::steady_clock::now() < until) {
    if (Contains(ReadFile(path), part)) return true;
    std::this_thread::sleep_for(milliseconds(50));
  }
  return false;
}

// The first heartbeat of a deformd serving with a map, standby or not.
bool WaitForServing(service::Client& client, bool standby) {
  const auto s = WaitForStatusWhere(client, [standby](const deformd::msg::ServiceStatus& s) {
    return s.has_map() && Contains(s.state(), "standby") == standby;
  });
  return s && s->has_map() && Contains(s->state(), "standby") == standby;
}

TEST_F(HighAvailability, ASecondDeformdServingTheSameObjectRefusesToStartNamingTheFirst) {
  const std::uint32_t domain = kSecondInstance;
  // The configured ha.peer_wait_s for both, not the tests' brief one: what is tested is what
  // the second hears of the first in that time.
  DeformdUnderTest first(domain, "first", 2, "", "", "", kHaAsConfigured);
  service::Client client("", domain);
  ASSERT_TRUE(WaitForStatusWhere(client, [](const auto&) { return true; }).has_value());
  const std::string guid = first.Participant();
  ASSERT_FALSE(guid.empty()) << first.Log();

  DeformdUnderTest second(domain, "second", 2, "", "", "", kHaAsConfigured);
  EXPECT_EQ(second.Wait(kSafety), std::optional<int>(1));
  const std::string log = second.Log();
  EXPECT_TRUE(Contains(log, "another deformd (participant GUID " + guid)) << log;
  EXPECT_TRUE(Contains(log, "already serves 'plate'")) << log;
  EXPECT_TRUE(Contains(log, "ha: {role: standby}")) << log;

  // A standby does not stand beside a deformd without ha either: its clients read SHARED.
  DeformdUnderTest standby(domain, "lone_standby", 2, "", "", "", "ha: {role: standby}\n");
  EXPECT_EQ(standby.Wait(kSafety), std::optional<int>(1));
  EXPECT_TRUE(Contains(standby.Log(), "participant GUID " + guid + ", without ha"))
      << standby.Log();
  EXPECT_TRUE(first.Running());
  EXPECT_EQ(first.Stop(), std::optional<int>(0));
}

TEST_F(HighAvailability, TheStandbyAnswersOnceThePrimaryIsKilledMidStream) {
  const std::uint32_t domain = kStandbyTakesOver;
  DeformdUnderTest primary(domain, "primary", 2, "", "", "", "ha: {role: primary}\n");
  service::Client client("", domain, service::ClientQos{true, 1.0});
  ASSERT_TRUE(WaitForStatusWhere(client, [](const auto&) { return true; }).has_value());
  DeformdUnderTest standby(domain, "standby", 2, "", "", "", "ha: {role: standby}\n");
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 2, kSafety));
  ASSERT_TRUE(WaitForServing(client, false));
  ASSERT_TRUE(WaitForServing(client, true)) << standby.Log();
  const std::string primary_guid = primary.Participant();
  const std::string standby_guid = standby.Participant();
  ASSERT_FALSE(primary_guid.empty()) << primary.Log();
  ASSERT_FALSE(standby_guid.empty()) << standby.Log();
  EXPECT_TRUE(Contains(standby.Log(), "serving beside it as standby")) << standby.Log();
  client.SubscribeTrajectory();
  ASSERT_TRUE(client.WaitForTrajectoryWriters(2, kSafety));

  // Both plan; the client takes the primary's reply, and its stream.
  const auto first = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->status(), deformd::srv::SOLVED) << first->message();
  EXPECT_EQ(client.last_replier(), primary_guid);
  ASSERT_TRUE(client.NextTrajectoryChunk(kSafety).has_value());
  // The standby wrote no reply of its own while the primary lived: it held or dropped its own.
  EXPECT_FALSE(Contains(standby.Log(), "the primary is lost")) << standby.Log();

  // Mid-stream, the primary dies; the next request is answered, by the standby.
  EXPECT_EQ(primary.Kill(), std::optional<int>(-SIGKILL));
  const auto second = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(second.has_value()) << standby.Log();
  EXPECT_EQ(second->status(), deformd::srv::SOLVED) << second->message();
  EXPECT_EQ(client.last_replier(), standby_guid);
  EXPECT_EQ(standby.Stop(), std::optional<int>(0));
}

TEST_F(HighAvailability, AKilledDeformdIsReportedLostByTheClientAndByWatch) {
  const std::uint32_t domain = kLivelinessLost;
  const std::string watch_out = Temp("liveliness_watch_" + std::to_string(domain) + ".out");
  ChildProcess watch(
      {DEFORMCTL_BIN, "watch", "--domain", std::to_string(domain), "--seconds", "600"}, watch_out);
  service::Client client("", domain);
  ChildProcess deformd(
      {DEFORMD_BIN, "serve", "--domain", std::to_string(domain), "--status-period", "0.1"},
      Temp("liveliness_deformd_" + std::to_string(domain) + ".out"));
  ASSERT_TRUE(client.WaitForStatus(kSafety).has_value());
  ASSERT_TRUE(WaitForText(watch_out, "deformd heard")) << ReadFile(watch_out);
  EXPECT_EQ(client.services_lost(), 0u);

  deformd.Signal(SIGKILL);
  EXPECT_EQ(deformd.Wait(kSafety), std::optional<int>(-SIGKILL));
  ASSERT_TRUE(client.WaitForServiceLost(0, kSafety));
  EXPECT_FALSE(client.last_service_lost().empty());
  ASSERT_TRUE(WaitForText(watch_out, "deformd lost: " + client.last_service_lost()))
      << ReadFile(watch_out);
  watch.Signal(SIGTERM);
  EXPECT_EQ(watch.Wait(kSafety), std::optional<int>(0));
}

TEST_F(HighAvailability, AtSigtermQueuedRequestsAreRefusedAndTheRunningPlanIsCancelled) {
  const std::uint32_t domain = kStopRefusesQueued;
  // Budgets the deadline outlasts: a plan with no path grows the roadmap until its deadline.
  DeformdUnderTest deformd(domain, "stop", 1, "", "",
                           "    budget: {max_collision_checks: 1000000000, max_new_nodes: "
                           "1000000000, max_new_edges: 1000000000}\n");
  service::Client client("", domain);
  // The U-shaped hole closed: no path from one room to the other.
  perception::Scene closed;
  perception::BoxObstacle box;
  box.size = Eigen::Vector3d(0.7, 0.02, 0.2);
  box.X_WB = planner::Pose::Identity();
  box.X_WB.translation() = Eigen::Vector3d(0.0, 0.0, 0.1);
  closed.boxes.push_back(box);
  ASSERT_TRUE(client.PublishMap(ScenarioMap(closed), 1, kSafety));
  ASSERT_TRUE(WaitForServing(client, false));

  // Four clients ask of one worker: one plans until its deadline, three wait in the queue.
  constexpr int kClients = 4;
  constexpr double kDeadline = 60.0;
  std::vector<std::optional<deformd::srv::Plan_Response>> replies(kClients);
  std::vector<std::thread> askers;
  for (int i = 0; i < kClients; ++i) {
    askers.emplace_back([&replies, i, domain] {
      service::Client asker("", domain);
      if (asker.WaitForService(kSafety)) {
        replies[i] = asker.Plan(ScenarioRequest(kDeadline), kSafety);
      }
    });
  }
  const auto queued = WaitForStatusWhere(client, [](const deformd::msg::ServiceStatus& s) {
    return s.requests_received() == kClients && s.queue_depth() == kClients - 1;
  });
  ASSERT_TRUE(queued.has_value());
  ASSERT_EQ(queued->requests_received(), static_cast<std::uint64_t>(kClients));
  ASSERT_EQ(queued->queue_depth(), static_cast<std::uint32_t>(kClients - 1));
  const auto stopped_at = std::chrono::steady_clock::now();
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
  // The stop does not plan what waits: it ends long before the waiting requests' deadlines.
  EXPECT_LT(std::chrono::steady_clock::now() - stopped_at,
            std::chrono::duration<double>(kDeadline));
  for (std::thread& t : askers) t.join();

  // Every request is answered, the running one and the queued ones alike: BUSY, stopping.
  for (int i = 0; i < kClients; ++i) {
    ASSERT_TRUE(replies[i].has_value()) << "client " << i << "\n" << deformd.Log();
    EXPECT_EQ(replies[i]->status(), deformd::srv::BUSY) << replies[i]->message();
    EXPECT_EQ(replies[i]->message(), service::kStoppingMessage);
  }
}

}  // namespace
}  // namespace deformd::testing
