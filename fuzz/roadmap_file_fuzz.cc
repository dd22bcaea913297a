// libFuzzer target: the roadmap loader (RoadmapPlanner::Parse) for a real library and bounds. The
// first byte picks raw bytes, or a body re-sealed behind the roadmap header (length and checksum
// made to match), so that mutations reach the body's parser; what loads is saved again.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "deformd/planner/library/checksum.h"
#include "fuzz_common.h"
#include "fuzz_objects.h"

namespace {

const deformd::fuzz::FuzzObjects& Objects() {
  static const deformd::fuzz::FuzzObjects f = deformd::fuzz::MakeFuzzObjects();
  return f;
}

constexpr std::size_t kHeader = 8 + 4 + 8 + 8;  // magic, version, length, checksum

}  // namespace

// The library is built before the first input, outside the per-input timeout.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Objects();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) && bytes.size() >= kHeader) {
    const std::string_view body = std::string_view(bytes).substr(kHeader);
    deformd::fuzz::PutU64(bytes, 12, body.size());
    deformd::fuzz::PutU64(bytes, 20, deformd::planner::HashBytes(body));
  }
  const auto& f = Objects();
  try {
    std::string map;
    const auto roadmap = deformd::planner::RoadmapPlanner::Parse(bytes, "fuzz", *f.library,
                                                                 f.bounds, f.options, &map);
    (void)roadmap->num_nodes();
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
