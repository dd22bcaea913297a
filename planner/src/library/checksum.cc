#include "deformd/planner/library/checksum.h"

namespace deformd::planner {

void Fnv1a64::Update(std::string_view bytes) {
  std::uint64_t h = state_;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= kPrime;
  }
  state_ = h;
}

std::uint64_t HashBytes(std::string_view bytes) {
  Fnv1a64 hash;
  hash.Update(bytes);
  return hash.digest();
}

}  // namespace deformd::planner
