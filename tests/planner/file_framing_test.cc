// The framing that the library and roadmap files share: its exact bytes (what files already on
// disk hold) and a refusal for each way a file can be damaged.
#include "file_framing.h"

#include <gtest/gtest.h>

#include <string>

namespace deformd::planner::library_detail {
namespace {

using namespace std::string_literals;

constexpr FileFraming kPlain{"DEFORMDR", 1, 5, /*header_checksum=*/false};
constexpr FileFraming kWithHeader{"DEFORMDL", 1, 2, /*header_checksum=*/true};

// Written out by hand from the layout: mark, u32 version, fields, u64 length, u64 FNV-1a of the
// body, [u64 FNV-1a of every byte before it], body; every number little-endian.
const std::string kPlainFile =
    "DEFORMDR"
    "\x05\x00\x00\x00"
    "\x03\x00\x00\x00\x00\x00\x00\x00"
    "\x20\xf4\x26\x80\x19\xaa\xf4\xbf"
    "xyz"s;
const std::string kHeaderFile =
    "DEFORMDL"
    "\x02\x00\x00\x00"
    "\x01\x02"
    "\x03\x00\x00\x00\x00\x00\x00\x00"
    "\x20\xf4\x26\x80\x19\xaa\xf4\xbf"
    "\x52\xaf\x24\x05\x20\xb3\x00\x06"
    "xyz"s;

// Reads the two field bytes of kHeaderFile; `consistent` is what it then answers.
ReadFields TwoBytes(bool consistent = true) {
  return [consistent](std::uint32_t, ByteReader& r) {
    r.U8();
    r.U8();
    return consistent;
  };
}

FrameFault FaultOf(const FileFraming& framing, const std::string& bytes,
                   const ReadFields& fields = {}) {
  try {
    UnframeFile(framing, bytes, fields);
  } catch (const FrameError& e) {
    return e.fault;
  }
  ADD_FAILURE() << "no FrameError";
  return FrameFault::kNoMark;
}

TEST(FileFramingTest, WritesTheBytesOfTheDocumentedLayout) {
  EXPECT_EQ(FrameFile(kPlain, 5, {}, "xyz"), kPlainFile);
  EXPECT_EQ(FrameFile(kWithHeader, 2, "\x01\x02", "xyz"), kHeaderFile);
}

TEST(FileFramingTest, ReadsBackTheVersionAndTheBody) {
  const Unframed plain = UnframeFile(kPlain, kPlainFile);
  EXPECT_EQ(plain.version, 5u);
  EXPECT_EQ(plain.body, "xyz");
  const Unframed with_header = UnframeFile(kWithHeader, kHeaderFile, TwoBytes());
  EXPECT_EQ(with_header.version, 2u);
  EXPECT_EQ(with_header.body, "xyz");
}

TEST(FileFramingTest, RefusesEachDamageWithItsOwnFault) {
  EXPECT_EQ(FaultOf(kPlain, "DEFO"), FrameFault::kShortMark);
  EXPECT_EQ(FaultOf(kPlain, "hello"), FrameFault::kNoMark);
  EXPECT_EQ(FaultOf(kPlain, "hello, world"), FrameFault::kNoMark);
  std::string newer = kPlainFile;
  newer[8] = 6;
  EXPECT_EQ(FaultOf(kPlain, newer), FrameFault::kVersion);
  std::string zero = kPlainFile;
  zero[8] = 0;
  EXPECT_EQ(FaultOf(kPlain, zero), FrameFault::kVersion);
  EXPECT_EQ(FaultOf(kPlain, kPlainFile.substr(0, 14)), FrameFault::kHeaderTruncated);
  EXPECT_EQ(FaultOf(kWithHeader, kHeaderFile.substr(0, 35), TwoBytes()),
            FrameFault::kHeaderTruncated);
  std::string field = kHeaderFile;
  field[13] = 7;
  EXPECT_EQ(FaultOf(kWithHeader, field, TwoBytes()), FrameFault::kHeaderCorrupt);
  EXPECT_EQ(FaultOf(kWithHeader, kHeaderFile, TwoBytes(false)), FrameFault::kHeaderCorrupt);
  EXPECT_EQ(FaultOf(kPlain, kPlainFile.substr(0, kPlainFile.size() - 1)), FrameFault::kBodyShort);
  EXPECT_EQ(FaultOf(kPlain, kPlainFile + "!"), FrameFault::kBodyLong);
  std::string flipped = kPlainFile;
  flipped.back() = 'Z';
  EXPECT_EQ(FaultOf(kPlain, flipped), FrameFault::kBodyCorrupt);
}

TEST(FileFramingTest, SaysHowShortTheBodyIsAndWhichChecksumsDiffer) {
  try {
    UnframeFile(kPlain, kPlainFile.substr(0, kPlainFile.size() - 2));
    FAIL() << "a short body was accepted";
  } catch (const FrameError& e) {
    EXPECT_EQ(e.have, 1u);
    EXPECT_EQ(e.want, 3u);
  }
  std::string flipped = kPlainFile;
  flipped.back() = 'Z';
  try {
    UnframeFile(kPlain, flipped);
    FAIL() << "a flipped body was accepted";
  } catch (const FrameError& e) {
    EXPECT_EQ(e.want, 0xbff4aa198026f420ULL);  // the checksum the header holds.
    EXPECT_NE(e.have, e.want);
  }
}

}  // namespace
}  // namespace deformd::planner::library_detail
