// The library and roadmap the file-loader fuzz targets and their seed writer share: the §5.1
// plate with a small library, a roadmap grown for it in a world with one box, and the bounds
// both are made for. Deterministic: the same bytes on every run.
#pragma once

#include <memory>
#include <string>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/world.h"

namespace deformd::fuzz {

struct FuzzObjects {
  std::shared_ptr<const planner::ElasticModel> model;
  std::unique_ptr<planner::DeformationLibrary> library;
  planner::PlacementBounds bounds;
  planner::RoadmapOptions options;
  double resolution = 0.02;
};

// A world of one box (in W), version 1.
class BoxWorld : public planner::CollisionChecker {
 public:
  bool InCollision(std::uint64_t, const planner::Shape& shape,
                   const planner::Pose& X_WO) const override {
    const planner::Box3 box(Eigen::Vector3d(-0.1, -0.1, 0.0), Eigen::Vector3d(0.1, 0.1, 0.3));
    for (const auto& p : shape.samples) {
      if (box.contains(X_WO * p)) return true;
    }
    return false;
  }
  double resolution() const override { return 0.02; }
  std::uint64_t version() const override { return 1; }
};

inline FuzzObjects MakeFuzzObjects() {
  FuzzObjects f;
  f.model = planner::MakeModel(planner::PaperSteelPlate());
  planner::LibraryBuildOptions o;
  o.samples = 10;
  o.neighbors = 3;
  f.library = std::make_unique<planner::DeformationLibrary>(planner::BuildLibrary(f.model, o));
  f.bounds.workspace =
      planner::Box3(Eigen::Vector3d(-1.0, -1.0, -0.5), Eigen::Vector3d(1.0, 1.0, 1.5));
  f.bounds.origin = planner::Box3(Eigen::Vector3d(-0.5, -0.5, 0.3), Eigen::Vector3d(0.5, 0.5, 0.8));
  f.options.placements_per_deformation = 3;
  f.options.neighbors = 4;
  f.options.enhancement_nodes = 4;
  return f;
}

// The bytes of a roadmap grown for `f` by one query in BoxWorld, with a map blob.
inline std::string MakeRoadmapFile(const FuzzObjects& f, const std::string& path) {
  planner::RoadmapPlanner roadmap(*f.library, f.bounds, f.options, f.resolution, 1);
  const BoxWorld world;
  planner::ChangedRegion all;
  all.from_version = 0;
  all.to_version = 1;
  all.boxes.push_back(
      planner::Box3(Eigen::Vector3d(-0.1, -0.1, 0.0), Eigen::Vector3d(0.1, 0.1, 0.3)));
  roadmap.ApplyChange(all);
  planner::PlanQuery q;
  q.start_m = f.library->deformations().front().m;
  q.goal_m = f.library->deformations().back().m;
  q.start_X_WO.translation() = Eigen::Vector3d(-0.3, 0.0, 0.5);
  q.goal_X_WO.translation() = Eigen::Vector3d(0.3, 0.0, 0.5);
  q.budget.max_collision_checks = 3000;
  roadmap.Plan(q, world);
  roadmap.Save(path, "# deformd empty map, res 0.02\n");
  return planner::ReadWholeFile(path);
}

}  // namespace deformd::fuzz
