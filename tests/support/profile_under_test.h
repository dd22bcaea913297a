// Which deformd Fast DDS profile a test runs with: ctest sets FASTRTPS_DEFAULT_PROFILES_FILE to
// deploy/fastdds/udp_loopback.xml or shm.xml (deformd_add_test PROFILES), one run per profile.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "deformd/service/dds_profiles.h"

namespace deformd::testing {

enum class ProfileUnderTest { kUdpLoopback, kSharedMemory, kNone };

inline ProfileUnderTest CurrentProfile() {
  const char* file = std::getenv(service::kProfilesEnvVar);
  const std::string path = file != nullptr ? file : "";
  auto ends_with = [&path](const std::string& tail) {
    return path.size() >= tail.size() &&
           path.compare(path.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (ends_with("/shm.xml")) {
    return ProfileUnderTest::kSharedMemory;
  }
  if (ends_with("/udp_loopback.xml")) {
    return ProfileUnderTest::kUdpLoopback;
  }
  return ProfileUnderTest::kNone;
}

/// The domain id of this run: `udp` or `shm` from domain_ids.h, by the profile in use. Fails the
/// test (and returns `udp`) when no deformd profile is named.
inline std::uint32_t DomainForProfile(std::uint32_t udp, std::uint32_t shm) {
  switch (CurrentProfile()) {
    case ProfileUnderTest::kSharedMemory:
      return shm;
    case ProfileUnderTest::kUdpLoopback:
      return udp;
    case ProfileUnderTest::kNone:
      break;
  }
  ADD_FAILURE() << "set " << service::kProfilesEnvVar
                << " to deploy/fastdds/udp_loopback.xml or deploy/fastdds/shm.xml";
  return udp;
}

}  // namespace deformd::testing
