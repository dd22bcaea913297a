// Service configurations as the tests write them: the plate-u-hole object served in its room,
// and what ParseServiceConfig says of a configuration it refuses.
#pragma once

#include <stdexcept>
#include <string>

#include "deformd/service/config.h"

namespace deformd::testing {

/// The room of plate-u-hole, the workspace the tests serve the plate in.
inline const std::string kPlateWorkspace = "{min: [-1, -1, 0], max: [1, 1, 1.5]}";

/// A configuration serving one object "plate" of `scenario` (relative to deploy/config) with the
/// library file `library` and the roadmap file `roadmap`, in plate-u-hole's room, for
/// ParseServiceConfig with deploy/config as its folder. `object_extra`: more keys of the object's
/// entry (", clearance: 0.05"); `top_extra`: more top-level lines.
inline std::string PlateConfigText(const std::string& library, const std::string& roadmap,
                                   const std::string& object_extra = "",
                                   const std::string& top_extra = "",
                                   const std::string& scenario = "../scenarios/plate-u-hole.yaml") {
  return "dds: {domain_id: 0, profile: ../fastdds/udp_loopback.xml}\n"
         "objects:\n"
         "  - {id: plate, scenario: " +
         scenario + ", library: " + library + ", roadmap: " + roadmap + object_extra + "}\n" +
         "workspace: " + kPlateWorkspace + "\n" + top_extra;
}

/// What ParseServiceConfig says when it refuses `text` (folder `dir`); "(accepted)" when it
/// does not.
inline std::string ConfigRefusal(const std::string& text, const std::string& dir) {
  try {
    service::ParseServiceConfig(text, dir);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace deformd::testing
