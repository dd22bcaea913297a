// Loading deformd's Fast DDS XML profiles (deploy/fastdds/) and the guard that keeps a participant
// with Fast DDS's builtin transports, which send discovery multicast on every interface, from ever
// being created: every participant deformd makes takes its QoS from DeformdParticipantQos().
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <string>

namespace deformd::service {

/// The participant profile every deformd profile file defines, and the only one deformd uses.
inline constexpr const char* kParticipantProfile = "deformd_participant";
/// The variable Fast DDS 2.9 reads its default profile file from.
inline constexpr const char* kProfilesEnvVar = "FASTRTPS_DEFAULT_PROFILES_FILE";

/// Loads Fast DDS profiles: what load_profiles() finds (the file that
/// FASTRTPS_DEFAULT_PROFILES_FILE names, if set), then `path` when it is not empty. Loading the
/// same file again is harmless.
/// @throws std::runtime_error when `path` does not exist or does not parse, when `path` and
///   FASTRTPS_DEFAULT_PROFILES_FILE name different files, or when afterwards no profile named
///   "deformd_participant" with builtin transports disabled is loaded.
void LoadProfiles(const std::string& path);

/// The participant QoS of the loaded "deformd_participant" profile.
/// @throws std::runtime_error, saying how to fix it, when no such profile is loaded (LoadProfiles
///   was not called and FASTRTPS_DEFAULT_PROFILES_FILE names no deformd profile) or when the
///   profile leaves Fast DDS's builtin transports on or names no transport of its own.
eprosima::fastdds::dds::DomainParticipantQos DeformdParticipantQos();

}  // namespace deformd::service
