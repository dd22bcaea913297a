#include "deformd/perception/octomap_decoder.h"

#include <octomap/OcTree.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <system_error>

#include "deformd/planner/check.h"

namespace deformd::perception {
namespace {

constexpr int kOctomapMaxDepth = 16;
constexpr std::string_view kBinaryFileHeader = "# Octomap OcTree binary file";
constexpr std::string_view kFullFileHeader = "# Octomap OcTree file";

// An istream source over memory we own, so the OctoMap reader consumes our validated bytes
// without a copy.
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::string_view bytes) {
    char* begin = const_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }
};

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Megabytes(std::size_t bytes) {
  std::ostringstream s;
  s.precision(bytes < (std::size_t{10} << 20) ? 2 : 0);
  s << std::fixed << static_cast<double>(bytes) / (1 << 20) << " MB";
  return s.str();
}

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string CheckLimits(const DecodeLimits& limits) {
  if (limits.max_depth < 1 || limits.max_depth > kOctomapMaxDepth) {
    return "decode limit max_depth " + std::to_string(limits.max_depth) + " out of range [1, 16]";
  }
  if (!(limits.min_resolution > 0.0) || !(limits.min_resolution <= limits.max_resolution) ||
      !std::isfinite(limits.max_resolution)) {
    return "decode limits: resolution range [" + Num(limits.min_resolution) + ", " +
           Num(limits.max_resolution) + "] is not a positive finite interval";
  }
  return {};
}

std::string CheckResolution(double resolution, const DecodeLimits& limits) {
  if (resolution >= limits.min_resolution && resolution <= limits.max_resolution) return {};
  return "resolution " + Num(resolution) + " out of range [" + Num(limits.min_resolution) + ", " +
         Num(limits.max_resolution) + "]";
}

// Bytes per node of the full (writeData) format: the node value, then one byte of child flags.
// Returns 0 for ids we do not read.
std::size_t FullValueBytes(std::string_view id) {
  if (id == "OcTree" || id == "OcTreeStamped") return sizeof(float);  // log-odds only
  if (id == "ColorOcTree") return sizeof(float) + 3;                  // log-odds, r, g, b
  return 0;
}

// The occupancy trees AbstractOcTree::createTree knows in OctoMap 1.9 (CountingOcTree is not
// registered there, and holds counts, not occupancy).
std::string UnknownIdMessage(std::string_view id) {
  return "unknown id '" + std::string(id) + "' (expected OcTree, ColorOcTree or OcTreeStamped)";
}

// Outcome of a structural walk of an encoded tree.
struct Walk {
  std::string error;
  std::size_t num_nodes = 0;
  std::size_t num_inner = 0;  // nodes with children
};

// Per byte of the binary encoding (4 children of 2 bits): how many children exist, and which have
// children of their own (bit i for child i).
struct BinaryByteTable {
  std::array<unsigned char, 256> known{};
  std::array<unsigned char, 256> inner{};
  BinaryByteTable() {
    for (unsigned b = 0; b < 256; ++b) {
      for (unsigned i = 0; i < 4; ++i) {
        const unsigned code = (b >> (2 * i)) & 3u;
        if (code != 0) ++known[b];
        if (code == 3) inner[b] = static_cast<unsigned char>(inner[b] | (1u << i));
      }
    }
  }
};
const BinaryByteTable kBinaryTable;

// Walks a pre-order encoding with an explicit stack bounded by the tree depth (OctoMap recurses
// once per level, so an unchecked stream of nested nodes would exhaust the call stack).
// `read_node(depth, pos, walk)` checks the node record at `pos`, advances `pos`, and returns the
// bit mask of children whose records follow (-1 on error, with walk.error set).
template <typename ReadNode>
Walk WalkPreorder(std::string_view data, std::size_t base, ReadNode&& read_node) {
  Walk walk;
  struct Frame {
    unsigned pending;  // children whose records are still to be read, one bit each
    int depth;
  };
  std::array<Frame, kOctomapMaxDepth + 1> stack{};
  int top = -1;
  std::size_t pos = 0;
  auto read = [&](int depth) {
    const int children = read_node(depth, pos, walk);
    if (children < 0) return false;
    stack[++top] = Frame{static_cast<unsigned>(children), depth};
    return true;
  };
  if (!read(0)) return walk;
  while (top >= 0) {
    Frame& frame = stack[top];
    if (frame.pending == 0) {
      --top;
      continue;
    }
    frame.pending &= frame.pending - 1;  // children are read in order 0..7
    if (!read(frame.depth + 1)) return walk;
  }
  if (pos != data.size()) {
    walk.error = std::to_string(data.size() - pos) +
                 " trailing bytes after the tree ends at byte " + std::to_string(base + pos);
  }
  return walk;
}

std::string NodeAt(std::size_t byte, int depth) {
  return "the node at byte " + std::to_string(byte) + " (depth " + std::to_string(depth) + ")";
}

// The writeBinaryData encoding: per node 2 bytes, 2 bits per child (00 unknown, 01 free,
// 10 occupied, 11 has children; bit 2i is the low bit of child i), checked without allocating.
// `base` is the offset of `data` in the caller's byte stream, for messages.
Walk WalkBinary(std::string_view data, int max_depth, std::size_t max_nodes, std::size_t base) {
  if (data.empty()) {
    Walk walk;
    walk.error = "empty data: a binary OctoMap holds at least its root node (2 bytes)";
    return walk;
  }
  Walk walk = WalkPreorder(data, base, [&](int depth, std::size_t& pos, Walk& w) -> int {
    if (data.size() - pos < 2) {
      w.error = "truncated at byte " + std::to_string(base + data.size()) + ": " +
                NodeAt(base + pos, depth) + " needs 2 bytes";
      return -1;
    }
    const unsigned char b0 = static_cast<unsigned char>(data[pos]);
    const unsigned char b1 = static_cast<unsigned char>(data[pos + 1]);
    w.num_nodes += kBinaryTable.known[b0] + kBinaryTable.known[b1];
    const unsigned inner = kBinaryTable.inner[b0] | (kBinaryTable.inner[b1] << 4);
    if ((b0 | b1) == 0 && depth > 0) {
      w.error = NodeAt(base + pos, depth) + " is marked as having children but has none";
      return -1;
    }
    if (inner != 0 && depth + 1 >= max_depth) {
      w.error = NodeAt(base + pos, depth) + " has children deeper than the maximum depth " +
                std::to_string(max_depth);
      return -1;
    }
    if (w.num_nodes >= max_nodes) {
      w.error = "the tree holds more than the limit of " + std::to_string(max_nodes) + " nodes";
      return -1;
    }
    if ((b0 | b1) == 0) {  // the root, without children (checked above for deeper nodes)
      w.error =
          "the tree is its root node alone, whose occupancy a binary OctoMap does not carry (it "
          "keeps each node's state in its parent): the map says nothing";
      return -1;
    }
    ++w.num_inner;
    pos += 2;
    return static_cast<int>(inner);
  });
  if (walk.error.empty()) ++walk.num_nodes;  // the root
  return walk;
}

// The writeData encoding: per node `value_bytes` of value (the first 4 a float log-odds), then
// one byte with a bit per existing child. When `out` is set, appends the stream re-encoded as an
// OcTree (log-odds only), which drops ColorOcTree's colour bytes.
Walk WalkFull(std::string_view data, std::size_t value_bytes, int max_depth, std::size_t max_nodes,
              std::size_t base, std::string* out) {
  const std::size_t record = value_bytes + 1;
  if (data.empty()) {
    Walk walk;
    walk.error = "empty data: a full OctoMap holds at least its root node (" +
                 std::to_string(record) + " bytes)";
    return walk;
  }
  return WalkPreorder(data, base, [&](int depth, std::size_t& pos, Walk& w) -> int {
    if (data.size() - pos < record) {
      w.error = "truncated at byte " + std::to_string(base + data.size()) + ": " +
                NodeAt(base + pos, depth) + " needs " + std::to_string(record) + " bytes";
      return -1;
    }
    float log_odds = 0.0f;
    std::memcpy(&log_odds, data.data() + pos, sizeof(float));
    if (!std::isfinite(log_odds)) {
      w.error = "the node at byte " + std::to_string(base + pos) +
                " has a log-odds value that is not a finite number";
      return -1;
    }
    const unsigned children = static_cast<unsigned char>(data[pos + value_bytes]);
    if (children != 0 && depth >= max_depth) {
      w.error = NodeAt(base + pos, depth) + " has children deeper than the maximum depth " +
                std::to_string(max_depth);
      return -1;
    }
    if (out) {
      out->append(data.data() + pos, sizeof(float));
      out->push_back(static_cast<char>(children));
    }
    if (children != 0) ++w.num_inner;
    if (++w.num_nodes > max_nodes) {
      w.error = "the tree holds more than the limit of " + std::to_string(max_nodes) + " nodes";
      return -1;
    }
    pos += record;
    return static_cast<int>(children);
  });
}

// The decode shared by messages and files. `expected_nodes` is a file header's size field.
DecodeResult DecodeChecked(std::string_view id, double resolution, bool binary,
                           std::string_view data, const DecodeLimits& limits, std::size_t base,
                           std::optional<std::uint64_t> expected_nodes,
                           std::chrono::steady_clock::time_point t0) {
  DecodeResult result;
  auto fail = [&](std::string message) {
    result.error = std::move(message);
    result.decode_seconds = SecondsSince(t0);
    return result;
  };
  if (std::string e = CheckLimits(limits); !e.empty()) return fail(e);
  if (data.size() > limits.max_bytes) {
    return fail("map data of " + std::to_string(data.size()) + " bytes is over the limit of " +
                std::to_string(limits.max_bytes) + " bytes");
  }
  if (std::string e = CheckResolution(resolution, limits); !e.empty()) return fail(e);

  std::size_t value_bytes = 0;
  if (binary) {
    // octomap_msgs reads a binary ColorOcTree payload as occupancy bits too.
    if (id != "OcTree" && id != "ColorOcTree") {
      if (id.empty()) return fail("empty id: a binary OctoMap carries id 'OcTree'");
      return fail("unknown id '" + std::string(id) + "' for a binary OctoMap (expected OcTree)");
    }
  } else {
    value_bytes = FullValueBytes(id);
    if (value_bytes == 0) return fail(UnknownIdMessage(id));
  }

  if (expected_nodes) {
    // A binary node record of 2 bytes announces at most 8 nodes; a full record is one node.
    const std::uint64_t most =
        binary ? 1 + 4 * static_cast<std::uint64_t>(data.size()) : data.size() / (value_bytes + 1);
    if (*expected_nodes > most) {
      return fail("header claims " + std::to_string(*expected_nodes) + " nodes but the " +
                  std::to_string(data.size()) + " data bytes can hold at most " +
                  std::to_string(most));
    }
  }

  std::string transcoded;
  const bool transcode = !binary && value_bytes != sizeof(float);
  Walk walk = binary ? WalkBinary(data, limits.max_depth, limits.max_nodes, base)
                     : WalkFull(data, value_bytes, limits.max_depth, limits.max_nodes, base,
                                transcode ? &transcoded : nullptr);
  if (!walk.error.empty()) return fail(walk.error);
  if (expected_nodes && *expected_nodes != walk.num_nodes) {
    return fail("header claims " + std::to_string(*expected_nodes) + " nodes but the data holds " +
                std::to_string(walk.num_nodes));
  }
  result.estimated_tree_bytes = EstimateTreeBytes(walk.num_inner, walk.num_nodes - walk.num_inner);
  if (result.estimated_tree_bytes > limits.max_tree_bytes) {
    return fail("decoding the map would take about " + Megabytes(result.estimated_tree_bytes) +
                " (" + std::to_string(walk.num_nodes) + " nodes), over the limit of " +
                Megabytes(limits.max_tree_bytes));
  }

  // The stream is known good: hand it to the OctoMap library.
  auto tree = std::make_shared<octomap::OcTree>(resolution);
  MemoryBuffer buffer(transcode ? std::string_view(transcoded) : data);
  std::istream in(&buffer);
  if (binary) {
    tree->readBinaryData(in);
  } else {
    tree->readData(in);
    // writeData stores inner values as written; collision queries descend only where an inner
    // node's value (the maximum over its children) says something is occupied.
    tree->updateInnerOccupancy();
  }
  if (!in || tree->size() != walk.num_nodes) {
    return fail("OctoMap read " + std::to_string(tree->size()) + " nodes of a stream that holds " +
                std::to_string(walk.num_nodes));
  }
  result.map.emplace(std::move(tree), std::string(id));
  result.decode_seconds = SecondsSince(t0);
  return result;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

}  // namespace

std::size_t EstimateTreeBytes(std::size_t inner, std::size_t leaves) {
  constexpr std::size_t kChunk = 16;  // malloc's header and rounding per allocation
  constexpr std::size_t kNode = sizeof(octomap::OcTreeNode) + kChunk;
  constexpr std::size_t kChildren = 8 * sizeof(void*) + kChunk;
  return sizeof(octomap::OcTree) + (inner + leaves) * kNode + inner * kChildren;
}

OccupancyMap::OccupancyMap(std::shared_ptr<const octomap::OcTree> tree, std::string id)
    : tree_(std::move(tree)), id_(std::move(id)) {
  DEFORMD_REQUIRE(tree_, "OccupancyMap: null tree");
}

double OccupancyMap::resolution() const { return tree_->getResolution(); }

std::size_t OccupancyMap::num_nodes() const { return tree_->size(); }

MapStats ComputeMapStats(const OccupancyMap& map, double occupancy_threshold) {
  DEFORMD_REQUIRE(occupancy_threshold > 0.0 && occupancy_threshold < 1.0,
                  "occupancy threshold " + Num(occupancy_threshold) + " out of range (0, 1)");
  const float threshold = octomap::logodds(occupancy_threshold);
  MapStats stats;
  const octomap::OcTree& tree = map.octree();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (it->getLogOdds() < threshold) {
      ++stats.num_free_leaves;
      continue;
    }
    ++stats.num_occupied_leaves;
    const double size = it.getSize();
    stats.occupied_volume += size * size * size;
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3d center(c.x(), c.y(), c.z());
    stats.occupied_bounds.extend(center - Eigen::Vector3d::Constant(size / 2));
    stats.occupied_bounds.extend(center + Eigen::Vector3d::Constant(size / 2));
  }
  return stats;
}

DecodeResult DecodeOctomapMessage(std::string_view id, double resolution, bool binary,
                                  std::string_view data, const DecodeLimits& limits) {
  return DecodeChecked(id, resolution, binary, data, limits, 0, std::nullopt,
                       std::chrono::steady_clock::now());
}

DecodeResult DecodeOctomapFile(std::string_view bytes, const DecodeLimits& limits) {
  const auto t0 = std::chrono::steady_clock::now();
  auto fail = [&](std::string message) {
    DecodeResult result;
    result.error = std::move(message);
    result.decode_seconds = SecondsSince(t0);
    return result;
  };
  if (std::string e = CheckLimits(limits); !e.empty()) return fail(e);
  if (bytes.size() > limits.max_bytes) {
    return fail("file of " + std::to_string(bytes.size()) + " bytes is over the limit of " +
                std::to_string(limits.max_bytes) + " bytes");
  }
  if (bytes.empty()) return fail("empty file: not an OctoMap");

  // Header, as AbstractOcTree::write / OcTree::writeBinary write it: a fixed first line, then
  // `# comment`, `id`, `size`, `res` lines, and `data`, after which the tree follows.
  std::size_t pos = 0;
  int line_number = 0;
  bool binary = false;
  std::string id;
  std::optional<std::uint64_t> size;
  std::optional<double> resolution;
  bool have_data = false;
  while (pos < bytes.size()) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) break;
    const std::string_view line = Trim(bytes.substr(pos, eol - pos));
    const std::size_t line_start = pos;
    pos = eol + 1;
    ++line_number;
    if (line_number == 1) {
      if (line.substr(0, kBinaryFileHeader.size()) == kBinaryFileHeader) {
        binary = true;
      } else if (line.substr(0, kFullFileHeader.size()) == kFullFileHeader) {
        binary = false;
      } else {
        return fail("not an OctoMap file: the first line must be '" +
                    std::string(kBinaryFileHeader) + "' or '" + std::string(kFullFileHeader) + "'");
      }
      continue;
    }
    if (line.empty() || line.front() == '#') continue;
    const std::size_t space = line.find_first_of(" \t");
    const std::string_view key = line.substr(0, space);
    const std::string_view value =
        space == std::string_view::npos ? std::string_view() : Trim(line.substr(space));
    if (key == "data") {
      have_data = true;
      break;
    }
    if (key == "id") {
      if (value.empty()) return fail("line " + std::to_string(line_number) + ": empty id");
      id = std::string(value);
    } else if (key == "size") {
      std::uint64_t n = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
      if (ec != std::errc() || end != value.data() + value.size() || value.empty()) {
        return fail("line " + std::to_string(line_number) + ": size '" + std::string(value) +
                    "' is not a node count");
      }
      size = n;
    } else if (key == "res") {
      const std::string text(value);
      char* end = nullptr;
      const double r = std::strtod(text.c_str(), &end);
      if (text.empty() || end != text.c_str() + text.size()) {
        return fail("line " + std::to_string(line_number) + ": res '" + text + "' is not a number");
      }
      resolution = r;
    } else {
      return fail("line " + std::to_string(line_number) + " (byte " + std::to_string(line_start) +
                  "): unknown header field '" + std::string(key) + "'");
    }
  }
  if (line_number == 0) return fail("not an OctoMap file: no complete first line");
  if (!have_data) {
    return fail("truncated at byte " + std::to_string(bytes.size()) +
                ": the header ends without a 'data' line");
  }
  if (id.empty()) {
    if (!binary) return fail("the header has no 'id' line");
    id = "OcTree";  // .bt files before OctoMap 1.4 carry no id; OcTree::readBinary assumes it.
  }
  if (!resolution) return fail("the header has no 'res' line");
  if (!size) return fail("the header has no 'size' line");
  if (*size == 0) {
    return fail("the header says the tree has 0 nodes: an OctoMap has at least its root");
  }
  return DecodeChecked(id, *resolution, binary, bytes.substr(pos), limits, pos, size, t0);
}

DecodeResult ReadOctomapFile(const std::string& path, const DecodeLimits& limits) {
  const auto t0 = std::chrono::steady_clock::now();
  auto fail = [&](std::string message) {
    DecodeResult result;
    result.error = path + ": " + message;
    result.decode_seconds = SecondsSince(t0);
    return result;
  };
  std::error_code ec;
  const std::uintmax_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return fail("cannot read: " + ec.message());
  if (file_size > limits.max_bytes) {
    return fail("file of " + std::to_string(file_size) + " bytes is over the limit of " +
                std::to_string(limits.max_bytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open for reading");
  std::string bytes(static_cast<std::size_t>(file_size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.gcount() != static_cast<std::streamsize>(bytes.size())) {
    return fail("could read only " + std::to_string(in.gcount()) + " of " +
                std::to_string(file_size) + " bytes");
  }
  DecodeResult result = DecodeOctomapFile(bytes, limits);
  if (!result.ok()) result.error = path + ": " + result.error;
  result.decode_seconds = SecondsSince(t0);
  return result;
}

std::string EncodeOctomapBinary(const OccupancyMap& map) {
  // writeBinaryData's bytes, without the "Writing N nodes to output stream..." it prints.
  std::ostringstream out;
  if (map.octree().getRoot() != nullptr) {
    map.octree().writeBinaryNode(out, map.octree().getRoot());
  }
  return out.str();
}

std::string EncodeOctomapBtFile(const OccupancyMap& map) {
  // writeBinaryConst's file, written here: the library's writeBinaryConst and writeBinaryData
  // also print "Writing N nodes to output stream... done." on stderr, into the saver's log.
  std::ostringstream out;
  out << "# Octomap OcTree binary file\n"
      << "# (feel free to add / change comments, but leave the first line as it is!)\n#\n"
      << "id " << map.octree().getTreeType() << "\n"
      << "size " << map.octree().size() << "\n"
      << "res " << map.octree().getResolution() << "\n"
      << "data\n";
  if (map.octree().getRoot() != nullptr) {
    map.octree().writeBinaryNode(out, map.octree().getRoot());
  }
  return out.str();
}

void WriteOctomapBtFile(const OccupancyMap& map, const std::string& path) {
  const std::string bytes = EncodeOctomapBtFile(map);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write the OctoMap file '" + path + "'");
}

}  // namespace deformd::perception
