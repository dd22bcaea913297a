#include "deformd/planner/library/checksum.h"

#include <gtest/gtest.h>

#include <string>

namespace deformd::planner {
namespace {

// Reference values of 64-bit FNV-1a (from its authors' test suite).
TEST(Fnv1a64Test, MatchesTheReferenceValues) {
  EXPECT_EQ(HashBytes(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(HashBytes("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(HashBytes("foobar"), 0x85944171f73967e8ULL);
}

TEST(Fnv1a64Test, IncrementalEqualsOneCall) {
  Fnv1a64 hash;
  hash.Update("foo");
  hash.Update("bar");
  EXPECT_EQ(hash.digest(), HashBytes("foobar"));
}

TEST(Fnv1a64Test, EverySingleFlippedByteChangesTheDigest) {
  std::string body(300, '\0');
  for (std::size_t i = 0; i < body.size(); ++i) body[i] = static_cast<char>(i * 7);
  const std::uint64_t intact = HashBytes(body);
  for (std::size_t i = 0; i < body.size(); ++i) {
    std::string damaged = body;
    damaged[i] = static_cast<char>(damaged[i] ^ 0x01);
    EXPECT_NE(HashBytes(damaged), intact) << "byte " << i;
  }
}

}  // namespace
}  // namespace deformd::planner
