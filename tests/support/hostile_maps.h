// OctoMap binary trees a hostile peer on the domain may send, as octomap_msgs data: what
// hostile_map_test checks one by one and bench/soak_bench mixes into a long run of real maps.
// Each is a tree's bytes in OcTree's binary layout (two bytes of child codes per inner node:
// 00 unknown, 01 free leaf, 10 occupied leaf, 11 inner node), root first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "octomap_msgs/msg/Octomap.h"

namespace deformd::testing {

/// A root whose 8 children are occupied leaves: the whole tree's cube (655 m at 0.01 m) occupied.
inline std::string EightOccupiedRootChildren() { return std::string("\xAA\xAA", 2); }

/// A root with no children: the root alone, one leaf the size of the tree.
inline std::string RootAlone() { return std::string(2, '\0'); }

/// Five records, each the first child of the previous: one occupied 20.48 m cube (2^11 leaves of
/// 0.01 m) at the tree's far corner, 327 m from a workspace around the origin.
inline std::string FarBlock() {
  std::string s;
  for (int i = 0; i < 4; ++i) s += std::string("\x03\x00", 2);
  return s + std::string("\x02\x00", 2);
}

/// 49,493,961 nodes, all free, in 12.4 MB: levels 0..7 complete, then 3.79 million of the depth-8
/// nodes split into 8 free leaves.
inline std::string FortyNineMillionFreeNodes() {
  std::string s;
  std::size_t left = 3'790'000;
  struct Gen {
    std::string& s;
    std::size_t& left;
    void Node(int depth) {
      if (depth == 7) {
        unsigned codes = 0;
        int split = 0;
        for (unsigned i = 0; i < 8; ++i) {
          const bool inner = left > 0;
          if (inner) --left, ++split;
          codes |= (inner ? 3u : 1u) << (2 * i);
        }
        s += static_cast<char>(codes & 0xFF);
        s += static_cast<char>(codes >> 8);
        for (int i = 0; i < split; ++i) s += std::string("\x55\x55", 2);
        return;
      }
      s += std::string("\xFF\xFF", 2);
      for (int i = 0; i < 8; ++i) Node(depth + 1);
    }
  };
  Gen{s, left}.Node(0);
  return s;
}

/// `bytes` bytes drawn by `seed`: no tree at all, as line noise or a wrong topic type gives.
inline std::string RandomBytes(std::size_t bytes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::string s(bytes, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xFF);
  return s;
}

/// The first half of `tree`: a map cut in the middle of its tree.
inline std::string Truncated(const std::string& tree) { return tree.substr(0, tree.size() / 2); }

/// `bytes` as a binary OcTree message of leaf size `resolution` (m).
inline octomap_msgs::msg::Octomap BinaryMapMessage(const std::string& bytes, double resolution) {
  octomap_msgs::msg::Octomap m;
  m.header().frame_id("map");
  m.binary(true);
  m.id("OcTree");
  m.resolution(resolution);
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

}  // namespace deformd::testing
