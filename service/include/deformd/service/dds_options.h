// The command-line options every DDS-facing command shares (deformd serve, deformctl status, ...):
// which Fast DDS profile file to load and which DDS domain to join.
#pragma once

#include <cstdint>
#include <string>

#include "deformd/service/security.h"

namespace CLI {
class App;
}

namespace deformd::service {

struct DdsOptions {
  /// Fast DDS profile file; empty: the one FASTRTPS_DEFAULT_PROFILES_FILE names.
  std::string profile;
  /// DDS domain id, 0..232 (ROS_DOMAIN_ID when set).
  std::uint32_t domain_id = 0;
  /// DDS Security: keystore and enclave (--keystore, --enclave); off without a keystore.
  SecurityOptions security;
  /// Clients only (AddClientQosOptions): what their readers ask of deformd's writers (ClientQos).
  bool exclusive_ownership = false;
  double liveliness_lease_s = 1.0;
};

/// Adds --profile (default $FASTRTPS_DEFAULT_PROFILES_FILE), --domain (default $ROS_DOMAIN_ID,
/// else 0), --keystore and --enclave (DDS Security, off by default) to `cmd`, with help text and
/// checks.
void AddDdsOptions(CLI::App& cmd, DdsOptions& options);

/// Adds --exclusive-ownership (for a deformd with an ha role) and --liveliness-lease (default 1 s)
/// to a client command `cmd`.
void AddClientQosOptions(CLI::App& cmd, DdsOptions& options);

}  // namespace deformd::service
