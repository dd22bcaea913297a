// ObjectSpec validation and the model factory: every refusal names the field.
#include "deformd/planner/mechanics/object_spec.h"

#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <string>

namespace deformd::planner {
namespace {

std::string Refusal(ObjectSpec spec) {
  try {
    MakeModel(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ObjectSpec, ShippedDefaultsBuildTheirModels) {
  for (const ObjectSpec& spec : {PaperSteelPlate(), PaperSplinePlate(), PaperPipe(), Cable()}) {
    const auto model = MakeModel(spec);
    ASSERT_NE(model, nullptr);
    EXPECT_EQ(model->type(), ModelTypeName(spec.type));
    EXPECT_EQ(model->num_constraints(), static_cast<int>(spec.constraints.size()));
    EXPECT_NE(model->ParameterText().find("name=" + spec.name), std::string::npos);
  }
}

TEST(ObjectSpec, RefusesANegativeThickness) {
  ObjectSpec spec = PaperSteelPlate();
  spec.thickness = -0.001;
  EXPECT_EQ(Refusal(spec), "thickness must be positive, got -0.001");
}

TEST(ObjectSpec, RefusesAPoissonRatioOutsideItsRange) {
  ObjectSpec spec = PaperSteelPlate();
  spec.poisson_ratio = 0.5;
  EXPECT_EQ(Refusal(spec), "poisson_ratio must lie in (-1, 0.5), got 0.5");
}

TEST(ObjectSpec, RefusesYieldStrainTogetherWithExplicitLimits) {
  ObjectSpec spec = PaperSteelPlate();
  spec.max_curvature = 3.0;
  EXPECT_EQ(Refusal(spec),
            "yield_strain is inconsistent with max_stretch/max_curvature: give the yield strain or "
            "both limits, not both");
}

TEST(ObjectSpec, RefusesMissingElasticLimits) {
  ObjectSpec spec = PaperSteelPlate();
  spec.yield_strain = 0.0;
  EXPECT_EQ(Refusal(spec),
            "yield_strain is missing: give it or both max_stretch and max_curvature");
}

TEST(ObjectSpec, RefusesAnEvenSimpsonCount) {
  ObjectSpec spec = PaperSteelPlate();
  spec.simpson_points = 40;
  EXPECT_EQ(Refusal(spec), "simpson_points must be odd (Simpson's rule), got 40");
}

TEST(ObjectSpec, RefusesADistanceRangeBeyondTheLength) {
  ObjectSpec spec = PaperSteelPlate();
  spec.constraints[0].max = 0.6;
  EXPECT_EQ(Refusal(spec), "constraint d: range must lie in (0, length = 0.5], got [0.35, 0.6]");
}

TEST(ObjectSpec, RefusesAnInvertedRange) {
  ObjectSpec spec = PaperSteelPlate();
  spec.constraints[0] = {"d", "m", 0.45, 0.4};
  EXPECT_EQ(Refusal(spec), "constraint d: min 0.45 must not exceed max 0.4");
}

TEST(ObjectSpec, RefusesWronglyNamedConstraints) {
  ObjectSpec spec = PaperSteelPlate();
  spec.constraints[0].name = "xi1";
  EXPECT_EQ(Refusal(spec), "constraint 1 must be d, got \"xi1\"");
}

TEST(ObjectSpec, RefusesAThicknessLargerThanTheWidth) {
  ObjectSpec spec = PaperSteelPlate();
  spec.thickness = 0.3;
  EXPECT_EQ(Refusal(spec),
            "thickness must not exceed width and length, got thickness 0.3 for width 0.2 and "
            "length 0.5");
}

TEST(ObjectSpec, DerivesTheCurvatureLimitOfASheetFromItsYieldStrain) {
  const ElasticLimits limits = DeriveElasticLimits(PaperSteelPlate());
  EXPECT_DOUBLE_EQ(limits.max_stretch, 350e6 / 210e9);
  EXPECT_DOUBLE_EQ(limits.max_curvature, 2.0 * (350e6 / 210e9) / 0.0005);
}

TEST(ObjectSpec, ParsesModelTypeNamesAndRefusesOthers) {
  EXPECT_EQ(ParseModelType("spring_pipe"), ModelType::kSpringPipe);
  try {
    ParseModelType("jelly");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "model must be one of bezier_plate, spline_plate, spring_pipe, elastic_rod, got "
                 "\"jelly\"");
  }
}

}  // namespace
}  // namespace deformd::planner
