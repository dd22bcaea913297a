// What a map costs before it is accepted (DESIGN.md §8): the occupied space is clipped to the
// workspace the served objects can reach, and the clipped map's nodes, occupied leaves, occupied
// volume and memory are bounded, each refusal naming the figure and its limit.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/planner/geometry.h"

namespace deformd::perception {

// Limits of one map, sized so that two maps (the one in force and the next) fit in a few hundred
// MB beside the libraries and roadmaps.
struct MapCostLimits {
  // Heap of the decode, the clipped map and its snapshot together, bytes (estimated before each
  // allocation).
  std::size_t max_memory_bytes = std::size_t{160} << 20;
  std::size_t max_nodes = 4'000'000;            // nodes of the clipped map
  std::size_t max_occupied_leaves = 2'000'000;  // occupied leaves of the clipped, pruned map
  double max_occupied_volume = 1000.0;          // m^3, occupied volume of the clipped map
};

// How a map is taken in: the box occupied space is clipped to (in W), the occupancy threshold
// of the snapshot, and the limits of the decode and of the clipped map.
struct MapAdmission {
  planner::Box3 workspace;
  double occupancy_threshold = 0.5;  // (0, 1)
  DecodeLimits decode;
  MapCostLimits cost;
};

// What the clipped map costs.
struct MapCost {
  std::size_t nodes = 0;
  std::size_t occupied_leaves = 0, free_leaves = 0;
  double occupied_volume = 0.0;     // m^3
  std::size_t decode_bytes = 0;     // estimated heap of the decoded map, before clipping
  std::size_t estimated_bytes = 0;  // estimated heap of decode + clipped map + snapshot
  std::size_t measured_bytes = 0;   // heap in use after the clip minus before the decode; 0 if
                                    // the allocator does not say (sanitizers)
};

// Either a clipped map within its limits, or why not; never half a map.
struct AdmittedMap {
  std::optional<OccupancyMap> map;
  MapCost cost;
  std::string error;
  double decode_seconds = 0.0;  // decode and clip
  bool ok() const { return map.has_value(); }
};

// `map` with every node outside `workspace` dropped and every leaf that straddles its boundary
// split (down to the leaf size, or to half of `boundary` when that is larger, beyond which a leaf
// is kept whole), as an OcTree whose nodes are occupied (log-odds at the clamping maximum) or free
// (minimum) at `occupancy_threshold`. Fails, naming the figure and the limit, as soon as the
// clipped map would exceed `limits`' nodes or occupied leaves, and at the end on its volume or
// memory. An empty result is a tree with no root node. Never throws.
AdmittedMap ClipToWorkspace(const OccupancyMap& map, const planner::Box3& workspace,
                            double occupancy_threshold, double boundary,
                            const MapCostLimits& limits, std::size_t decode_bytes = 0);

// Decodes an octomap_msgs/Octomap payload (DecodeOctomapMessage) and clips it (ClipToWorkspace,
// leaves kept whole within a twentieth of the workspace's smallest side of its boundary).
AdmittedMap AdmitMessage(std::string_view id, double resolution, bool binary, std::string_view data,
                         const MapAdmission& admission);
// The same for the contents of a `.bt` / `.ot` file.
AdmittedMap AdmitFile(std::string_view bytes, const MapAdmission& admission);

// The bytes a roadmap file keeps of the map it was checked in: a `.bt` file, or for a map with no
// node a one-line header with its resolution (a `.bt` file holds at least a root).
std::string EncodeSavedMap(const OccupancyMap& map);
// Takes in what EncodeSavedMap wrote, as AdmitFile does.
AdmittedMap AdmitSavedMap(std::string_view bytes, const MapAdmission& admission);

// A map that knows nothing, of leaf size `resolution` (a tree with no root node).
OccupancyMap EmptyMap(double resolution);

// Heap bytes in use by this process (glibc's mallinfo2), 0 where the allocator does not say.
std::size_t HeapBytesInUse();

}  // namespace deformd::perception
