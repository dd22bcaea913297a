#include "deformd/perception/octomap_decoder.h"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "deformd/perception/world_snapshot.h"

namespace deformd::perception {
namespace {

const std::string kGeb079 = DEFORMD_DATA_DIR "/octomap/geb079.bt";

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t DataStart(const std::string& bt) { return bt.find("\ndata\n") + 6; }

// The reference: what the plain OctoMap API reports for a tree.
MapStats ReferenceStats(const octomap::OcTree& tree) {
  MapStats stats;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    ++stats.num_occupied_leaves;
    const double s = it.getSize();
    stats.occupied_volume += s * s * s;
    const octomap::point3d c = it.getCoordinate();
    stats.occupied_bounds.extend(Eigen::Vector3d(c.x() - s / 2, c.y() - s / 2, c.z() - s / 2));
    stats.occupied_bounds.extend(Eigen::Vector3d(c.x() + s / 2, c.y() + s / 2, c.z() + s / 2));
  }
  return stats;
}

void ExpectSameStats(const MapStats& a, const MapStats& b) {
  EXPECT_EQ(a.num_occupied_leaves, b.num_occupied_leaves);
  EXPECT_NEAR(a.occupied_volume, b.occupied_volume, 1e-9 * b.occupied_volume);
  // A bound is OctoMap's single-precision centre (point3d) less a double half size: both sides
  // compute it the same way, so they agree to rounding of the sum alone.
  constexpr double kBounds = 1e-9;
  const Eigen::IOFormat exact(17);
  EXPECT_TRUE(a.occupied_bounds.min().isApprox(b.occupied_bounds.min(), kBounds))
      << a.occupied_bounds.min().transpose().format(exact) << " vs "
      << b.occupied_bounds.min().transpose().format(exact);
  EXPECT_TRUE(a.occupied_bounds.max().isApprox(b.occupied_bounds.max(), kBounds))
      << a.occupied_bounds.max().transpose().format(exact) << " vs "
      << b.occupied_bounds.max().transpose().format(exact);
}

TEST(OctomapDecoder, DecodesGeb079AsOctomapDoes) {
  octomap::OcTree reference(0.1);
  ASSERT_TRUE(reference.readBinary(kGeb079));
  const DecodeResult decoded = ReadOctomapFile(kGeb079);
  ASSERT_TRUE(decoded.ok()) << decoded.error;
  EXPECT_EQ(decoded.map->id(), "OcTree");
  EXPECT_DOUBLE_EQ(decoded.map->resolution(), 0.08);
  EXPECT_EQ(decoded.map->num_nodes(), reference.size());
  EXPECT_EQ(decoded.map->num_nodes(), 532566u);  // the file header's size field
  const MapStats stats = ComputeMapStats(*decoded.map);
  const MapStats expected = ReferenceStats(reference);
  ExpectSameStats(stats, expected);
  EXPECT_GT(stats.num_occupied_leaves, 0u);
  EXPECT_GT(stats.num_free_leaves, 0u);
  // The figures cross-checked by hand with a separate OctoMap program (see the report).
  std::cout << "geb079: occupied leaves " << stats.num_occupied_leaves << ", volume "
            << stats.occupied_volume << " m^3, bounds [" << stats.occupied_bounds.min().transpose()
            << "] .. [" << stats.occupied_bounds.max().transpose() << "]\n";
}

TEST(OctomapDecoder, DecodesBinaryMessageAsOctomapMsgsWritesIt) {
  octomap::OcTree reference(0.1);
  ASSERT_TRUE(reference.readBinary(kGeb079));
  std::ostringstream out;
  reference.writeBinaryData(out);  // what octomap_msgs::binaryMapToMsg puts in `data`
  const DecodeResult decoded = DecodeOctomapMessage("OcTree", 0.08, true, out.str());
  ASSERT_TRUE(decoded.ok()) << decoded.error;
  ExpectSameStats(ComputeMapStats(*decoded.map), ReferenceStats(reference));
  EXPECT_EQ(EncodeOctomapBinary(*decoded.map), out.str());
}

TEST(OctomapDecoder, DecodesFullMessageAndOtFile) {
  octomap::OcTree reference(0.1);
  ASSERT_TRUE(reference.readBinary(kGeb079));
  std::ostringstream data;
  reference.writeData(data);  // octomap_msgs::fullMapToMsg
  const DecodeResult message = DecodeOctomapMessage("OcTree", 0.08, false, data.str());
  ASSERT_TRUE(message.ok()) << message.error;
  ExpectSameStats(ComputeMapStats(*message.map), ReferenceStats(reference));

  std::ostringstream file;
  ASSERT_TRUE(reference.write(file));  // an .ot file
  const DecodeResult ot = DecodeOctomapFile(file.str());
  ASSERT_TRUE(ot.ok()) << ot.error;
  ExpectSameStats(ComputeMapStats(*ot.map), ReferenceStats(reference));
}

TEST(OctomapDecoder, DecodesColorAndStampedFullTrees) {
  octomap::ColorOcTree color(0.05);
  octomap::OcTreeStamped stamped(0.05);
  octomap::OcTree plain(0.05);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 500; ++i) {
    const octomap::point3d p(u(rng), u(rng), u(rng));
    const bool occupied = i % 3 != 0;
    color.updateNode(p, occupied)->setColor(10, 20, 30);
    stamped.updateNode(p, occupied);
    plain.updateNode(p, occupied);
  }
  const MapStats expected = ReferenceStats(plain);
  std::ostringstream color_data, stamped_data;
  color.writeData(color_data);
  stamped.writeData(stamped_data);
  const DecodeResult c = DecodeOctomapMessage("ColorOcTree", 0.05, false, color_data.str());
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_EQ(c.map->id(), "ColorOcTree");
  ExpectSameStats(ComputeMapStats(*c.map), expected);
  const DecodeResult s = DecodeOctomapMessage("OcTreeStamped", 0.05, false, stamped_data.str());
  ASSERT_TRUE(s.ok()) << s.error;
  ExpectSameStats(ComputeMapStats(*s.map), expected);
}

// Each bad input has its own message, and the snapshot in force before it stays in force.
TEST(OctomapDecoder, RejectsBadInputsAndKeepsThePreviousSnapshot) {
  const std::string bt = ReadBytes(kGeb079);
  const std::size_t data_start = DataStart(bt);
  const std::string data = bt.substr(data_start);
  octomap::OcTree reference(0.1);
  ASSERT_TRUE(reference.readBinary(kGeb079));
  std::ostringstream full_out;
  reference.writeData(full_out);
  const std::string full = full_out.str();

  WorldState state;
  ASSERT_TRUE(state.UpdateFromFile(kGeb079).accepted);
  const std::shared_ptr<const WorldSnapshot> before = state.current();
  ASSERT_EQ(before->version(), 1u);

  auto with_header_line = [&](const std::string& from, const std::string& to) {
    std::string s = bt;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  auto line_of = [&](const std::string& text) {
    return 1 +
           std::count(bt.begin(), bt.begin() + static_cast<std::ptrdiff_t>(bt.find(text)), '\n');
  };
  auto flip = [](std::string s, std::size_t byte, int bit) {
    s[byte] = static_cast<char>(s[byte] ^ (1 << bit));
    return s;
  };
  std::string nan_full = full;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan_full[5 * 7], &nan, sizeof nan);  // the log-odds of the 8th node
  std::string too_deep;
  for (int i = 0; i < 17; ++i) too_deep += std::string("\x03\x00", 2);  // child 0 has children

  struct Case {
    std::string name;
    bool file;  // a .bt/.ot file, else a message payload
    std::string id;
    double resolution;
    bool binary;
    std::string bytes;
    std::string expected;
    DecodeLimits limits = {};
  };
  const double nan_res = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases = {
      {"empty message", false, "OcTree", 0.08, true, "", "empty data"},
      {"empty file", true, "", 0, true, "", "empty file"},
      {"truncated in the first line", true, "", 0, true, bt.substr(0, 20),
       "not an OctoMap file: no complete first line"},
      {"truncated in the header", true, "", 0, true, bt.substr(0, data_start - 3),
       "truncated at byte " + std::to_string(data_start - 3) + ": the header ends without"},
      {"truncated after 1001 data bytes", true, "", 0, true, bt.substr(0, data_start + 1001),
       "header claims 532566 nodes but the 1001 data bytes can hold at most 4005"},
      {"truncated at 3/4 of the file", true, "", 0, true, bt.substr(0, bt.size() * 3 / 4),
       "truncated at byte " + std::to_string(bt.size() * 3 / 4)},
      {"message truncated at 1 byte", false, "OcTree", 0.08, true, data.substr(0, 1),
       "truncated at byte 1: the node at byte 0 (depth 0) needs 2 bytes"},
      {"message truncated at 100000 bytes", false, "OcTree", 0.08, true, data.substr(0, 100000),
       "truncated at byte 100000"},
      {"full message truncated mid-node", false, "OcTree", 0.08, false, full.substr(0, 12),
       "truncated at byte 12: the node at byte 10 (depth 2) needs 5 bytes"},
      {"bit flip in the id", true, "", 0, true, flip(bt, bt.find("id OcTree") + 8, 0),
       "unknown id 'OcTred'"},
      {"bit flip in the size field", true, "", 0, true, flip(bt, bt.find("size 5") + 5, 7),
       "is not a node count"},
      {"bit flip in the first line", true, "", 0, true, flip(bt, 2, 5), "not an OctoMap file"},
      {"bit flip turns a subtree into a leaf", false, "OcTree", 0.08, true,
       flip(data, 0, (data[0] & 3) == 3 ? 0 : 2), "trailing bytes after the tree ends at byte"},
      {"NaN log-odds in a full message", false, "OcTree", 0.08, false, nan_full,
       "the node at byte 35 has a log-odds value that is not a finite number"},
      {"deeper than 16 levels", false, "OcTree", 0.1, true, too_deep,
       "has children deeper than the maximum depth 16"},
      {"inner node without children", false, "OcTree", 0.1, true, std::string("\x03\0\0\0", 4),
       "the node at byte 2 (depth 1) is marked as having children but has none"},
      {"wrong binary id", false, "ColorOcTreeX", 0.08, true, data,
       "unknown id 'ColorOcTreeX' for a binary OctoMap (expected OcTree)"},
      {"unknown full id", false, "Foo", 0.08, false, full,
       "unknown id 'Foo' (expected OcTree, ColorOcTree or OcTreeStamped)"},
      {"counting tree id", false, "CountingOcTree", 0.08, false, full,
       "unknown id 'CountingOcTree'"},
      {"resolution 0", false, "OcTree", 0.0, true, data, "resolution 0 out of range [0.0001, 100]"},
      {"negative resolution", false, "OcTree", -0.08, true, data,
       "resolution -0.08 out of range [0.0001, 100]"},
      {"NaN resolution", false, "OcTree", nan_res, true, data, "out of range [0.0001, 100]"},
      {"absurdly small resolution", false, "OcTree", 1e-300, true, data,
       "resolution 1e-300 out of range [0.0001, 100]"},
      {"negative resolution in a file", true, "", 0, true, with_header_line("res 0.08", "res -1"),
       "resolution -1 out of range [0.0001, 100]"},
      {"resolution not a number", true, "", 0, true, with_header_line("res 0.08", "res 0.0x"),
       "line " + std::to_string(line_of("res 0.08")) + ": res '0.0x' is not a number"},
      {"size claims more nodes than the data can hold", true, "", 0, true,
       with_header_line("size 532566", "size 99999999"),
       "header claims 99999999 nodes but the " + std::to_string(data.size()) +
           " data bytes can hold at most"},
      {"size claims one node more", true, "", 0, true,
       with_header_line("size 532566", "size 532567"),
       "header claims 532567 nodes but the data holds 532566"},
      {"unknown header field", true, "", 0, true, with_header_line("size 532566", "sise 532566"),
       "line " + std::to_string(line_of("size 532566")) + " (byte " +
           std::to_string(bt.find("size 532566")) + "): unknown header field 'sise'"},
      {"trailing bytes", false, "OcTree", 0.08, true, data + "xy",
       "2 trailing bytes after the tree ends at byte " + std::to_string(data.size())},
      {"file over the byte limit", true, "", 0, true, bt,
       "file of " + std::to_string(bt.size()) + " bytes is over the limit of 100000 bytes",
       DecodeLimits{100000, 50'000'000, 16, 1e-4, 100}},
      {"message over the byte limit", false, "OcTree", 0.08, true, data,
       "map data of " + std::to_string(data.size()) + " bytes is over the limit of 1000 bytes",
       DecodeLimits{1000, 50'000'000, 16, 1e-4, 100}},
      {"deeper than a configured depth", false, "OcTree", 0.08, true, data,
       "children deeper than the maximum depth 10",
       DecodeLimits{std::size_t{1} << 30, 50'000'000, 10, 1e-4, 100}},
      {"more nodes than the node limit", false, "OcTree", 0.08, true, data,
       "the tree holds more than the limit of 100000 nodes",
       DecodeLimits{std::size_t{1} << 30, 100'000, 16, 1e-4, 100}},
  };
  std::set<std::string> messages;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const DecodeResult result =
        c.file ? DecodeOctomapFile(c.bytes, c.limits)
               : DecodeOctomapMessage(c.id, c.resolution, c.binary, c.bytes, c.limits);
    ASSERT_FALSE(result.ok());
    EXPECT_NE(result.error.find(c.expected), std::string::npos) << result.error;
    EXPECT_TRUE(messages.insert(result.error).second)
        << "same message as another case: " << result.error;
    // Through the world state: refused, and the map in force is still geb079's.
    const bool default_limits = c.limits.max_bytes == DecodeLimits{}.max_bytes &&
                                c.limits.max_depth == DecodeLimits{}.max_depth &&
                                c.limits.max_nodes == DecodeLimits{}.max_nodes;
    WorldState limited(SnapshotOptions{}, c.limits);
    if (!default_limits) {
      ASSERT_TRUE(limited.UpdateMap(*before->map()).accepted);
    }
    WorldState& target = default_limits ? state : limited;
    const std::shared_ptr<const WorldSnapshot> in_force = target.current();
    if (!c.file) {
      const WorldState::UpdateResult update =
          target.UpdateFromMessage(c.id, c.resolution, c.binary, c.bytes);
      EXPECT_FALSE(update.accepted);
      EXPECT_EQ(update.version, 1u);
    } else {
      const std::string path = ::testing::TempDir() + "/bad_input.bt";
      std::ofstream(path, std::ios::binary) << c.bytes;
      const WorldState::UpdateResult update = target.UpdateFromFile(path);
      EXPECT_FALSE(update.accepted);
      EXPECT_NE(update.error.find(c.expected), std::string::npos) << update.error;
      EXPECT_EQ(update.version, 1u);
    }
    EXPECT_EQ(target.current(), in_force);
    EXPECT_EQ(state.current(), before);
  }
  EXPECT_EQ(messages.size(), cases.size()) << "every bad input has its own message";
  const WorldState::UpdateResult missing = state.UpdateFromFile("/nonexistent/map.bt");
  EXPECT_FALSE(missing.accepted);
  EXPECT_NE(missing.error.find("/nonexistent/map.bt: cannot read"), std::string::npos);
  EXPECT_EQ(state.current(), before);
}

// 10,000 mutations of the real map (truncations, bit flips, byte insertions; a third each, in
// three tests so each stays short): every decode yields a whole map or an error, never a crash.
enum class Mutation { kTruncate, kFlipBits, kInsertByte };

void MutateAndDecode(Mutation kind, int count, std::uint64_t seed) {
  const std::string bt = ReadBytes(kGeb079);
  std::mt19937_64 rng(seed);
  std::string m;
  m.reserve(bt.size() + 1);  // one buffer for all mutations: no page faults per copy
  int accepted = 0, rejected = 0;
  for (int i = 0; i < count; ++i) {
    m.assign(bt);
    std::uniform_int_distribution<std::size_t> at(0, m.size() - 1);
    switch (kind) {
      case Mutation::kTruncate:
        m.resize(at(rng));
        break;
      case Mutation::kFlipBits: {  // one bit; two flips that cancel in the node count make a valid
                                   // map, decoded in full
        const std::size_t b = at(rng);
        m[b] = static_cast<char>(m[b] ^ (1 << (rng() % 8)));
        break;
      }
      case Mutation::kInsertByte:
        m.insert(m.begin() + static_cast<std::ptrdiff_t>(at(rng)), static_cast<char>(rng() % 256));
        break;
    }
    const DecodeResult r = DecodeOctomapFile(m);
    if (r.ok()) {
      ++accepted;
      ASSERT_TRUE(r.error.empty());
      ASSERT_EQ(r.map->num_nodes(), r.map->octree().size());
    } else {
      ++rejected;
      ASSERT_FALSE(r.error.empty());
    }
  }
  std::cout << accepted << " decoded, " << rejected << " rejected\n";
  EXPECT_EQ(accepted + rejected, count);
}

TEST(OctomapDecoder, SurvivesTruncationsOfTheRealMap) {
  MutateAndDecode(Mutation::kTruncate, 3334, 1);
}
TEST(OctomapDecoder, SurvivesBitFlipsInTheRealMap) {
  MutateAndDecode(Mutation::kFlipBits, 3333, 2);
}
TEST(OctomapDecoder, SurvivesByteInsertionsIntoTheRealMap) {
  MutateAndDecode(Mutation::kInsertByte, 3333, 3);
}

}  // namespace
}  // namespace deformd::perception
