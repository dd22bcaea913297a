// Decoding of OctoMaps as the OctoMap library and octomap_msgs write them (binary, full, .bt, .ot),
// bounded and validated before the OctoMap library sees a byte: the library itself trusts sizes
// and recurses, so a hostile stream must never reach it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "deformd/planner/geometry.h"

namespace octomap {
class OcTree;
}

namespace deformd::perception {

// Bounds every decode honours. Defaults suit maps of a robot cell up to a large building.
struct DecodeLimits {
  std::size_t max_bytes = std::size_t{256} << 20;  // encoded size (file or message data), bytes.
  // Nodes the decoded tree may hold; OctoMap spends about 20 bytes per node and a binary byte can
  // announce 4, so this, not max_bytes, bounds the memory of a decode (default about 1 GB).
  std::size_t max_nodes = 50'000'000;
  int max_depth = 16;             // deepest node level (root = 0); OctoMap's maximum is 16.
  double min_resolution = 1e-4;   // leaf size range, m.
  double max_resolution = 100.0;
};

// A decoded occupancy map: an immutable OctoMap OcTree plus the id it was written with.
// Copying shares the tree.
class OccupancyMap {
 public:
  // @pre tree != nullptr; inner nodes hold the maximum log-odds of their children.
  OccupancyMap(std::shared_ptr<const octomap::OcTree> tree, std::string id);

  const std::string& id() const { return id_; }  // "OcTree", "ColorOcTree" or "OcTreeStamped".
  double resolution() const;                     // leaf edge length, m.
  std::size_t num_nodes() const;
  const octomap::OcTree& octree() const { return *tree_; }
  const std::shared_ptr<const octomap::OcTree>& shared_octree() const { return tree_; }

 private:
  std::shared_ptr<const octomap::OcTree> tree_;
  std::string id_;
};

// What the map holds at occupancy probability `occupancy_threshold`, counted over leaves (a
// pruned leaf counts once and contributes its whole cube to the volume and the bounds).
struct MapStats {
  std::size_t num_occupied_leaves = 0;
  std::size_t num_free_leaves = 0;
  double occupied_volume = 0.0;  // m^3
  planner::Box3 occupied_bounds;  // in W (the map frame); empty when nothing is occupied.
};
// @pre 0 < occupancy_threshold < 1.
MapStats ComputeMapStats(const OccupancyMap& map, double occupancy_threshold = 0.5);

// Either a whole map or a message that says what is wrong; never half a map.
struct DecodeResult {
  std::optional<OccupancyMap> map;
  std::string error;             // empty when `map` is set.
  double decode_seconds = 0.0;   // wall time of validation plus construction.
  bool ok() const { return map.has_value(); }
};

// Decodes the payload of an octomap_msgs/Octomap message: `binary` selects writeBinaryData
// (id "OcTree" or "ColorOcTree", 2 bits per child) or writeData (id as AbstractOcTree::createTree
// knows it; occupancy trees only). `data` carries no header. Never throws.
DecodeResult DecodeOctomapMessage(std::string_view id, double resolution, bool binary,
                                  std::string_view data, const DecodeLimits& limits = {});

// Decodes the contents of a `.bt` (binary) or `.ot` (full) file, header included. Never throws.
DecodeResult DecodeOctomapFile(std::string_view bytes, const DecodeLimits& limits = {});

// Reads and decodes a `.bt` or `.ot` file; a file over limits.max_bytes is rejected before it is
// read. Never throws.
DecodeResult ReadOctomapFile(const std::string& path, const DecodeLimits& limits = {});

// The writeBinaryData stream of `map` (the octomap_msgs binary payload, no header).
std::string EncodeOctomapBinary(const OccupancyMap& map);
// The contents of a `.bt` file for `map`, as OcTree::writeBinary writes it.
std::string EncodeOctomapBtFile(const OccupancyMap& map);
// Writes `map` as a `.bt` file. @throws std::runtime_error when the file cannot be written.
void WriteOctomapBtFile(const OccupancyMap& map, const std::string& path);

}  // namespace deformd::perception
