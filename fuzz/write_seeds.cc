// Writes the seed corpora of the fuzz targets into <dir>/<target>/: OctoMap files and payloads
// (geb079 and small trees), a library file and its body, a roadmap file and its body. Run by the
// build (deploy/fuzz.sh, the fuzz tests) so no binary corpus is committed.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "deformd/perception/map_intake.h"
#include "deformd/perception/octomap_decoder.h"
#include "fuzz_common.h"
#include "fuzz_objects.h"

namespace fs = std::filesystem;

namespace {

void Write(const fs::path& dir, const std::string& name, char mode, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary);
  out.put(mode);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: deformd_fuzz_seeds OUT_DIR GEB079_BT\n";
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path maps = out / "octomap_decoder";
  const std::string bt = Read(argv[2]);
  Write(maps, "geb079.bt", 0, bt);
  const deformd::perception::DecodeResult geb = deformd::perception::DecodeOctomapFile(bt);
  if (!geb.ok()) {
    std::cerr << "deformd_fuzz_seeds: " << argv[2] << ": " << geb.error << "\n";
    return 1;
  }
  const std::string payload = deformd::perception::EncodeOctomapBinary(*geb.map);
  Write(maps, "geb079.payload", 1, payload.substr(0, std::min<std::size_t>(payload.size(), 4096)));
  Write(maps, "all_occupied", 1, std::string("\xAA\xAA", 2));
  Write(maps, "far_block", 1, std::string("\x03\x00\x03\x00\x03\x00\x03\x00\x02\x00", 10));
  std::string full;  // a full (writeData) tree: a root with one free child
  const float lo = -2.0f, hi = 3.5f;
  full.append(reinterpret_cast<const char*>(&hi), 4);
  full.push_back(1);
  full.append(reinterpret_cast<const char*>(&lo), 4);
  full.push_back(0);
  Write(maps, "full_small", 2, full);
  Write(maps, "saved_empty", 4, "# deformd empty map, res 0.05\n");

  const deformd::fuzz::FuzzObjects f = deformd::fuzz::MakeFuzzObjects();
  const std::string library = f.library->Serialize();
  Write(out / "library_file", "library", 0, library);
  Write(out / "library_file", "library_body", 1,
        library.substr(deformd::fuzz::LibraryBodyStart(library)));
  const fs::path tmp = out / "roadmap.tmp";
  const std::string roadmap = deformd::fuzz::MakeRoadmapFile(f, tmp.string());
  fs::remove(tmp);
  Write(out / "roadmap_file", "roadmap", 0, roadmap);
  Write(out / "roadmap_file", "roadmap_resealed", 1, roadmap);
  Write(out / "plan_request", "zeros", 0, std::string(64, '\0'));
  Write(out / "plan_request", "ones", 0, std::string(256, '\x01'));
  std::cout << "deformd_fuzz_seeds: corpora in " << out << " (library " << library.size()
            << " bytes, roadmap " << roadmap.size() << " bytes)\n";
  return 0;
}
