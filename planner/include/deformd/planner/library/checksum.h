// Hashes the deformation library uses: the hash of a model's parameter text (which object a
// library belongs to) and the checksum over a library file's body (whether it is intact).
#pragma once

#include <cstdint>
#include <string_view>

namespace deformd::planner {

// 64-bit FNV-1a (Fowler, Noll, Vo). Each step is a bijection of the running state, so any single
// changed byte changes the result: what a file checksum needs. Not cryptographic.
class Fnv1a64 {
 public:
  static constexpr std::uint64_t kOffsetBasis = 0xcbf29ce484222325ULL;
  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;

  void Update(std::string_view bytes);
  std::uint64_t digest() const { return state_; }

 private:
  std::uint64_t state_ = kOffsetBasis;
};

// FNV-1a 64 of `bytes` in one call.
std::uint64_t HashBytes(std::string_view bytes);

}  // namespace deformd::planner
