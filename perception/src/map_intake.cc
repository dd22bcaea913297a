#include "deformd/perception/map_intake.h"

#include <malloc.h>
#include <octomap/OcTree.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>

namespace deformd::perception {
namespace {

constexpr int kLeafDepth = 16;
constexpr std::string_view kEmptyMapHeader = "# deformd empty map, res ";

std::string Num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

std::string Megabytes(std::size_t bytes) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << static_cast<double>(bytes) / (1 << 20) << " MB";
  return s.str();
}

// Writes the clipped tree in the writeBinaryData encoding (2 bits per child: 01 free, 10 occupied,
// 11 has children, 00 unknown or dropped; a node's record precedes its children's), then the
// decoder reads it back: the clipped tree is made by the same validated path as any map.
class Clipper {
 public:
  Clipper(const octomap::OcTree& tree, const planner::Box3& box, double threshold, double boundary,
          const MapCostLimits& limits)
      : tree_(tree),
        box_(box),
        threshold_(octomap::logodds(threshold)),
        limits_(limits),
        res_(tree.getResolution()) {
    // Leaves straddling the boundary are split down to the largest leaf size 2^k · res within
    // half of `boundary`.
    split_size_ = res_;
    while (split_size_ * 2 <= boundary / 2 && split_size_ < 1e6) split_size_ *= 2;
  }

  // Appends the clipped tree to out_; false when nothing of it is left.
  bool Run() {
    const octomap::OcTreeNode* root = tree_.getRoot();
    if (root == nullptr) return false;
    const double half = res_ * (1 << (kLeafDepth - 1));
    const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    if (!tree_.nodeHasChildren(root)) {
      return EmitSplit(root->getLogOdds() >= threshold_, centre, half, 0);
    }
    return EmitInner(root, centre, half, 0);
  }

  const std::string& bytes() const { return out_; }
  const std::string& error() const { return error_; }
  MapCost& cost() { return cost_; }

 private:
  enum Relation { kOutside, kInside, kStraddles };

  Relation Classify(const Eigen::Vector3d& centre, double half) const {
    const Eigen::Vector3d h = Eigen::Vector3d::Constant(half);
    const planner::Box3 cube(centre - h, centre + h);
    if (!cube.intersects(box_)) return kOutside;
    if (box_.contains(cube)) return kInside;
    // Touching faces only (a cube beside the box) holds nothing inside it.
    const planner::Box3 common = cube.intersection(box_);
    if ((common.sizes().array() <= 1e-9 * res_).any()) return kOutside;
    return kStraddles;
  }

  static Eigen::Vector3d ChildCentre(const Eigen::Vector3d& centre, double half, unsigned i) {
    const double q = half / 2;
    return centre + Eigen::Vector3d((i & 1) ? q : -q, (i & 2) ? q : -q, (i & 4) ? q : -q);
  }

  bool Count(bool occupied, double size) {
    ++cost_.nodes;
    if (occupied) {
      ++cost_.occupied_leaves;
      cost_.occupied_volume += size * size * size;
    } else {
      ++cost_.free_leaves;
    }
    return Within();
  }

  bool Within() {
    if (!error_.empty()) return false;
    if (cost_.nodes > limits_.max_nodes) {
      error_ = "the map clipped to the workspace holds more than the limit of " +
               std::to_string(limits_.max_nodes) + " nodes";
    } else if (cost_.occupied_leaves > limits_.max_occupied_leaves) {
      error_ = "the map clipped to the workspace holds more than the limit of " +
               std::to_string(limits_.max_occupied_leaves) + " occupied leaves";
    }
    return error_.empty();
  }

  // Emits the record of a node at `depth` whose children come from `child(i)`; returns whether
  // any child is left. `code(i, record_start)` writes child i's subtree and returns its code.
  template <typename Child>
  bool EmitRecord(Child&& child) {
    const std::size_t record = out_.size();
    out_.append(2, '\0');
    unsigned codes = 0;
    for (unsigned i = 0; i < 8 && error_.empty(); ++i) {
      const std::size_t mark = out_.size();
      const unsigned code = child(i);
      if (code == 3 && out_.size() == mark) continue;  // a subtree with nothing left
      codes |= code << (2 * i);
    }
    if (!error_.empty()) return false;
    if (codes == 0) {
      out_.resize(record);
      return false;
    }
    out_[record] = static_cast<char>(codes & 0xFF);
    out_[record + 1] = static_cast<char>(codes >> 8);
    ++cost_.nodes;
    return Within();
  }

  // A real node with children.
  bool EmitInner(const octomap::OcTreeNode* node, const Eigen::Vector3d& centre, double half,
                 int depth) {
    return EmitRecord([&](unsigned i) -> unsigned {
      if (!tree_.nodeChildExists(node, i)) return 0;
      const octomap::OcTreeNode* child = tree_.getNodeChild(node, i);
      const Eigen::Vector3d c = ChildCentre(centre, half, i);
      const double h = half / 2;
      const Relation rel = Classify(c, h);
      if (rel == kOutside) return 0;
      if (tree_.nodeHasChildren(child)) {
        const std::size_t mark = out_.size();
        if (!EmitInner(child, c, h, depth + 1)) out_.resize(mark);
        return 3;
      }
      const bool occupied = child->getLogOdds() >= threshold_;
      return Leaf(occupied, c, h, depth + 1, rel);
    });
  }

  // A leaf of `occupied` at centre/half: its code, or 3 after writing its split.
  unsigned Leaf(bool occupied, const Eigen::Vector3d& c, double h, int depth, Relation rel) {
    if (rel == kInside || 2 * h <= split_size_ * (1 + 1e-9) || depth >= kLeafDepth) {
      if (!Count(occupied, 2 * h)) return 0;
      return occupied ? 2 : 1;
    }
    const std::size_t mark = out_.size();
    if (!EmitSplit(occupied, c, h, depth)) out_.resize(mark);
    return 3;
  }

  // A leaf split into its 8 children, keeping those in the box.
  bool EmitSplit(bool occupied, const Eigen::Vector3d& centre, double half, int depth) {
    return EmitRecord([&](unsigned i) -> unsigned {
      const Eigen::Vector3d c = ChildCentre(centre, half, i);
      const Relation rel = Classify(c, half / 2);
      if (rel == kOutside) return 0;
      return Leaf(occupied, c, half / 2, depth + 1, rel);
    });
  }

  const octomap::OcTree& tree_;
  const planner::Box3 box_;
  const float threshold_;
  const MapCostLimits& limits_;
  const double res_;
  double split_size_ = 0.0;
  std::string out_;
  std::string error_;
  MapCost cost_;
};

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Boundary(const planner::Box3& workspace) {
  return workspace.isEmpty() ? 0.0 : workspace.sizes().minCoeff() / 20;
}

AdmittedMap Admit(DecodeResult decoded, const MapAdmission& admission, std::size_t heap_before,
                  std::chrono::steady_clock::time_point t0) {
  if (!decoded.ok()) {
    AdmittedMap out;
    out.error = std::move(decoded.error);
    out.cost.decode_bytes = decoded.estimated_tree_bytes;
    out.decode_seconds = SecondsSince(t0);
    return out;
  }
  AdmittedMap out =
      ClipToWorkspace(*decoded.map, admission.workspace, admission.occupancy_threshold,
                      Boundary(admission.workspace), admission.cost, decoded.estimated_tree_bytes);
  decoded.map.reset();  // the unclipped tree goes before anything downstream sees the map
  const std::size_t heap_after = HeapBytesInUse();
  if (out.ok() && heap_before != 0 && heap_after > heap_before) {
    out.cost.measured_bytes = heap_after - heap_before;
  }
  out.decode_seconds = SecondsSince(t0);
  return out;
}

}  // namespace

OccupancyMap EmptyMap(double resolution) {
  return OccupancyMap(std::make_shared<octomap::OcTree>(resolution), "OcTree");
}

// Under AddressSanitizer the heap is not glibc's: mallinfo2 would not count it.
#if defined(__SANITIZE_ADDRESS__)
#define DEFORMD_HEAP_IS_GLIBC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DEFORMD_HEAP_IS_GLIBC 0
#endif
#endif
#ifndef DEFORMD_HEAP_IS_GLIBC
#define DEFORMD_HEAP_IS_GLIBC 1
#endif

std::size_t HeapBytesInUse() {
#if DEFORMD_HEAP_IS_GLIBC && defined(__GLIBC__) && \
    (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
  return mallinfo2().uordblks;
#else
  return 0;
#endif
}

AdmittedMap ClipToWorkspace(const OccupancyMap& map, const planner::Box3& workspace,
                            double occupancy_threshold, double boundary,
                            const MapCostLimits& limits, std::size_t decode_bytes) {
  AdmittedMap out;
  out.cost.decode_bytes = decode_bytes;
  if (workspace.isEmpty() || !workspace.sizes().allFinite()) {
    out.error = "the workspace to clip the map to is empty";
    return out;
  }
  if (!(occupancy_threshold > 0.0 && occupancy_threshold < 1.0)) {
    out.error = "occupancy threshold " + Num(occupancy_threshold) + " out of range (0, 1)";
    return out;
  }
  Clipper clipper(map.octree(), workspace, occupancy_threshold, boundary, limits);
  const bool any = clipper.Run();
  out.cost = clipper.cost();
  out.cost.decode_bytes = decode_bytes;
  if (!clipper.error().empty()) {
    out.error = clipper.error();
    return out;
  }
  if (out.cost.occupied_volume > limits.max_occupied_volume) {
    out.error = "the map clipped to the workspace occupies " + Num(out.cost.occupied_volume) +
                " m^3, over the limit of " + Num(limits.max_occupied_volume) + " m^3";
    return out;
  }
  // The clipped tree (one node in 8 at most has children, each record is one node), and the
  // snapshot: its occupied intervals and boxes, and at worst a dilated copy of the tree.
  const std::size_t inner = out.cost.nodes - out.cost.occupied_leaves - out.cost.free_leaves;
  const std::size_t tree = EstimateTreeBytes(inner, out.cost.nodes - inner);
  const std::size_t snapshot = tree + out.cost.occupied_leaves * 64;
  out.cost.estimated_bytes = decode_bytes + tree + snapshot;
  if (out.cost.estimated_bytes > limits.max_memory_bytes) {
    out.error = "the map would take about " + Megabytes(out.cost.estimated_bytes) + " (decode " +
                Megabytes(decode_bytes) + ", clipped map " + Megabytes(tree) + ", snapshot " +
                Megabytes(snapshot) + "), over the limit of " + Megabytes(limits.max_memory_bytes);
    return out;
  }
  if (!any) {
    out.map.emplace(EmptyMap(map.resolution()));
    return out;
  }
  DecodeLimits decode;
  decode.max_bytes = clipper.bytes().size();
  decode.max_nodes = limits.max_nodes + 1;
  decode.max_tree_bytes = tree;
  decode.min_resolution = decode.max_resolution = map.resolution();
  DecodeResult clipped =
      DecodeOctomapMessage("OcTree", map.resolution(), true, clipper.bytes(), decode);
  if (!clipped.ok()) {
    out.error = "the map clipped to the workspace does not decode: " + clipped.error;
    return out;
  }
  out.map = std::move(clipped.map);
  return out;
}

AdmittedMap AdmitMessage(std::string_view id, double resolution, bool binary, std::string_view data,
                         const MapAdmission& admission) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t heap = HeapBytesInUse();
  DecodeLimits decode = admission.decode;
  decode.max_tree_bytes = std::min(decode.max_tree_bytes, admission.cost.max_memory_bytes);
  return Admit(DecodeOctomapMessage(id, resolution, binary, data, decode), admission, heap, t0);
}

AdmittedMap AdmitFile(std::string_view bytes, const MapAdmission& admission) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t heap = HeapBytesInUse();
  DecodeLimits decode = admission.decode;
  decode.max_tree_bytes = std::min(decode.max_tree_bytes, admission.cost.max_memory_bytes);
  return Admit(DecodeOctomapFile(bytes, decode), admission, heap, t0);
}

std::string EncodeSavedMap(const OccupancyMap& map) {
  if (map.num_nodes() == 0) {
    std::ostringstream s;
    s.precision(17);
    s << kEmptyMapHeader << map.resolution() << "\n";
    return s.str();
  }
  return EncodeOctomapBtFile(map);
}

AdmittedMap AdmitSavedMap(std::string_view bytes, const MapAdmission& admission) {
  if (bytes.substr(0, kEmptyMapHeader.size()) != kEmptyMapHeader) {
    return AdmitFile(bytes, admission);
  }
  AdmittedMap out;
  const std::string text(bytes.substr(kEmptyMapHeader.size()));
  char* end = nullptr;
  const double res = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || std::string_view(end) != "\n" ||
      !(res >= admission.decode.min_resolution && res <= admission.decode.max_resolution)) {
    out.error = "an empty saved map with a resolution out of range [" +
                Num(admission.decode.min_resolution) + ", " + Num(admission.decode.max_resolution) +
                "]";
    return out;
  }
  out.map.emplace(EmptyMap(res));
  return out;
}

}  // namespace deformd::perception
