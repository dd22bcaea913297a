// A workspace roadmap (DESIGN.md §5): the roadmap over a cell's placement bounds grown once with no
// map, every node and edge checked in an empty world so that each holds the cells it sweeps. A map
// it has never seen is then applied to it as a change from the empty map (the dynamic roadmaps of
// Leven & Hutchinson 2002 and Murray et al. 2016), and only what a search asks for is checked.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/world.h"

namespace deformd::planner {

// The empty world at a map's leaf size: nothing is occupied anywhere. A shape still leaves the
// workspace bounds as it does in any map (RoadmapPlanner checks those itself).
class EmptyWorld final : public CollisionChecker {
 public:
  // @throws std::invalid_argument when `resolution` is not a finite length > 0.
  EmptyWorld(double resolution, std::uint64_t version);
  bool InCollision(std::uint64_t, const Shape&, const Pose&) const override { return false; }
  double resolution() const override { return resolution_; }
  std::uint64_t version() const override { return version_; }

 private:
  double resolution_;
  std::uint64_t version_;
};

// How far to grow: until the roadmap holds `target_nodes` nodes, or its MemoryEstimate() reaches
// `max_memory_bytes` (0: no bound), or `max_rounds` growth rounds (§4.3) ran.
struct WorkspaceGrowth {
  std::size_t target_nodes = 20000;
  std::size_t max_memory_bytes = 0;
  std::size_t max_rounds = 100000;
};

struct WorkspaceGrowthProgress {
  std::size_t rounds = 0, nodes = 0, edges = 0;
  std::size_t target_nodes = 0;
  double seconds = 0.0;
};

struct WorkspaceGrowthSummary {
  std::size_t rounds = 0, nodes = 0, edges = 0;
  std::size_t free_nodes = 0, free_edges = 0;
  // Blocked whatever the map: a configuration leaves the workspace, or a deformation path
  // cannot be walked.
  std::size_t broken_nodes = 0, broken_edges = 0;
  std::size_t nodes_evicted = 0;  // to stay within the memory bound.
  std::size_t checks = 0;
  std::size_t memory_bytes = 0;  // MemoryEstimate().total() at the end.
  double seconds = 0.0;
};

// Grows `roadmap` in the empty world (EmptyWorld at its resolution and map version) round by round
// and checks every item after each round, so that every node and edge is free with its cells or
// broken; `progress` (may be empty) is called after each round. The roadmap ends within
// growth.max_memory_bytes (what served least is evicted when a round passed it).
WorkspaceGrowthSummary GrowWorkspaceRoadmap(
    RoadmapPlanner& roadmap, const WorkspaceGrowth& growth,
    const std::function<void(const WorkspaceGrowthProgress&)>& progress = {});

// What the library's deformations and edges are: its model's parameters, every deformation's m
// and x, every edge's ends. A workspace roadmap is bound to it.
std::uint64_t LibraryContentHash(const DeformationLibrary& library);

// What a workspace roadmap file says about itself (the text saved as the roadmap file's map).
struct WorkspaceRoadmapInfo {
  std::uint32_t version = 0;       // of this header.
  std::uint64_t library_hash = 0;  // LibraryContentHash of the library it was grown for.
  std::string source;              // what it was grown for (e.g. the scenario file), for people.
  double resolution = 0.0;         // m, the leaf size of the maps it serves.
  double grow_seconds = 0.0;
};

// True when `map` (the map text of a roadmap file) is a workspace roadmap's header.
bool IsWorkspaceRoadmapText(std::string_view map);

// Writes a roadmap grown by GrowWorkspaceRoadmap to `path` (the roadmap file: versioned,
// checksummed, written atomically), its map text saying it is a workspace roadmap grown with no
// map, for `library` (its hash), with `source` and the growth time. @throws std::runtime_error
// naming the cause.
void SaveWorkspaceRoadmap(const RoadmapPlanner& roadmap, const DeformationLibrary& library,
                          const std::string& path, const std::string& source, double grow_seconds);

// Loads a workspace roadmap for `library` and `bounds`; *info (when given) says what the file says.
// @throws std::runtime_error "workspace roadmap PATH refused: ..." when the file is missing,
// truncated, corrupt, of another format version, not a workspace roadmap, grown for another
// library (another hash) or other placement bounds.
std::unique_ptr<RoadmapPlanner> LoadWorkspaceRoadmap(const std::string& path,
                                                     const DeformationLibrary& library,
                                                     const PlacementBounds& bounds,
                                                     const RoadmapOptions& options,
                                                     WorkspaceRoadmapInfo* info = nullptr);

}  // namespace deformd::planner
