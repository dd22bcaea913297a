#include "deformd/service/dds_profiles.h"

#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>
#include <system_error>

namespace deformd::service {
namespace {

namespace fs = std::filesystem;
using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastdds::dds::DomainParticipantQos;
using eprosima::fastrtps::types::ReturnCode_t;

// Fast DDS refuses a second load of a file (its profile names are taken), so remember which
// canonical paths this process has loaded.
std::mutex loaded_mutex;
std::set<std::string>& LoadedFiles() {
  static std::set<std::string> files;
  return files;
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::canonical(path, ec);
  return ec ? path : p.string();
}

}  // namespace

void LoadProfiles(const std::string& path) {
  DomainParticipantFactory* factory = DomainParticipantFactory::get_instance();
  std::lock_guard<std::mutex> lock(loaded_mutex);
  const char* env = std::getenv(kProfilesEnvVar);
  const std::string env_file = env != nullptr ? env : "";
  if (!env_file.empty()) {
    if (!fs::exists(env_file)) {
      throw std::runtime_error(std::string(kProfilesEnvVar) + "=" + env_file +
                               " names a file that does not exist");
    }
    if (!path.empty() && Canonical(path) != Canonical(env_file)) {
      throw std::runtime_error("two Fast DDS profile files given: " + path + " and " +
                               kProfilesEnvVar + "=" + env_file + "; give only one of them");
    }
  }
  // Reads FASTRTPS_DEFAULT_PROFILES_FILE (and DEFAULT_FASTRTPS_PROFILES.xml in the working
  // directory); Fast DDS does it at most once per process.
  factory->load_profiles();
  if (!env_file.empty()) {
    LoadedFiles().insert(Canonical(env_file));
  }
  if (!path.empty()) {
    if (!fs::is_regular_file(path)) {
      throw std::runtime_error("Fast DDS profile file " + path + " does not exist");
    }
    const std::string canonical = Canonical(path);
    if (LoadedFiles().count(canonical) == 0) {
      if (factory->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error("Fast DDS could not load the profile file " + path +
                                 " (see its XML error above)");
      }
      LoadedFiles().insert(canonical);
    }
  }
  DeformdParticipantQos();  // Throws, naming the problem, unless a usable profile is loaded.
}

DomainParticipantQos DeformdParticipantQos() {
  DomainParticipantQos qos;
  if (DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          kParticipantProfile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(
        std::string("no deformd Fast DDS profile is loaded (participant profile \"") +
        kParticipantProfile +
        "\"); refusing to create a participant with Fast DDS's builtin transports, which "
        "multicast on every interface. Give a profile from deploy/fastdds/ (udp_loopback.xml or "
        "shm.xml) with --profile, or set " +
        kProfilesEnvVar + " to one");
  }
  if (qos.transport().use_builtin_transports) {
    throw std::runtime_error(std::string("the Fast DDS participant profile \"") +
                             kParticipantProfile +
                             "\" leaves useBuiltinTransports on; deformd profiles must set it to "
                             "false and name their own transport");
  }
  if (qos.transport().user_transports.empty()) {
    throw std::runtime_error(std::string("the Fast DDS participant profile \"") +
                             kParticipantProfile + "\" names no transport in userTransports");
  }
  return qos;
}

}  // namespace deformd::service
