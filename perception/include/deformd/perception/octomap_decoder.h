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
  // Nodes the decoded tree may hold (a binary byte can announce 4).
  std::size_t max_nodes = 50'000'000;
  int max_depth = 16;            // deepest node level (root = 0); OctoMap's maximum is 16.
  double min_resolution = 1e-4;  // leaf size range, m.
  double max_resolution = 100.0;
  // Heap the decoded tree may take, bytes, estimated from the encoded tree before anything is
  // allocated (EstimateTreeBytes): this, not max_bytes, bounds the memory of a decode.
  std::size_t max_tree_bytes = std::size_t{1} << 30;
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
  double occupied_volume = 0.0;   // m^3
  planner::Box3 occupied_bounds;  // in W (the map frame); empty when nothing is occupied.
};
// @pre 0 < occupancy_threshold < 1.
MapStats ComputeMapStats(const OccupancyMap& map, double occupancy_threshold = 0.5);

// Heap bytes an OctoMap OcTree of `inner` nodes with children and `leaves` nodes without takes:
// per node its value and child pointer, per inner node its array of 8 child pointers, each
// allocation with the allocator's own 16 bytes (glibc malloc on 64-bit).
std::size_t EstimateTreeBytes(std::size_t inner, std::size_t leaves);

// Either a whole map or a message that says what is wrong; never half a map.
struct DecodeResult {
  std::optional<OccupancyMap> map;
  std::string error;                     // empty when `map` is set.
  double decode_seconds = 0.0;           // wall time of validation plus construction.
  std::size_t estimated_tree_bytes = 0;  // EstimateTreeBytes of the encoded tree, once walked.
  bool ok() const { return map.has_value(); }
};

// Decodes the payload of an octomap_msgs/Octomap message: `binary` selects writeBinaryData
// (id "OcTree" or "ColorOcTree", 2 bits per child) or writeData (id as AbstractOcTree::createTree
// knows it; occupancy trees only). `data` carries no header. A binary tree of its root alone is
// refused: the binary format keeps a node's state in its parent, so the root's is not in it
// (OctoMap would read it as occupied at probability 0.5, the whole 655 m cube). Never throws.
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
