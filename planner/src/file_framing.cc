#include "file_framing.h"

#include "deformd/planner/library/checksum.h"

namespace deformd::planner::library_detail {

std::string FrameFile(const FileFraming& framing, std::uint32_t version, std::string_view fields,
                      std::string_view body) {
  ByteWriter file;
  file.bytes().reserve(framing.mark.size() + 4 + fields.size() + 24 + body.size());
  file.bytes().append(framing.mark.data(), framing.mark.size());
  file.U32(version);
  file.bytes().append(fields.data(), fields.size());
  file.U64(body.size());
  file.U64(HashBytes(body));
  if (framing.header_checksum) file.U64(HashBytes(file.bytes()));
  file.bytes().append(body.data(), body.size());
  return std::move(file.bytes());
}

Unframed UnframeFile(const FileFraming& framing, std::string_view bytes,
                     const ReadFields& read_fields) {
  const std::size_t mark = framing.mark.size();
  if (bytes.size() < mark) {
    const bool start = bytes == framing.mark.substr(0, bytes.size());
    throw FrameError(start ? FrameFault::kShortMark : FrameFault::kNoMark, bytes.size(), mark,
                     "no mark");
  }
  if (bytes.substr(0, mark) != framing.mark) {
    throw FrameError(FrameFault::kNoMark, bytes.size(), mark, "no mark");
  }
  Unframed out;
  std::uint64_t length = 0, checksum = 0;
  ByteReader r(bytes.substr(mark));
  try {
    out.version = r.U32();
    if (out.version < framing.oldest_version || out.version > framing.newest_version) {
      throw FrameError(FrameFault::kVersion, out.version, framing.newest_version, "version");
    }
    const bool fields_ok = !read_fields || read_fields(out.version, r);
    length = r.U64();
    checksum = r.U64();
    if (framing.header_checksum) {
      const std::size_t checked = mark + r.position();
      const std::uint64_t header_checksum = r.U64();
      if (header_checksum != HashBytes(bytes.substr(0, checked)) || !fields_ok) {
        throw FrameError(FrameFault::kHeaderCorrupt, header_checksum, 0, "header checksum");
      }
    } else if (!fields_ok) {
      throw FrameError(FrameFault::kHeaderCorrupt, 0, 0, "header fields");
    }
  } catch (const OutOfBytes& e) {
    throw FrameError(FrameFault::kHeaderTruncated, bytes.size(), 0, e.what());
  }
  out.body = bytes.substr(mark + r.position());
  if (out.body.size() < length) {
    throw FrameError(FrameFault::kBodyShort, out.body.size(), length, "body length");
  }
  if (out.body.size() > length) {
    throw FrameError(FrameFault::kBodyLong, out.body.size(), length, "body length");
  }
  const std::uint64_t have = HashBytes(out.body);
  if (have != checksum) throw FrameError(FrameFault::kBodyCorrupt, have, checksum, "checksum");
  return out;
}

}  // namespace deformd::planner::library_detail
