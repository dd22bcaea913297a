// deformd never creates a participant with Fast DDS's builtin transports: without a deformd
// profile, or with one that turns them on, it refuses with a message that says what to do.
// ctest runs this with FASTRTPS_DEFAULT_PROFILES_FILE unset. The tests run in file order; the
// last one loads a bad profile into the process.
#include "deformd/service/dds_profiles.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "deformd/service/dds_entities.h"
#include "domain_ids.h"

namespace deformd::service {
namespace {

std::string MessageOf(void (*f)()) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(DdsProfiles, ParticipantWithoutDeformdProfileIsRefused) {
  const std::string message =
      MessageOf([] { Participant p(deformd::testing::kDdsProfiles, "no profile"); });
  EXPECT_NE(message.find("no deformd Fast DDS profile is loaded"), std::string::npos) << message;
  EXPECT_NE(message.find("refusing to create a participant with Fast DDS's builtin transports"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("deploy/fastdds/"), std::string::npos) << message;
}

TEST(DdsProfiles, MissingProfileFileIsNamed) {
  const std::string message = MessageOf([] { LoadProfiles("/nonexistent/deformd_profile.xml"); });
  EXPECT_EQ(message, "Fast DDS profile file /nonexistent/deformd_profile.xml does not exist");
}

TEST(DdsProfiles, OutOfRangeDomainIdIsRefused) {
  const std::string message = MessageOf([] { Participant p(233, "bad domain"); });
  EXPECT_EQ(message, "DDS domain id 233 is out of range: use 0..232");
}

// Must stay last: it loads a "deformd_participant" profile with builtin transports on.
TEST(DdsProfiles, ProfileWithBuiltinTransportsIsRefused) {
  const std::string path = ::testing::TempDir() + "deformd_builtin_transports.xml";
  {
    std::ofstream out(path);
    out << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <participant profile_name="deformd_participant">
    <rtps><useBuiltinTransports>true</useBuiltinTransports></rtps>
  </participant>
</profiles></dds>
)";
  }
  static std::string file;
  file = path;
  const std::string message = MessageOf([] { LoadProfiles(file); });
  EXPECT_EQ(message,
            "the Fast DDS participant profile \"deformd_participant\" leaves useBuiltinTransports "
            "on; deformd profiles must set it to false and name their own transport");
  const std::string again =
      MessageOf([] { Participant p(deformd::testing::kDdsProfiles, "builtin"); });
  EXPECT_EQ(again, message);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace deformd::service
