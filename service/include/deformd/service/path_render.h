// Draws a path as a PNG like the paper's Fig. 6 (deformctl render): a top view (x right, y up)
// and a side view (x right, z up) side by side, with the scenario's obstacles, the object origin's
// trace and snapshots of the object's shape along the path. Drawn with cairo.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "deformd/perception/scene.h"
#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/roadmap/planned_path.h"

namespace deformd::service {

struct RenderOptions {
  /// Size of the whole image in pixels; each view takes half the width.
  int width = 1400;
  int height = 700;
  /// Shapes drawn along the path, evenly spread in time, the first and last included.
  int snapshots = 8;
};

/// What to draw. Shapes come from the samples' p_WS when they hold any; else from `model`,
/// solved at each snapshot's constraint values.
struct RenderScene {
  std::vector<planner::TrajectorySample> samples;
  const perception::Scene* obstacles = nullptr;  // may be null: no obstacles.
  std::optional<planner::Box3> workspace;        // drawn as a dashed frame; bounds the views.
  std::shared_ptr<const planner::ElasticModel> model;
};

/// Figures of a rendering, for the command's report.
struct RenderReport {
  int snapshots = 0;
  bool shapes_from_samples = false;
  /// Snapshots whose equilibrium did not converge (drawn anyway, from the last iterate).
  int unconverged = 0;
};

/// Renders `scene` into the PNG file `png_path`.
/// @throws std::runtime_error when there are no samples, the samples have no shape points and no
///   model is given, a sample's constraint size differs from the model's, the options are out of
///   range (width/height 200..8000 px, snapshots 1..100), or the file cannot be written.
RenderReport RenderPath(const RenderScene& scene, const RenderOptions& options,
                        const std::string& png_path);

}  // namespace deformd::service
