// DDS Security settings: an enclave that deploy/keystore.sh makes (at test time, in a temp dir)
// gives the three builtin plugins' properties as rmw_fastrtps sets them; a missing file or a bad
// enclave name is refused naming the file and what it is for; the configuration's security
// section is read and checked at load.
#include "deformd/service/security.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>

#include "deformd/service/config.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;

const std::string kConfigDir = DEFORMD_SOURCE_DIR "/deploy/config";

int RunKeystoreScript(const std::string& args) {
  const std::string command =
      "/bin/bash " DEFORMD_SOURCE_DIR "/deploy/keystore.sh " + args + " >/dev/null 2>&1";
  return std::system(command.c_str());
}

const std::string& Keystore() {
  static const std::string keystore = [] {
    const std::string ks = ::testing::TempDir() + "security_unit_" + std::to_string(getpid());
    fs::remove_all(ks);
    EXPECT_EQ(RunKeystoreScript("create " + ks), 0);
    EXPECT_EQ(RunKeystoreScript("enclave " + ks + " /deformd deformd"), 0);
    EXPECT_EQ(RunKeystoreScript("enclave " + ks + " /cell/arm client"), 0);
    return ks;
  }();
  return keystore;
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Security, EnclaveGivesTheBuiltinPluginsAsRmwFastrtpsSetsThem) {
  SecurityOptions s;
  s.keystore = Keystore();
  s.enclave = "/cell/arm";
  eprosima::fastdds::dds::DomainParticipantQos qos;
  ASSERT_TRUE(ApplySecurity(s, qos));
  std::map<std::string, std::string> p;
  for (const auto& property : qos.properties().properties()) p[property.name()] = property.value();
  const std::string dir = "file://" + Keystore() + "/enclaves/cell/arm/";
  EXPECT_EQ(p["dds.sec.auth.plugin"], "builtin.PKI-DH");
  EXPECT_EQ(p["dds.sec.auth.builtin.PKI-DH.identity_ca"], dir + "identity_ca.cert.pem");
  EXPECT_EQ(p["dds.sec.auth.builtin.PKI-DH.identity_certificate"], dir + "cert.pem");
  EXPECT_EQ(p["dds.sec.auth.builtin.PKI-DH.private_key"], dir + "key.pem");
  EXPECT_EQ(p["dds.sec.access.plugin"], "builtin.Access-Permissions");
  EXPECT_EQ(p["dds.sec.access.builtin.Access-Permissions.permissions_ca"],
            dir + "permissions_ca.cert.pem");
  EXPECT_EQ(p["dds.sec.access.builtin.Access-Permissions.governance"], dir + "governance.p7s");
  EXPECT_EQ(p["dds.sec.access.builtin.Access-Permissions.permissions"], dir + "permissions.p7s");
  EXPECT_EQ(p["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC");
  EXPECT_EQ(EnclaveUserData(s), "enclave=/cell/arm;");
}

TEST(Security, OffWithoutAKeystore) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  const auto before = qos.properties().properties().size();
  EXPECT_FALSE(ApplySecurity(SecurityOptions(), qos));
  EXPECT_EQ(qos.properties().properties().size(), before);
  EXPECT_EQ(EnclaveUserData(SecurityOptions()), "enclave=/;");
}

TEST(Security, MissingFileIsNamedWithWhatItIs) {
  const std::string ks = ::testing::TempDir() + "security_missing_" + std::to_string(getpid());
  fs::remove_all(ks);
  fs::copy(Keystore(), ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  fs::remove(ks + "/enclaves/deformd/key.pem");
  EXPECT_NE(MessageOf([&] { FindEnclaveFiles(ks, "/deformd"); })
                .find("the enclave has no key.pem (this enclave's private key): " + ks +
                      "/enclaves/deformd/key.pem is missing"),
            std::string::npos)
      << MessageOf([&] { FindEnclaveFiles(ks, "/deformd"); });
  // A link whose target is gone (the keystore's governance) is named as the enclave's file.
  fs::remove(ks + "/enclaves/governance.p7s");
  EXPECT_NE(MessageOf([&] {
              FindEnclaveFiles(ks, "/cell/arm");
            }).find("no governance.p7s (the signed domain governance)"),
            std::string::npos)
      << MessageOf([&] { FindEnclaveFiles(ks, "/cell/arm"); });
  EXPECT_NE(MessageOf([&] { FindEnclaveFiles(ks, "/nobody"); }).find("has no enclave /nobody"),
            std::string::npos);
  EXPECT_NE(MessageOf([&] { FindEnclaveFiles(ks + "/none", "/deformd"); }).find("is not a folder"),
            std::string::npos);
  // Strict (the default) refuses at participant setup; not strict runs without security.
  SecurityOptions s;
  s.keystore = ks;
  s.enclave = "/deformd";
  fs::remove(ks + "/enclaves/deformd/cert.pem");
  eprosima::fastdds::dds::DomainParticipantQos qos;
  const auto before = qos.properties().properties().size();
  EXPECT_NE(MessageOf([&] { ApplySecurity(s, qos); }).find("DDS Security: the enclave has no"),
            std::string::npos);
  s.strict = false;
  EXPECT_FALSE(ApplySecurity(s, qos));
  EXPECT_EQ(qos.properties().properties().size(), before);
}

TEST(Security, EnclaveNameMustBeAnAbsoluteRos2Name) {
  for (const char* bad : {"deformd", "/../private", "/a//b", "/a/", "/1a", "/a-b", ""}) {
    EXPECT_NE(MessageOf([&] {
                FindEnclaveFiles(Keystore(), bad);
              }).find("the enclave must be an absolute ROS 2 name"),
              std::string::npos)
        << bad;
  }
}

TEST(Security, KeystoreScriptRefusesAnUnknownRoleAndABadEnclave) {
  EXPECT_NE(RunKeystoreScript("enclave " + Keystore() + " /x superuser"), 0);
  EXPECT_NE(RunKeystoreScript("enclave " + Keystore() + " x client"), 0);
  EXPECT_NE(RunKeystoreScript("create " + Keystore()), 0);  // already a keystore
}

std::string Config(const std::string& security) {
  return "dds: {domain_id: 20, profile: ../fastdds/udp_loopback.xml}\n"
         "objects:\n"
         "  - {id: plate, object_file: ../objects/paper-steel-plate.yaml, library: /tmp/p.dlib}\n"
         "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n" +
         security;
}

TEST(Security, ConfigSectionIsReadAndCheckedAtLoad) {
  const ServiceConfig off = ParseServiceConfig(Config(""), kConfigDir);
  EXPECT_FALSE(off.security.enabled());
  const ServiceConfig on =
      ParseServiceConfig(Config("security: {keystore: " + Keystore() + "}\n"), kConfigDir);
  EXPECT_TRUE(on.security.enabled());
  EXPECT_EQ(on.security.enclave, "/deformd");
  EXPECT_TRUE(on.security.strict);
  EXPECT_EQ(on.security.keystore, Keystore());
  EXPECT_EQ(MessageOf([&] {
              ParseServiceConfig(
                  Config("security: {keystore: " + Keystore() + ", enclave: /nobody}\n"),
                  kConfigDir);
            }).rfind("security: keystore ", 0),
            0u);
  EXPECT_NE(MessageOf([&] {
              ParseServiceConfig(Config("security: {keystore: " + Keystore() + ", pin: 1}\n"),
                                 kConfigDir);
            }).find("security"),
            std::string::npos);
  // Not strict: an incomplete enclave loads (deformd warns at start and runs without security).
  const ServiceConfig permissive = ParseServiceConfig(
      Config("security: {keystore: " + Keystore() + ", enclave: /nobody, strict: false}\n"),
      kConfigDir);
  EXPECT_FALSE(permissive.security.strict);
}

}  // namespace
}  // namespace deformd::service
