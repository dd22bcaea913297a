// With each deformd profile (ctest runs this once per profile), two participants of this process
// discover each other and exchange a sample; then every UDP socket this process owns (its inodes in
// /proc/self/fd, looked up in /proc/net/udp and /proc/net/udp6) must be bound to 127.0.0.1, and
// with shared memory there must be none at all.
#include <dirent.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

using std::chrono::seconds;

struct UdpSocket {
  std::string table;          // "udp" or "udp6"
  std::string local_address;  // as /proc prints it: hex address ':' hex port
};

std::set<std::string> OwnSocketInodes() {
  std::set<std::string> inodes;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) {
    ADD_FAILURE() << "cannot list /proc/self/fd";
    return inodes;
  }
  while (dirent* entry = readdir(dir)) {
    const std::string link = std::string("/proc/self/fd/") + entry->d_name;
    char target[PATH_MAX];
    const ssize_t n = readlink(link.c_str(), target, sizeof(target) - 1);
    if (n <= 0) {
      continue;
    }
    const std::string t(target, static_cast<std::size_t>(n));
    if (t.rfind("socket:[", 0) == 0 && t.back() == ']') {
      inodes.insert(t.substr(8, t.size() - 9));
    }
  }
  closedir(dir);
  return inodes;
}

std::vector<UdpSocket> OwnUdpSockets() {
  const std::set<std::string> inodes = OwnSocketInodes();
  std::vector<UdpSocket> sockets;
  for (const std::string table : {"udp", "udp6"}) {
    std::ifstream in("/proc/net/" + table);
    std::string line;
    std::getline(in, line);  // Column titles.
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::vector<std::string> f;
      for (std::string x; fields >> x;) {
        f.push_back(x);
      }
      // sl local_address rem_address st tx:rx tr:when retrnsmt uid timeout inode ...
      if (f.size() > 9 && inodes.count(f[9]) != 0) {
        sockets.push_back({table, f[1]});
      }
    }
  }
  return sockets;
}

bool IsLoopbackV4(const UdpSocket& s) {
  // /proc prints IPv4 addresses as the 32-bit value in host order: 127.0.0.1 is 0100007F.
  const std::string addr = s.local_address.substr(0, s.local_address.find(':'));
  if (s.table == "udp") {
    return addr == "0100007F";
  }
  return addr == "0000000000000000FFFF00000100007F";  // ::ffff:127.0.0.1
}

TEST(LoopbackSockets, ParticipantsBindNoUdpSocketOutsideLoopback) {
  const ProfileUnderTest profile = CurrentProfile();
  const std::uint32_t domain = DomainForProfile(kLoopbackSocketsUdp, kLoopbackSocketsShm);
  service::LoadProfiles("");
  {
    service::Participant a(domain, "sockets test a");
    service::Participant b(domain, "sockets test b");
    service::Topic<deformd::msg::ServiceStatusPubSubType> topic_a(a, service::kStatusTopic);
    service::Topic<deformd::msg::ServiceStatusPubSubType> topic_b(b, service::kStatusTopic);
    service::Writer<deformd::msg::ServiceStatusPubSubType> writer(topic_a, service::kStatusQos);
    service::Reader<deformd::msg::ServiceStatusPubSubType> reader(
        topic_b, service::kStatusQos, 2, service::QueueOverflow::kDropOldest);
    ASSERT_TRUE(writer.WaitForReaders(1, seconds(30)))
        << "participants did not discover each other";
    deformd::msg::ServiceStatus status;
    status.state("socket check");
    ASSERT_TRUE(writer.Write(status));
    auto received = reader.queue().PopFor(seconds(30));
    ASSERT_TRUE(received.has_value()) << "no sample arrived";
    EXPECT_EQ(received->data.state(), "socket check");

    const std::vector<UdpSocket> sockets = OwnUdpSockets();
    for (const UdpSocket& s : sockets) {
      EXPECT_TRUE(IsLoopbackV4(s)) << "UDP socket bound outside loopback: /proc/net/" << s.table
                                   << " local " << s.local_address;
    }
    if (profile == ProfileUnderTest::kSharedMemory) {
      EXPECT_TRUE(sockets.empty())
          << "the shared memory profile opened " << sockets.size() << " UDP sockets";
    } else {
      // Discovery and data ran over UDP, so there are sockets to check: the test is not vacuous.
      EXPECT_GE(sockets.size(), 2u);
    }
  }
}

}  // namespace
}  // namespace deformd::testing
