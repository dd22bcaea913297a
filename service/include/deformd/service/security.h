// DDS Security for deformd's participants: authentication (builtin.PKI-DH), access control
// (builtin.Access-Permissions) and encryption (builtin.AES-GCM-GMAC) from an enclave of a keystore
// in the layout `ros2 security create_keystore` / `create_enclave` make (deploy/keystore.sh makes
// one), set as participant properties the way rmw_fastrtps does.
#pragma once

#include <string>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace deformd::service {

/// Where a participant's security comes from. An empty keystore means security is off.
struct SecurityOptions {
  /// The keystore folder (holding enclaves/); empty: no DDS Security.
  std::string keystore;
  /// The enclave, an absolute ROS 2 name ("/deformd"): its files are in
  /// <keystore>/enclaves/<enclave>/.
  std::string enclave = "/";
  /// true: a keystore whose enclave lacks a file is an error. false: deformd warns and runs
  /// without security (ROS_SECURITY_STRATEGY=Permissive).
  bool strict = true;

  bool enabled() const { return !keystore.empty(); }
};

/// The six files of one enclave, absolute paths.
struct EnclaveFiles {
  std::string identity_ca;     // identity_ca.cert.pem
  std::string certificate;     // cert.pem
  std::string private_key;     // key.pem
  std::string permissions_ca;  // permissions_ca.cert.pem
  std::string governance;      // governance.p7s
  std::string permissions;     // permissions.p7s
};

/// Finds the enclave's files. @throws std::runtime_error when the enclave name is not an absolute
///   ROS 2 name, or the keystore, the enclave folder or one of its files is missing or unreadable,
///   naming the path and what the file is for.
EnclaveFiles FindEnclaveFiles(const std::string& keystore, const std::string& enclave);

/// What a participant of `security` sets: the six enclave files as the three builtin plugins'
/// properties (file: URIs). Does nothing when security is off, or when it is not strict and the
/// enclave is incomplete (after a warning on stderr naming what is missing).
/// @throws std::runtime_error as FindEnclaveFiles when `security.strict`.
/// @return whether the plugins were set.
bool ApplySecurity(const SecurityOptions& security,
                   eprosima::fastdds::dds::DomainParticipantQos& qos);

/// What a participant of `security` announces in its user data, as rmw_fastrtps does:
/// "enclave=<enclave>;" ("enclave=/;" when security is off).
std::string EnclaveUserData(const SecurityOptions& security);

}  // namespace deformd::service
