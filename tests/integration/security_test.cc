// deformd under DDS Security, as its own process, each test on its own domain with a keystore that
// deploy/keystore.sh makes at test time: an authenticated client plans; a participant without a
// certificate can neither publish a map deformd takes nor forge a reply a client takes; a client
// whose permissions let it ask for plans but not publish maps has its map ignored by deformd.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"

namespace deformd::testing {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

const std::string kKeystoreScript = DEFORMD_SOURCE_DIR "/deploy/keystore.sh";

void Run(const std::vector<std::string>& argv) {
  const std::string out = Temp("security_keystore_" + std::to_string(getpid()) + ".out");
  ChildProcess p(argv, out, out + ".err");
  ASSERT_EQ(p.Wait(kSafety), std::optional<int>(0)) << ReadFile(out) << ReadFile(out + ".err");
}

// The keystore of this test program: a CA, the governance, and the enclaves /deformd (role
// deformd), /cell (cell: maps and plans), /client (client: plans, no maps), and /rogue: /client's
// certificate, key and permissions with a governance of its own that leaves writers of
// rt/octomap_binary unchecked, so its own participant makes the map writer its permissions deny (as
// a peer whose DDS does not enforce its own permissions would) and only deformd's check is left.
const std::string& Keystore() {
  static const std::string keystore = [] {
    const std::string ks = Temp("security_keystore_" + std::to_string(getpid()));
    fs::remove_all(ks);
    Run({"/bin/bash", kKeystoreScript, "create", ks});
    Run({"/bin/bash", kKeystoreScript, "enclave", ks, "/deformd", "deformd"});
    Run({"/bin/bash", kKeystoreScript, "enclave", ks, "/cell", "cell"});
    Run({"/bin/bash", kKeystoreScript, "enclave", ks, "/client", "client"});

    const fs::path client = fs::path(ks) / "enclaves" / "client";
    const fs::path rogue = fs::path(ks) / "enclaves" / "rogue";
    fs::create_directories(rogue);
    for (const char* f : {"identity_ca.cert.pem", "permissions_ca.cert.pem", "cert.pem", "key.pem",
                          "permissions.p7s"}) {
      fs::copy_file(client / f, rogue / f);
    }
    std::string governance = ReadFile(ks + "/enclaves/governance.xml");
    const std::string rule = "<topic_expression>rt/octomap_binary</topic_expression>";
    const std::string check = "<enable_write_access_control>true";
    const std::size_t at = governance.find(check, governance.find(rule));
    EXPECT_NE(governance.find(rule), std::string::npos) << governance;
    EXPECT_NE(at, std::string::npos) << governance;
    if (at != std::string::npos) {
      governance.replace(at, check.size(), "<enable_write_access_control>false");
    }
    std::ofstream(rogue / "governance.xml") << governance;
    Run({"/usr/bin/openssl", "smime", "-sign", "-text", "-in", (rogue / "governance.xml").string(),
         "-out", (rogue / "governance.p7s").string(), "-signer",
         ks + "/public/permissions_ca.cert.pem", "-inkey", ks + "/private/permissions_ca.key.pem"});
    return ks;
  }();
  return keystore;
}

service::SecurityOptions Enclave(const std::string& enclave) {
  service::SecurityOptions s;
  s.keystore = Keystore();
  s.enclave = enclave;
  return s;
}

// deformd's configuration for its /deformd enclave.
std::string SecuritySection() {
  return "security: {keystore: " + Keystore() + ", enclave: /deformd}\n";
}

// plate-u-hole's map with a box around the start placement: a start in collision, never SOLVED.
octomap_msgs::msg::Octomap MapBlockingTheStart() {
  perception::Scene extra;
  perception::BoxObstacle box;
  box.size = Eigen::Vector3d(0.3, 0.3, 0.2);
  box.X_WB.translation() = Eigen::Vector3d(-0.25, -0.2, 0.1);
  extra.boxes.push_back(box);
  return ScenarioMap(extra);
}

// Waits (safety net only) until deformd's output holds `text`.
bool WaitForLogText(const DeformdUnderTest& deformd, const std::string& text) {
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (std::chrono::steady_clock::now() < until) {
    if (deformd.Log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(milliseconds(50));
  }
  return false;
}

// Publishes plate-u-hole's map from `mapper` and waits until deformd says it is in force.
void PublishScenarioMap(service::Client& mapper) {
  ASSERT_TRUE(mapper.WaitForService(kSafety));
  ASSERT_TRUE(mapper.PublishMap(ScenarioMap(), 1, kSafety));
  const auto status =
      WaitForStatusWhere(mapper, [](const auto& s) { return s.map_version() == 1; });
  ASSERT_TRUE(status.has_value());
  ASSERT_EQ(status->map_version(), 1u);
}

class DeformdSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    service::LoadProfiles("");
    ASSERT_EQ(OfflineReference().value("status", ""), "solved") << OfflineReference().dump();
    ASSERT_FALSE(Keystore().empty());
  }
};

TEST_F(DeformdSecurity, AuthenticatedClientPlans) {
  const std::uint32_t domain = kSecurityAuthenticatedPlan;
  DeformdUnderTest deformd(domain, "security_plan", 2, "", "", "", SecuritySection());
  const std::string d = std::to_string(domain);
  const std::string out = Temp("security_plan_" + d);

  // deformctl publish-map as the cell, deformctl plan and the client library as clients.
  service::Client cell("", domain, Enclave("/cell"));
  ASSERT_TRUE(cell.WaitForService(kSafety));
  ChildProcess publish({DEFORMCTL_BIN, "publish-map", "--domain", d, "--keystore", Keystore(),
                        "--enclave", "/cell", "--scenario", kScenario, "--timeout", "60"},
                       out + ".publish", out + ".publish.err");
  ASSERT_EQ(publish.Wait(kSafety), std::optional<int>(0)) << ReadFile(out + ".publish.err");
  const auto in_force =
      WaitForStatusWhere(cell, [](const auto& s) { return s.map_version() == 1; });
  ASSERT_TRUE(in_force.has_value());
  ASSERT_EQ(in_force->map_version(), 1u);
  const auto reply = cell.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_EQ(reply->map_version(), 1u);
  ChildProcess plan(ScenarioPlanCommand(DEFORMCTL_BIN, domain,
                                        {"--keystore", Keystore(), "--enclave", "/client",
                                         "--deadline", "30", "--timeout", "60", "--json"}),
                    out + ".plan", out + ".plan.err");
  EXPECT_EQ(plan.Wait(kSafety), std::optional<int>(0)) << ReadFile(out + ".plan.err");
  EXPECT_NE(ReadFile(out + ".plan").find("\"status\": \"SOLVED\""), std::string::npos)
      << ReadFile(out + ".plan");

  // deformctl with the same keystore and a client enclave reads the heartbeat; without one it
  // finds no deformd.
  ChildProcess status({DEFORMCTL_BIN, "status", "--domain", d, "--keystore", Keystore(),
                       "--enclave", "/client", "--json"},
                      out);
  EXPECT_EQ(status.Wait(kSafety), std::optional<int>(0)) << ReadFile(out);
  EXPECT_NE(ReadFile(out).find("\"map_version\": 1"), std::string::npos) << ReadFile(out);
  ChildProcess plain({DEFORMCTL_BIN, "status", "--domain", d, "--timeout", "2"}, out + ".plain",
                     out + ".plain.err");
  EXPECT_EQ(plain.Wait(kSafety), std::optional<int>(1));
  EXPECT_NE(ReadFile(out + ".plain.err").find("no deformd heartbeat"), std::string::npos)
      << ReadFile(out + ".plain.err");
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
  EXPECT_NE(deformd.Log().find("DDS Security from enclave /deformd"), std::string::npos)
      << deformd.Log();
}

TEST_F(DeformdSecurity, PeerWithoutCertificateCannotPublishAMapNorForgeAReply) {
  const std::uint32_t domain = kSecurityUnauthenticatedPeer;
  DeformdUnderTest deformd(domain, "security_peer", 2, "", "", "", SecuritySection());
  service::Client cell("", domain, Enclave("/cell"));
  PublishScenarioMap(cell);

  // A plain Fast DDS participant on the domain, with the endpoints a forger needs: a latched map
  // writer (its map blocks the start), a reply writer and a request reader.
  service::Participant plain(domain, "participant without a certificate");
  service::Topic<octomap_msgs::msg::OctomapPubSubType> plain_map_topic(plain,
                                                                       service::kOctomapTopic);
  service::Writer<octomap_msgs::msg::OctomapPubSubType> plain_map(plain_map_topic,
                                                                  service::kOctomapQos);
  ASSERT_TRUE(plain_map.Write(MapBlockingTheStart()));
  service::Topic<deformd::srv::Plan_ResponsePubSubType> plain_reply_topic(plain,
                                                                          service::kPlanReplyTopic);
  service::Writer<deformd::srv::Plan_ResponsePubSubType> forged(plain_reply_topic,
                                                                service::kServiceQos);
  service::Topic<deformd::srv::Plan_RequestPubSubType> plain_request_topic(
      plain, service::kPlanRequestTopic);
  service::Reader<deformd::srv::Plan_RequestPubSubType> sniffer(
      plain_request_topic, service::kServiceQos, 64, service::QueueOverflow::kDropOldest);

  // An authenticated client (enclave /client) on bare entities, so the test knows each request's
  // sample identity and hands it to the forger, as a forger that read it off the wire would have.
  service::Participant secure(domain, "client", Enclave("/client"));
  service::Topic<deformd::srv::Plan_RequestPubSubType> request_topic(secure,
                                                                     service::kPlanRequestTopic);
  service::Topic<deformd::srv::Plan_ResponsePubSubType> reply_topic(secure,
                                                                    service::kPlanReplyTopic);
  service::Writer<deformd::srv::Plan_RequestPubSubType> requests(request_topic,
                                                                 service::kServiceQos);
  service::Reader<deformd::srv::Plan_ResponsePubSubType> replies(
      reply_topic, service::kServiceQos, 256, service::QueueOverflow::kDropOldest);
  ASSERT_TRUE(requests.WaitForReaders(1, kSafety));
  ASSERT_TRUE(replies.WaitForWriters(1, kSafety));

  eprosima::fastrtps::rtps::WriteParams params;
  ASSERT_TRUE(requests.Write(ScenarioRequest(), params));
  const auto identity = params.sample_identity();
  deformd::srv::Plan_Response lie;
  lie.status(deformd::srv::SOLVED);
  lie.message("forged");
  lie.map_version(99);
  std::atomic<bool> answered{false};
  std::thread forger([&] {
    while (!answered) {
      eprosima::fastrtps::rtps::WriteParams p;
      p.related_sample_identity(identity);
      forged.Write(lie, p);
      std::this_thread::sleep_for(milliseconds(2));
    }
  });
  std::optional<deformd::srv::Plan_Response> reply;
  int forged_taken = 0;
  while (auto received = replies.queue().PopFor(kSafety)) {
    if (received->data.message() == "forged") ++forged_taken;
    if (received->related_sample_identity == identity && received->data.message() != "forged") {
      reply = received->data;
      break;
    }
  }
  answered = true;
  forger.join();
  while (auto received = replies.queue().PopFor(milliseconds(0))) {
    if (received->data.message() == "forged") ++forged_taken;
  }
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(forged_taken, 0);
  EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_EQ(reply->map_version(), 1u) << "deformd took the unauthenticated peer's map";
  EXPECT_EQ(forged.matched_readers(), 0);
  EXPECT_EQ(plain_map.matched_readers(), 0);
  EXPECT_EQ(sniffer.matched_writers(), 0);
  EXPECT_FALSE(sniffer.queue().PopFor(milliseconds(0)).has_value());

  // The same map from the authenticated mapper is taken, and blocks the start: the peer's map
  // would have changed the answer.
  ASSERT_TRUE(cell.PublishMap(MapBlockingTheStart(), 1, kSafety));
  const auto status = WaitForStatusWhere(cell, [](const auto& s) { return s.map_version() == 2; });
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->map_version(), 2u);
  const auto blocked = cell.Plan(ScenarioRequest(5.0), kSafety);
  ASSERT_TRUE(blocked.has_value());
  EXPECT_NE(blocked->status(), deformd::srv::SOLVED) << blocked->message();
  EXPECT_EQ(blocked->map_version(), 2u);
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
}

TEST_F(DeformdSecurity, ClientWithoutMapPermissionHasItsMapIgnored) {
  const std::uint32_t domain = kSecurityMapPermission;
  DeformdUnderTest deformd(domain, "security_map_permission", 2, "", "", "", SecuritySection());
  service::Client cell("", domain, Enclave("/cell"));
  PublishScenarioMap(cell);

  // Its own participant refuses a client enclave the map writer.
  service::Client client("", domain, Enclave("/client"));
  ASSERT_TRUE(client.WaitForService(kSafety));
  EXPECT_THROW(client.PublishMap(MapBlockingTheStart(), 1, milliseconds(0)), std::runtime_error);

  // A participant with the same permissions that makes the writer anyway: deformd checks the
  // writer against the permissions the peer's handshake carried and refuses to pair its map
  // reader with it (Fast DDS says so in deformd's output; nothing else on the domain is refused).
  const std::string refused = "Security manager returns an error for reader";
  EXPECT_EQ(deformd.Log().find(refused), std::string::npos) << deformd.Log();
  service::Client rogue("", domain, Enclave("/rogue"));
  ASSERT_TRUE(rogue.WaitForService(kSafety));
  EXPECT_FALSE(rogue.PublishMap(MapBlockingTheStart(), 1, milliseconds(0)));  // writer made
  EXPECT_TRUE(WaitForLogText(deformd, refused)) << deformd.Log();

  // Plans still come, in the map the mapper sent.
  for (service::Client* c : {&client, &rogue}) {
    const auto reply = c->Plan(ScenarioRequest(), kSafety);
    ASSERT_TRUE(reply.has_value());
    EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
    EXPECT_EQ(reply->map_version(), 1u);
  }
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
}

}  // namespace
}  // namespace deformd::testing
