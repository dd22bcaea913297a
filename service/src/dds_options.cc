#include "deformd/service/dds_options.h"

#include <CLI/CLI.hpp>

#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"

namespace deformd::service {

void AddDdsOptions(CLI::App& cmd, DdsOptions& options) {
  cmd.add_option(
         "--profile", options.profile,
         "Fast DDS XML profile file: deploy/fastdds/udp_loopback.xml (UDP on 127.0.0.1) "
         "or deploy/fastdds/shm.xml (shared memory). Default: $FASTRTPS_DEFAULT_PROFILES_FILE")
      ->envname(kProfilesEnvVar)
      ->check(CLI::ExistingFile);
  cmd.add_option("--domain", options.domain_id,
                 "DDS domain id (ROS_DOMAIN_ID of the ROS 2 nodes to talk to), 0..232. "
                 "Default: $ROS_DOMAIN_ID, else 0")
      ->envname("ROS_DOMAIN_ID")
      ->check(CLI::Range(0u, kMaxDomainId));
  cmd.add_option("--keystore", options.security.keystore,
                 "DDS Security keystore (the layout of `ros2 security create_keystore`; "
                 "deploy/keystore.sh makes one): authenticate, check permissions and encrypt with "
                 "the --enclave's certificate. Default: no DDS Security")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--enclave", options.security.enclave,
                 "The keystore's enclave to use, e.g. /client: its files are in "
                 "KEYSTORE/enclaves/client/")
      ->needs("--keystore");
}

void AddClientQosOptions(CLI::App& cmd, DdsOptions& options) {
  cmd.add_flag("--exclusive-ownership", options.exclusive_ownership,
               "Ask for EXCLUSIVE ownership on replies and trajectories: needed to talk to "
               "deformd instances with an ha role (a primary and its standbys), and refused by a "
               "deformd without one");
  cmd.add_option("--liveliness-lease", options.liveliness_lease_s,
                 "Report deformd lost when its writers say nothing for this many seconds; at "
                 "least deformd's dds.liveliness_lease_s (default 1), 0: never")
      ->check(CLI::Range(0.0, 3600.0));
}

}  // namespace deformd::service
