// libFuzzer target: the deformation library loader (DeformationLibrary::Parse). The first byte
// picks raw bytes, or a body re-sealed behind the header of a real library (its lengths and
// checksums made to match), so that mutations reach the body's parser behind the checksums.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "deformd/planner/library/checksum.h"
#include "fuzz_common.h"
#include "fuzz_objects.h"

namespace {

const deformd::fuzz::FuzzObjects& Objects() {
  static const deformd::fuzz::FuzzObjects f = deformd::fuzz::MakeFuzzObjects();
  return f;
}

// The header of the library's file: everything before the body, whose last three fields are the
// body's length and checksum and the header's own checksum.
const std::string& Header() {
  static const std::string header = [] {
    const std::string file = Objects().library->Serialize();
    const std::size_t start = deformd::fuzz::LibraryBodyStart(file);
    if (start == 0) std::terminate();
    return file.substr(0, start);
  }();
  return header;
}

}  // namespace

// The library is built before the first input, outside the per-input timeout.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Objects();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) {
    std::string file = Header();
    const std::size_t start = file.size();
    deformd::fuzz::PutU64(file, start - 24, bytes.size());
    deformd::fuzz::PutU64(file, start - 16, deformd::planner::HashBytes(bytes));
    deformd::fuzz::PutU64(file, start - 8,
                          deformd::planner::HashBytes(std::string_view(file).substr(0, start - 8)));
    bytes = file + bytes;
  }
  try {
    const auto library =
        deformd::planner::DeformationLibrary::Parse(bytes, "fuzz", Objects().model);
    (void)library.Serialize();
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
