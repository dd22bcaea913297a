// Object files: the shipped ones load and match the planner's defaults; bad fields are named.
#include "deformd/service/object_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace deformd::service {
namespace {

const std::string kObjects = std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/";

std::string Refusal(const std::string& yaml) {
  try {
    ParseObjectSpec(yaml);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

const char* kPlate = R"(name: p
model: bezier_plate
geometry: {length: 0.5, width: 0.2, thickness: 0.0005}
material: {youngs_modulus: 210.0e9, poisson_ratio: 0.3, yield_strain: 1.6e-3}
constraints: {d: [0.35, 0.5]}
)";

std::string ReadObject(const std::string& file) {
  std::ifstream in(kObjects + file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(ObjectFile, ShippedFilesLoadAndBuildTheirModels) {
  for (const char* file :
       {"paper-steel-plate.yaml", "paper-spline-plate.yaml", "paper-pipe.yaml", "cable.yaml"}) {
    const planner::ObjectSpec spec = LoadObjectFile(kObjects + file);
    EXPECT_NE(planner::MakeModel(spec), nullptr) << file;
  }
  const planner::ObjectSpec plate = LoadObjectFile(kObjects + "paper-steel-plate.yaml");
  EXPECT_EQ(plate.name, "paper-steel-plate");
  EXPECT_DOUBLE_EQ(plate.thickness, planner::PaperSteelPlate().thickness);
  EXPECT_EQ(plate.control_points, 10);
  const planner::ObjectSpec pipe = LoadObjectFile(kObjects + "paper-pipe.yaml");
  EXPECT_EQ(pipe.lattice_n1, 32);
  EXPECT_EQ(LoadObjectFile(kObjects + "cable.yaml").segments, 50);
}

TEST(ObjectFile, AcceptsAMinimalPlate) { EXPECT_EQ(Refusal(kPlate), "accepted"); }

TEST(ObjectFile, RefusesAMissingField) {
  EXPECT_EQ(Refusal(Replace(kPlate, "width: 0.2, ", "")), "geometry.width: missing");
}

TEST(ObjectFile, RefusesAnUnknownField) {
  EXPECT_EQ(Refusal(Replace(kPlate, "poisson_ratio: 0.3", "poisson_ratio: 0.3, colour: 2")),
            "material.colour: unknown field (expected one of max_curvature, max_stretch, "
            "poisson_ratio, yield_strain, youngs_modulus)");
}

TEST(ObjectFile, RefusesANegativeThickness) {
  EXPECT_EQ(Refusal(Replace(kPlate, "thickness: 0.0005", "thickness: -0.001")),
            "p: thickness must be positive, got -0.001");
}

TEST(ObjectFile, RefusesInconsistentLimits) {
  EXPECT_EQ(
      Refusal(Replace(kPlate, "yield_strain: 1.6e-3", "yield_strain: 1.6e-3, max_stretch: 0.01")),
      "p: yield_strain is inconsistent with max_stretch/max_curvature: give the yield strain "
      "or both limits, not both");
}

TEST(ObjectFile, RefusesAFieldOfAnotherModel) {
  EXPECT_EQ(Refusal(std::string(kPlate) + "discretisation: {lattice: [3, 3, 3]}\n"),
            "discretisation.lattice: unknown field (expected one of control_points, "
            "samples_across, samples_along, simpson_points)");
}

TEST(ObjectFile, RefusesAMissingConstraintRange) {
  EXPECT_EQ(Refusal(Replace(kPlate, "{d: [0.35, 0.5]}", "{}")), "constraints.d: missing");
}

TEST(ObjectFile, RefusesANonNumber) {
  EXPECT_EQ(Refusal(Replace(kPlate, "length: 0.5", "length: long")),
            "geometry.length: must be a number");
}

TEST(ObjectFile, RefusesAnUnknownModel) {
  EXPECT_EQ(Refusal(Replace(kPlate, "bezier_plate", "jelly")),
            "model: model must be one of bezier_plate, spline_plate, spring_pipe, elastic_rod, "
            "got \"jelly\"");
}

TEST(ObjectFile, NamesTheFileThatCannotBeOpened) {
  try {
    LoadObjectFile("/nonexistent/x.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/x.yaml: cannot open the object file");
  }
}

TEST(ObjectFile, RefusesALatticeThatIsNotIntegers) {
  const std::string pipe = ReadObject("paper-pipe.yaml");
  EXPECT_EQ(Refusal(Replace(pipe, "lattice: [32, 3, 3]", "lattice: [32, three, 3]")),
            "discretisation.lattice[1]: must be an integer");
  EXPECT_EQ(Refusal(Replace(pipe, "lattice: [32, 3, 3]", "lattice: [32, 3]")),
            "discretisation.lattice: must be [n1, n2, n3]");
}

TEST(ObjectFile, RefusesAConstraintRangeThatIsNotNumbers) {
  EXPECT_EQ(Refusal(Replace(kPlate, "d: [0.35, 0.5]", "d: [0.35, far]")),
            "constraints.d[1]: must be a number");
  EXPECT_EQ(Refusal(Replace(kPlate, "d: [0.35, 0.5]", "d: 0.35")),
            "constraints.d: must be [min, max] in m");
}

}  // namespace
}  // namespace deformd::service
