// The workspace roadmap: grown with no map, saved in the roadmap file with a header in place of its
// map, loaded only for the library and bounds it was grown for.
#include "deformd/planner/roadmap/workspace_roadmap.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "../byte_codec.h"
#include "deformd/planner/library/checksum.h"
#include "local_planner.h"

namespace deformd::planner {
namespace {

constexpr std::string_view kHeaderMark = "deformd workspace roadmap ";
constexpr std::uint32_t kHeaderVersion = 1;
constexpr std::string_view kNoMapLine = "grown with no map: every item checked in an empty world";

std::string Hex(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// The header's fields, one "key value" line each, after the mark and the no-map line.
WorkspaceRoadmapInfo ParseHeader(std::string_view text, const std::string& path) {
  auto fail = [&](const std::string& why) {
    return std::runtime_error("workspace roadmap " + path + " refused: " + why);
  };
  std::istringstream in{std::string(text)};
  std::string line;
  WorkspaceRoadmapInfo info;
  if (!std::getline(in, line) || line.rfind(kHeaderMark, 0) != 0) {
    throw fail(
        "it is a roadmap saved with a map, not a workspace roadmap (grow one with "
        "'deformctl precompute --scenario')");
  }
  try {
    info.version = static_cast<std::uint32_t>(std::stoul(line.substr(kHeaderMark.size())));
  } catch (const std::exception&) {
    throw fail("its header has no version");
  }
  if (info.version != kHeaderVersion) {
    throw fail("header version " + std::to_string(info.version) + ", this deformd reads " +
               std::to_string(kHeaderVersion));
  }
  if (!std::getline(in, line) || line != kNoMapLine) throw fail("its header does not say no map");
  bool have_hash = false, have_resolution = false;
  while (std::getline(in, line)) {
    const std::size_t space = line.find(' ');
    const std::string key = line.substr(0, space);
    const std::string value = space == std::string::npos ? "" : line.substr(space + 1);
    try {
      if (key == "library_hash") {
        info.library_hash = std::stoull(value, nullptr, 16);
        have_hash = true;
      } else if (key == "resolution") {
        info.resolution = std::stod(value);
        have_resolution = true;
      } else if (key == "grow_seconds") {
        info.grow_seconds = std::stod(value);
      } else if (key == "source") {
        info.source = value;
      }
    } catch (const std::exception&) {
      throw fail("its header's " + key + " '" + value + "' is not a number");
    }
  }
  if (!have_hash || !have_resolution) throw fail("its header lacks library_hash or resolution");
  return info;
}

}  // namespace

EmptyWorld::EmptyWorld(double resolution, std::uint64_t version)
    : resolution_(resolution), version_(version) {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw std::invalid_argument("the empty world needs a leaf size > 0, got " +
                                std::to_string(resolution));
  }
}

bool RoadmapPlanner::GrowRound(const CollisionChecker& checker, const WorkBudget& budget) {
  query_nodes_added_ = query_edges_added_ = 0;
  return Grow(checker, budget, total_collision_checks());
}

std::size_t RoadmapPlanner::SettleUnchecked(const CollisionChecker& checker) {
  std::size_t settled = 0;
  for (std::uint32_t n = 0; n < graph_->num_nodes(); ++n) {
    if (graph_->node(n).state != CheckState::kUnchecked) continue;
    CheckNode(n, checker);
    ++settled;
  }
  for (std::uint32_t e = 0; e < graph_->num_edges(); ++e) {
    if (graph_->edge(e).state != CheckState::kUnchecked) continue;
    CheckEdge(e, checker);
    ++settled;
  }
  local_->ForgetHalfChecks();  // what they hold is in the items' cells now.
  return settled;
}

WorkspaceGrowthSummary GrowWorkspaceRoadmap(
    RoadmapPlanner& roadmap, const WorkspaceGrowth& growth,
    const std::function<void(const WorkspaceGrowthProgress&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const EmptyWorld empty(roadmap.map_resolution(), roadmap.map_version());
  const std::size_t checks0 = roadmap.total_collision_checks();
  WorkBudget budget;
  budget.max_collision_checks = std::numeric_limits<std::size_t>::max();
  budget.max_nodes = std::max<std::size_t>(growth.target_nodes, 1);
  budget.max_new_nodes = budget.max_new_edges = std::numeric_limits<std::size_t>::max();
  WorkspaceGrowthSummary summary;
  constexpr std::size_t kIdleRounds = 64;
  std::size_t idle = 0;
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  while (summary.rounds < growth.max_rounds && roadmap.num_nodes() < growth.target_nodes) {
    if (growth.max_memory_bytes > 0 &&
        roadmap.MemoryEstimate().total() >= growth.max_memory_bytes) {
      break;
    }
    const std::size_t before = roadmap.num_nodes();
    roadmap.GrowRound(empty, budget);
    roadmap.SettleUnchecked(empty);
    ++summary.rounds;
    if (progress) {
      progress({summary.rounds, roadmap.num_nodes(), roadmap.num_edges(), growth.target_nodes,
                seconds()});
    }
    // A round draws one deformation, which may fit nowhere: stop only when many in a row do not.
    idle = roadmap.num_nodes() == before ? idle + 1 : 0;
    if (idle >= kIdleRounds) break;
  }
  if (growth.max_memory_bytes > 0) {
    summary.nodes_evicted = roadmap.EnforceLimits(roadmap.num_nodes(), growth.max_memory_bytes);
  }
  summary.nodes = roadmap.num_nodes();
  summary.edges = roadmap.num_edges();
  using State = RoadmapPlanner::CheckState;
  for (const auto& n : roadmap.nodes()) {
    (n.state == State::kFree ? summary.free_nodes : summary.broken_nodes) += 1;
  }
  for (const auto& e : roadmap.edges()) {
    (e.state == State::kFree ? summary.free_edges : summary.broken_edges) += 1;
  }
  summary.checks = roadmap.total_collision_checks() - checks0;
  summary.memory_bytes = roadmap.MemoryEstimate().total();
  summary.seconds = seconds();
  return summary;
}

std::uint64_t LibraryContentHash(const DeformationLibrary& library) {
  library_detail::ByteWriter w;
  w.Text(library.model().ParameterText());
  w.U64(library.num_deformations());
  w.U64(library.num_edges());
  for (const Deformation& d : library.deformations()) {
    w.Vector(d.m);
    w.Vector(d.x);
  }
  for (const DeformationEdge& e : library.edges()) {
    w.U32(e.a);
    w.U32(e.b);
  }
  return HashBytes(w.bytes());
}

bool IsWorkspaceRoadmapText(std::string_view map) { return map.rfind(kHeaderMark, 0) == 0; }

void SaveWorkspaceRoadmap(const RoadmapPlanner& roadmap, const DeformationLibrary& library,
                          const std::string& path, const std::string& source, double grow_seconds) {
  std::ostringstream header;
  header << kHeaderMark << kHeaderVersion << "\n"
         << kNoMapLine << "\n"
         << "library_hash " << Hex(LibraryContentHash(library)) << "\n"
         << "resolution " << std::setprecision(17) << roadmap.map_resolution() << "\n"
         << "grow_seconds " << std::setprecision(6) << grow_seconds << "\n"
         << "source " << source << "\n";
  roadmap.Save(path, header.str());
}

std::unique_ptr<RoadmapPlanner> LoadWorkspaceRoadmap(const std::string& path,
                                                     const DeformationLibrary& library,
                                                     const PlacementBounds& bounds,
                                                     const RoadmapOptions& options,
                                                     WorkspaceRoadmapInfo* info) {
  std::string map;
  std::unique_ptr<RoadmapPlanner> roadmap;
  try {
    roadmap = RoadmapPlanner::Load(path, library, bounds, options, &map);
  } catch (const std::exception& e) {
    // "roadmap PATH: why" from the roadmap file's loader.
    const std::string what = e.what();
    const std::string prefix = "roadmap " + path + ": ";
    throw std::runtime_error("workspace roadmap " + path + " refused: " +
                             (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
  const WorkspaceRoadmapInfo header = ParseHeader(map, path);
  const std::uint64_t have = LibraryContentHash(library);
  if (header.library_hash != have) {
    throw std::runtime_error("workspace roadmap " + path +
                             " refused: grown for another deformation library (library hash " +
                             Hex(header.library_hash) + ", the loaded library's is " + Hex(have) +
                             "); grow it again with 'deformctl precompute --scenario'");
  }
  if (std::abs(header.resolution - roadmap->map_resolution()) > 1e-12) {
    throw std::runtime_error("workspace roadmap " + path + " refused: its header's resolution " +
                             std::to_string(header.resolution) + " m is not its roadmap's");
  }
  if (info) *info = header;
  return roadmap;
}

}  // namespace deformd::planner
