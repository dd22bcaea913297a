// The framing that every deformd data file shares: an 8-byte mark, a format version, the file's
// own header fields, the body's length and checksum, an optional checksum over the header, then
// the body. Private to planner/: the deformation library and roadmap files frame their bodies
// with it, and each words its own messages from the FrameError it raises.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "byte_codec.h"

namespace deformd::planner::library_detail {

// What tells one kind of framed file from another.
struct FileFraming {
  std::string_view mark;  // the file's first bytes (8 of them for every deformd file).
  std::uint32_t oldest_version = 1;
  std::uint32_t newest_version = 1;
  // Whether a checksum over every byte before it (mark to body checksum) closes the header.
  bool header_checksum = false;
};

// Why a file's framing is refused.
enum class FrameFault {
  kShortMark,        // fewer bytes than the mark, and those bytes are the mark's start.
  kNoMark,           // the file does not open with the mark.
  kVersion,          // a version outside [oldest_version, newest_version]: `have`.
  kHeaderTruncated,  // the file ends inside its header.
  kHeaderCorrupt,    // the header checksum does not match, or its fields are inconsistent.
  kBodyShort,        // the body has `have` of its `want` bytes.
  kBodyLong,         // the body has `have` bytes, `want` were written.
  kBodyCorrupt,      // the body's checksum is `have`, the header says `want`.
};

struct FrameError : std::runtime_error {
  FrameError(FrameFault f, std::uint64_t h, std::uint64_t w, const std::string& detail)
      : std::runtime_error(detail), fault(f), have(h), want(w) {}
  FrameFault fault;
  std::uint64_t have = 0;  // what the file has (bytes, a version or a checksum, as above).
  std::uint64_t want = 0;  // what its header says it should have.
};

// The whole file:
//   mark | u32 version | fields | u64 body length | u64 body FNV-1a |
//   [u64 FNV-1a of every byte before it, when framing.header_checksum] | body
// `fields` are the file's own header fields, already encoded (ByteWriter).
std::string FrameFile(const FileFraming& framing, std::uint32_t version, std::string_view fields,
                      std::string_view body);

struct Unframed {
  std::uint32_t version = 0;
  std::string_view body;  // a view into the bytes given to UnframeFile.
};

// Reads the fields of a header of `version` from `reader`; returns false when they are
// inconsistent with each other (a corrupt header). Running out of bytes throws OutOfBytes.
using ReadFields = std::function<bool(std::uint32_t version, ByteReader& reader)>;

// Checks the framing of `bytes` in file order (mark, version, fields, header checksum, body
// length, body checksum) and returns the version and the body, whose checksum then matches.
// @throws FrameError at the first fault; `detail` is the byte reader's message for
// kHeaderTruncated.
Unframed UnframeFile(const FileFraming& framing, std::string_view bytes,
                     const ReadFields& read_fields = {});

}  // namespace deformd::planner::library_detail
