// deformctl render's drawing: a PNG of the size asked for, with ink in both the top and the side
// view, from shape points in the samples or from shapes rebuilt with the object's model (on the
// branch each sample names: a plate bowed up or down); bad input is refused with a message saying
// what is wrong.
#include "deformd/service/path_render.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/object_file.h"

namespace deformd::service {
namespace {

// Pixels that are not white, in the columns [x0, x1) of the PNG.
struct Png {
  int width = 0, height = 0;
  long ink_left = 0, ink_right = 0;
};

Png ReadPng(const std::string& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  Png png;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    png.width = cairo_image_surface_get_width(s);
    png.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 40; y < png.height; ++y) {  // Below the titles.
      const auto* row = reinterpret_cast<const std::uint32_t*>(data + y * stride);
      for (int x = 0; x < png.width; ++x) {
        if ((row[x] & 0xffffff) != 0xffffff && x != png.width / 2) {
          (x < png.width / 2 ? png.ink_left : png.ink_right) += 1;
        }
      }
    }
  }
  cairo_surface_destroy(s);
  return png;
}

std::vector<planner::TrajectorySample> Path(bool with_points, double d) {
  std::vector<planner::TrajectorySample> samples;
  for (int i = 0; i < 20; ++i) {
    planner::TrajectorySample s;
    s.t = 0.1 * i;
    s.m = Eigen::VectorXd::Constant(1, d);
    s.X_WO.translation() = Eigen::Vector3d(-0.25, -0.2 + 0.02 * i, 0.05);
    s.X_WA1 = s.X_WO;
    s.X_WA2 = s.X_WO;
    s.X_WA2.translation().x() += d;
    if (with_points) {
      for (int k = 0; k <= 10; ++k) {
        s.p_WS.push_back(s.X_WO.translation() +
                         Eigen::Vector3d(0.05 * k, 0.0, 0.01 * k * (10 - k)));
      }
    }
    samples.push_back(s);
  }
  return samples;
}

void ExpectRefused(const RenderScene& scene, const RenderOptions& options,
                   const std::string& words) {
  try {
    RenderPath(scene, options, ::testing::TempDir() + "refused.png");
    ADD_FAILURE() << "rendered; expected: " << words;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(PathRender, DrawsBothViewsAtTheSizeAskedFromShapePoints) {
  perception::Scene obstacles;
  perception::BoxObstacle wall;
  wall.size = Eigen::Vector3d(0.7, 0.01, 0.2);
  wall.X_WB.translation() = Eigen::Vector3d(0.0, 0.0, 0.1);
  obstacles.boxes.push_back(wall);
  RenderScene scene;
  scene.samples = Path(true, 0.4);
  scene.obstacles = &obstacles;
  scene.workspace =
      planner::Box3(Eigen::Vector3d(-0.35, -0.37, 0.0), Eigen::Vector3d(0.35, 0.37, 0.2));
  RenderOptions options;
  options.width = 640;
  options.height = 320;
  const std::string out = ::testing::TempDir() + "points.png";
  const RenderReport report = RenderPath(scene, options, out);
  EXPECT_TRUE(report.shapes_from_samples);
  EXPECT_EQ(report.snapshots, 8);
  const Png png = ReadPng(out);
  EXPECT_EQ(png.width, 640);
  EXPECT_EQ(png.height, 320);
  EXPECT_GT(png.ink_left, 1000);
  EXPECT_GT(png.ink_right, 1000);
}

TEST(PathRender, RebuildsShapesFromTheObjectModel) {
  RenderScene scene;
  scene.samples = Path(false, 0.45);
  scene.model = planner::MakeModel(
      LoadObjectFile(DEFORMD_SOURCE_DIR "/deploy/objects/paper-steel-plate.yaml"));
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  options.snapshots = 3;
  const std::string out = ::testing::TempDir() + "model.png";
  const RenderReport report = RenderPath(scene, options, out);
  EXPECT_FALSE(report.shapes_from_samples);
  EXPECT_EQ(report.snapshots, 3);
  EXPECT_EQ(report.unconverged, 0);
  const Png png = ReadPng(out);
  EXPECT_EQ(png.width, 400);
  EXPECT_EQ(png.height, 300);
  // The plate is seen edge on from the side: an arch one stroke thick.
  EXPECT_GT(png.ink_left, 500);
  EXPECT_GT(png.ink_right, 100);
}

// The mean row of the ink in the side view (the right half, z up): larger is lower.
double SideViewInkRow(const std::string& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  double rows = 0.0, count = 0.0;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    const int width = cairo_image_surface_get_width(s);
    const int height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 40; y < height; ++y) {  // Below the titles.
      const auto* row = reinterpret_cast<const std::uint32_t*>(data + y * stride);
      for (int x = width / 2 + 1; x < width; ++x) {
        if ((row[x] & 0xffffff) != 0xffffff) {
          rows += y;
          count += 1.0;
        }
      }
    }
  }
  cairo_surface_destroy(s);
  return count > 0.0 ? rows / count : 0.0;
}

TEST(PathRender, DrawsEachSampleOnTheBranchItNames) {
  RenderScene scene;
  scene.model = planner::MakeModel(
      LoadObjectFile(DEFORMD_SOURCE_DIR "/deploy/objects/paper-steel-plate.yaml"));
  scene.workspace =
      planner::Box3(Eigen::Vector3d(-0.35, -0.37, -0.2), Eigen::Vector3d(0.35, 0.37, 0.3));
  RenderOptions options;
  options.width = 600;
  options.height = 400;
  options.snapshots = 3;
  double row[2] = {0.0, 0.0};
  for (int branch : {0, 1}) {
    scene.samples = Path(false, 0.4);
    for (auto& sample : scene.samples) sample.branch = branch;
    const std::string out = ::testing::TempDir() + "branch" + std::to_string(branch) + ".png";
    const RenderReport report = RenderPath(scene, options, out);
    EXPECT_EQ(report.unconverged, 0);
    row[branch] = SideViewInkRow(out);
    EXPECT_GT(row[branch], 0.0);
  }
  // Bowed down, the arch hangs below the held edges: its ink lies lower in the side view.
  EXPECT_GT(row[1], row[0] + 10.0) << "branch 0 at row " << row[0] << ", branch 1 at " << row[1];
}

TEST(PathRender, RefusesBadInputSayingWhatIsWrong) {
  RenderScene empty;
  ExpectRefused(empty, {}, "the path has no samples");
  RenderScene no_shapes;
  no_shapes.samples = Path(false, 0.45);
  ExpectRefused(no_shapes, {}, "hold no shape points; give the scenario");
  RenderScene wrong_size = no_shapes;
  wrong_size.model = planner::MakeModel(planner::PaperSplinePlate());
  ExpectRefused(wrong_size, {}, "1 constraint values per sample, but the scenario's object");
  RenderScene ok;
  ok.samples = Path(true, 0.4);
  RenderOptions tiny;
  tiny.width = 10;
  ExpectRefused(ok, tiny, "200 to 8000 pixels");
  RenderOptions none;
  none.snapshots = 0;
  ExpectRefused(ok, none, "snapshots must be between 1 and 100");
  try {
    RenderPath(ok, {}, "/nonexistent-folder/x.png");
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write the PNG to /nonexistent-folder/x.png"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace deformd::service
