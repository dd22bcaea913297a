// libFuzzer target: the OctoMap decoder (files and octomap_msgs payloads) and the map intake
// behind it (clip to a workspace, cost), then the stats and the snapshot of what is accepted.
// The first byte picks the entry point; the rest is the file or the payload.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "deformd/perception/map_intake.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/world_snapshot.h"

using namespace deformd::perception;  // NOLINT: a fuzz target's one file

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  MapAdmission admission;
  admission.workspace =
      deformd::planner::Box3(Eigen::Vector3d(-2.0, -2.0, -0.5), Eigen::Vector3d(2.0, 2.0, 2.0));
  admission.decode.max_bytes = 1 << 20;
  admission.decode.max_nodes = 2'000'000;
  admission.cost.max_memory_bytes = std::size_t{96} << 20;
  admission.cost.max_nodes = 500'000;
  admission.cost.max_occupied_leaves = 200'000;
  AdmittedMap m;
  switch (data[0] % 5) {
    case 0:
      m = AdmitFile(bytes, admission);
      break;
    case 1:
      m = AdmitMessage("OcTree", 0.1, true, bytes, admission);
      break;
    case 2:
      m = AdmitMessage("OcTree", 0.05, false, bytes, admission);
      break;
    case 3:
      m = AdmitMessage("ColorOcTree", 0.1, false, bytes, admission);
      break;
    case 4:
      m = AdmitSavedMap(bytes, admission);
      break;
  }
  if (!m.ok()) return 0;
  const MapStats stats = ComputeMapStats(*m.map);
  if (!stats.occupied_bounds.isEmpty() && !admission.workspace.intersects(stats.occupied_bounds)) {
    __builtin_trap();  // the clip let something outside the workspace through
  }
  const auto snapshot = WorldSnapshot::Build(*m.map, {}, SnapshotOptions{}, nullptr);
  const AdmittedMap again = AdmitSavedMap(EncodeSavedMap(*m.map), admission);
  if (!again.ok() || again.cost.occupied_leaves != m.cost.occupied_leaves) __builtin_trap();
  (void)snapshot;
  return 0;
}
