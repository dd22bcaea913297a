// What the fuzz targets share: a little-endian field patcher, so a target can re-seal a mutated
// file body with its length and checksum and reach the parser behind the checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "deformd/planner/library/checksum.h"

namespace deformd::fuzz {

inline void PutU64(std::string& bytes, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) bytes[at + i] = static_cast<char>(v >> (8 * i));
}

// Where the body of a library file starts: its header ends with the body's length, the body's
// checksum and the header's checksum. 0 when `file` is no library file.
inline std::size_t LibraryBodyStart(const std::string& file) {
  for (std::size_t start = 32; start < file.size(); ++start) {
    std::uint64_t length = 0;
    for (int i = 0; i < 8; ++i) {
      length |= std::uint64_t{static_cast<unsigned char>(file[start - 24 + i])} << (8 * i);
    }
    if (length == file.size() - start) return start;
  }
  return 0;
}

}  // namespace deformd::fuzz
