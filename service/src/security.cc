#include "deformd/service/security.h"

#include <fastdds/rtps/attributes/PropertyPolicy.h>

#include <cstdio>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace deformd::service {
namespace {

namespace fs = std::filesystem;

// A ROS 2 enclave name: "/" and segments of letters, digits and '_', not starting with a digit
// (rcl_validate_enclave_name's rules), so it can never leave the keystore.
bool IsEnclaveName(const std::string& name) {
  if (name.empty() || name[0] != '/') {
    return false;
  }
  if (name == "/") {
    return true;
  }
  bool segment_start = true;
  for (std::size_t i = 1; i < name.size(); ++i) {
    const char c = name[i];
    if (c == '/') {
      if (segment_start) {
        return false;  // "//"
      }
      segment_start = true;
      continue;
    }
    const bool letter = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!letter && !(digit && !segment_start)) {
      return false;
    }
    segment_start = false;
  }
  return !segment_start;
}

std::string Checked(const fs::path& dir, const char* file, const char* what) {
  const fs::path path = dir / file;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw std::runtime_error("the enclave has no " + std::string(file) + " (" + what +
                             "): " + path.string() + " is missing (or a broken link)");
  }
  if (!std::ifstream(path).good()) {
    throw std::runtime_error("cannot read " + path.string() + " (" + what + ")");
  }
  return fs::absolute(path).lexically_normal().string();
}

}  // namespace

EnclaveFiles FindEnclaveFiles(const std::string& keystore, const std::string& enclave) {
  if (!IsEnclaveName(enclave)) {
    throw std::runtime_error(
        "the enclave must be an absolute ROS 2 name such as /deformd "
        "or /cell/client (letters, digits, '_'), got '" +
        enclave + "'");
  }
  std::error_code ec;
  if (keystore.empty() || !fs::is_directory(keystore, ec)) {
    throw std::runtime_error("keystore " + keystore +
                             " is not a folder (make one with deploy/keystore.sh create)");
  }
  const fs::path dir = fs::path(keystore) / "enclaves" / enclave.substr(1);
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error("keystore " + keystore + " has no enclave " + enclave +
                             " (no folder " + dir.string() +
                             "; make one with deploy/keystore.sh enclave)");
  }
  EnclaveFiles files;
  files.identity_ca =
      Checked(dir, "identity_ca.cert.pem",
              "the identity CA's certificate, which signs every peer's certificate");
  files.certificate = Checked(dir, "cert.pem", "this enclave's identity certificate");
  files.private_key = Checked(dir, "key.pem", "this enclave's private key");
  files.permissions_ca = Checked(dir, "permissions_ca.cert.pem",
                                 "the permissions CA's certificate, which signs governance and "
                                 "permissions");
  files.governance = Checked(dir, "governance.p7s", "the signed domain governance");
  files.permissions = Checked(dir, "permissions.p7s", "this enclave's signed permissions");
  return files;
}

bool ApplySecurity(const SecurityOptions& security,
                   eprosima::fastdds::dds::DomainParticipantQos& qos) {
  if (!security.enabled()) {
    return false;
  }
  EnclaveFiles files;
  try {
    files = FindEnclaveFiles(security.keystore, security.enclave);
  } catch (const std::runtime_error& e) {
    if (security.strict) {
      throw std::runtime_error(std::string("DDS Security: ") + e.what());
    }
    std::fprintf(stderr,
                 "deformd: warning: DDS Security: %s; running WITHOUT DDS Security (not "
                 "strict)\n",
                 e.what());
    return false;
  }
  // As rmw_fastrtps_shared_cpp's apply_security_options.
  using eprosima::fastrtps::rtps::Property;
  const std::vector<std::pair<const char*, std::string>> properties = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + files.identity_ca},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + files.certificate},
      {"dds.sec.auth.builtin.PKI-DH.private_key", "file://" + files.private_key},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca",
       "file://" + files.permissions_ca},
      {"dds.sec.access.builtin.Access-Permissions.governance", "file://" + files.governance},
      {"dds.sec.access.builtin.Access-Permissions.permissions", "file://" + files.permissions},
  };
  for (const auto& [name, value] : properties) {
    qos.properties().properties().emplace_back(Property(name, value));
  }
  return true;
}

std::string EnclaveUserData(const SecurityOptions& security) {
  return "enclave=" + (security.enabled() ? security.enclave : std::string("/")) + ";";
}

}  // namespace deformd::service
