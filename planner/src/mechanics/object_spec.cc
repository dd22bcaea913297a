#include "deformd/planner/mechanics/object_spec.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/bezier_plate.h"
#include "deformd/planner/mechanics/elastic_rod.h"
#include "deformd/planner/mechanics/spline_plate.h"
#include "deformd/planner/mechanics/spring_pipe.h"

namespace deformd::planner {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

void RequirePositive(const char* field, double value) {
  DEFORMD_REQUIRE(std::isfinite(value) && value > 0.0,
                  std::string(field) + " must be positive, got " + Short(value));
}

void RequireAtLeast(const char* field, int value, int least) {
  DEFORMD_REQUIRE(value >= least, std::string(field) + " must be at least " +
                                      std::to_string(least) + ", got " + std::to_string(value));
}

bool IsPlate(ModelType type) {
  return type == ModelType::kBezierPlate || type == ModelType::kSplinePlate;
}

}  // namespace

std::string_view ModelTypeName(ModelType type) {
  switch (type) {
    case ModelType::kBezierPlate:
      return "bezier_plate";
    case ModelType::kSplinePlate:
      return "spline_plate";
    case ModelType::kSpringPipe:
      return "spring_pipe";
    case ModelType::kElasticRod:
      return "elastic_rod";
  }
  return "unknown";
}

ModelType ParseModelType(std::string_view name) {
  for (ModelType type : {ModelType::kBezierPlate, ModelType::kSplinePlate, ModelType::kSpringPipe,
                         ModelType::kElasticRod}) {
    if (name == ModelTypeName(type)) return type;
  }
  throw std::invalid_argument(
      "model must be one of bezier_plate, spline_plate, spring_pipe, elastic_rod, got \"" +
      std::string(name) + "\"");
}

std::vector<ConstraintParameter> DefaultConstraintParameters(ModelType type) {
  switch (type) {
    case ModelType::kBezierPlate:
      return {{"d", "m", 0.0, 0.0}};
    case ModelType::kSplinePlate:
      return {{"xi1", "m", 0.0, 0.0}, {"xi3", "m", 0.0, 0.0}, {"theta", "rad", 0.0, 0.0}};
    case ModelType::kSpringPipe:
      return {{"xi1", "m", 0.0, 0.0},
              {"xi2", "m", 0.0, 0.0},
              {"xi3", "m", 0.0, 0.0},
              {"theta", "rad", 0.0, 0.0},
              {"phi", "rad", 0.0, 0.0}};
    case ModelType::kElasticRod:
      return {{"xi1", "m", 0.0, 0.0},  {"xi2", "m", 0.0, 0.0},  {"xi3", "m", 0.0, 0.0},
              {"rx", "rad", 0.0, 0.0}, {"ry", "rad", 0.0, 0.0}, {"rz", "rad", 0.0, 0.0}};
  }
  return {};
}

ElasticLimits DeriveElasticLimits(const ObjectSpec& spec) {
  if (spec.yield_strain <= 0.0) return {spec.max_stretch, spec.max_curvature};
  ElasticLimits limits;
  limits.max_stretch = spec.yield_strain;
  switch (spec.type) {
    case ModelType::kBezierPlate:
    case ModelType::kSplinePlate:
      // Surface strain of a bent sheet is χ·h/2 (DESIGN.md §3).
      limits.max_curvature = 2.0 * spec.yield_strain / spec.thickness;
      break;
    case ModelType::kElasticRod:
      // Outer-fibre strain of a bent rod is κ·r.
      limits.max_curvature = spec.yield_strain / spec.radius;
      break;
    case ModelType::kSpringPipe:
      // Tresca: shear yield τ_y = σ_y/2, so the engineering shear strain γ_y = τ_y/G = (1+ν)·ε_y;
      // an angular spring's |cos θ| is its shear strain.
      limits.max_curvature = (1.0 + spec.poisson_ratio) * spec.yield_strain;
      break;
  }
  return limits;
}

namespace {

// Name, size, stiffness and Poisson ratio.
void ValidateBody(const ObjectSpec& spec) {
  DEFORMD_REQUIRE(!spec.name.empty(), "name must not be empty");
  RequirePositive("length", spec.length);
  if (spec.type != ModelType::kElasticRod) {
    RequirePositive("width", spec.width);
    RequirePositive("thickness", spec.thickness);
    DEFORMD_REQUIRE(spec.thickness <= spec.width && spec.thickness <= spec.length,
                    "thickness must not exceed width and length, got thickness " +
                        Short(spec.thickness) + " for width " + Short(spec.width) + " and length " +
                        Short(spec.length));
  } else {
    RequirePositive("radius", spec.radius);
    DEFORMD_REQUIRE(2.0 * spec.radius < spec.length,
                    "radius must be less than half the length, got radius " + Short(spec.radius) +
                        " for length " + Short(spec.length));
  }
  RequirePositive("youngs_modulus", spec.youngs_modulus);
  DEFORMD_REQUIRE(spec.poisson_ratio > -1.0 && spec.poisson_ratio < 0.5,
                  "poisson_ratio must lie in (-1, 0.5), got " + Short(spec.poisson_ratio));
}

// Elastic limits: a yield strain, or both limits, never both ways.
void ValidateElasticLimits(const ObjectSpec& spec) {
  const bool has_yield = spec.yield_strain != 0.0;
  const bool has_limits = spec.max_stretch != 0.0 || spec.max_curvature != 0.0;
  DEFORMD_REQUIRE(!(has_yield && has_limits),
                  "yield_strain is inconsistent with max_stretch/max_curvature: give the yield "
                  "strain or both limits, not both");
  if (has_yield) {
    RequirePositive("yield_strain", spec.yield_strain);
    DEFORMD_REQUIRE(
        spec.yield_strain < 0.5,
        "yield_strain must be below 0.5 (a strain, not a stress), got " + Short(spec.yield_strain));
  } else {
    DEFORMD_REQUIRE(has_limits,
                    "yield_strain is missing: give it or both max_stretch and max_curvature");
    RequirePositive("max_stretch", spec.max_stretch);
    RequirePositive("max_curvature", spec.max_curvature);
  }
}

// The model's discretisation and the surface samples.
void ValidateDiscretisation(const ObjectSpec& spec) {
  switch (spec.type) {
    case ModelType::kBezierPlate:
      RequireAtLeast("control_points", spec.control_points, 3);
      DEFORMD_REQUIRE(spec.control_points <= 30, "control_points must be at most 30, got " +
                                                     std::to_string(spec.control_points));
      RequireAtLeast("simpson_points", spec.simpson_points, 3);
      DEFORMD_REQUIRE(spec.simpson_points % 2 != 0,
                      "simpson_points must be odd (Simpson's rule), got " +
                          std::to_string(spec.simpson_points));
      break;
    case ModelType::kSplinePlate:
      RequireAtLeast("segments", spec.segments, 1);
      RequireAtLeast("gauss_points", spec.gauss_points, 1);
      DEFORMD_REQUIRE(spec.gauss_points <= 8,
                      "gauss_points must be at most 8, got " + std::to_string(spec.gauss_points));
      break;
    case ModelType::kSpringPipe:
      RequireAtLeast("lattice_n1", spec.lattice_n1, 3);
      RequireAtLeast("lattice_n2", spec.lattice_n2, 2);
      RequireAtLeast("lattice_n3", spec.lattice_n3, 2);
      break;
    case ModelType::kElasticRod:
      RequireAtLeast("segments", spec.segments, 2);
      break;
  }
  RequireAtLeast("samples_along", spec.samples_along, 2);
  RequireAtLeast("samples_across", spec.samples_across, 2);
}

// The constraint ranges: the model's parameters in its order, each range finite and ordered.
void ValidateConstraints(const ObjectSpec& spec) {
  const std::vector<ConstraintParameter> expected = DefaultConstraintParameters(spec.type);
  if (spec.constraints.size() != expected.size()) {
    std::string names;
    for (const auto& p : expected) names += (names.empty() ? "" : ", ") + p.name;
    throw std::invalid_argument("constraints must give the ranges of " + names + " for a " +
                                std::string(ModelTypeName(spec.type)) + ", got " +
                                std::to_string(spec.constraints.size()) + " ranges");
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const ConstraintParameter& p = spec.constraints[i];
    DEFORMD_REQUIRE(p.name == expected[i].name, "constraint " + std::to_string(i + 1) +
                                                    " must be " + expected[i].name + ", got \"" +
                                                    p.name + "\"");
    DEFORMD_REQUIRE(
        std::isfinite(p.min) && std::isfinite(p.max) && p.min <= p.max,
        "constraint " + p.name + ": min " + Short(p.min) + " must not exceed max " + Short(p.max));
  }
  if (IsPlate(spec.type) || spec.type == ModelType::kSpringPipe) {
    const ConstraintParameter& xi1 = spec.constraints[0];
    DEFORMD_REQUIRE(xi1.min > 0.0 && xi1.max <= spec.length,
                    "constraint " + xi1.name +
                        ": range must lie in (0, length = " + Short(spec.length) + "], got [" +
                        Short(xi1.min) + ", " + Short(xi1.max) + "]");
  }
}

}  // namespace

void ValidateObjectSpec(const ObjectSpec& spec) {
  ValidateBody(spec);
  ValidateElasticLimits(spec);
  ValidateDiscretisation(spec);
  ValidateConstraints(spec);
}

std::shared_ptr<const ElasticModel> MakeModel(const ObjectSpec& spec) {
  ValidateObjectSpec(spec);
  switch (spec.type) {
    case ModelType::kBezierPlate:
      return std::make_shared<const BezierPlate>(spec);
    case ModelType::kSplinePlate:
      return std::make_shared<const SplinePlate>(spec);
    case ModelType::kSpringPipe:
      return std::make_shared<const SpringPipe>(spec);
    case ModelType::kElasticRod:
      return std::make_shared<const ElasticRod>(spec);
  }
  throw std::invalid_argument("model type is not one of the four models");
}

ObjectSpec PaperSteelPlate() {
  ObjectSpec spec;
  spec.name = "paper-steel-plate";
  spec.type = ModelType::kBezierPlate;
  spec.length = 0.5;
  spec.width = 0.2;
  spec.thickness = 0.0005;
  spec.youngs_modulus = 210e9;
  spec.poisson_ratio = 0.3;
  spec.yield_strain = 350e6 / 210e9;  // cold-rolled steel, σ_y = 350 MPa.
  spec.control_points = 10;
  spec.simpson_points = 41;
  spec.constraints = {{"d", "m", 0.35, 0.5}};
  return spec;
}

ObjectSpec PaperSplinePlate() {
  ObjectSpec spec = PaperSteelPlate();
  spec.name = "paper-spline-plate";
  spec.type = ModelType::kSplinePlate;
  spec.segments = 4;
  spec.gauss_points = 5;
  // deploy/objects/paper-spline-plate.yaml says why these ranges.
  spec.constraints = {
      {"xi1", "m", 0.465, 0.497}, {"xi3", "m", -0.04, 0.04}, {"theta", "rad", -0.4, 0.4}};
  return spec;
}

ObjectSpec PaperPipe() {
  ObjectSpec spec;
  spec.name = "paper-pipe";
  spec.type = ModelType::kSpringPipe;
  spec.length = 1.0;
  spec.width = 0.01;  // deploy/objects/paper-pipe.yaml says why 10 mm and these ranges.
  spec.thickness = 0.01;
  spec.youngs_modulus = 0.8e9;  // polyethylene.
  spec.poisson_ratio = 0.4;
  spec.yield_strain = 0.025;
  spec.lattice_n1 = 32;
  spec.lattice_n2 = 3;
  spec.lattice_n3 = 3;
  spec.constraints = {{"xi1", "m", 0.91, 0.985},
                      {"xi2", "m", -0.12, 0.12},
                      {"xi3", "m", -0.12, 0.12},
                      {"theta", "rad", -0.35, 0.35},
                      {"phi", "rad", -0.35, 0.35}};
  return spec;
}

ObjectSpec Cable() {
  ObjectSpec spec;
  spec.name = "cable";
  spec.type = ModelType::kElasticRod;
  spec.length = 1.0;
  spec.radius = 0.005;
  spec.youngs_modulus = 1.0e9;  // effective modulus of a copper core in a polymer jacket.
  spec.poisson_ratio = 0.35;
  spec.max_stretch = 0.02;
  spec.max_curvature = 10.0;  // minimum bend radius 0.1 m = 10 diameters.
  spec.segments = 50;
  spec.samples_across = 6;
  spec.constraints = {{"xi1", "m", -0.2, 1.0},  {"xi2", "m", -0.6, 0.6},  {"xi3", "m", -0.6, 0.6},
                      {"rx", "rad", -kPi, kPi}, {"ry", "rad", -kPi, kPi}, {"rz", "rad", -kPi, kPi}};
  return spec;
}

std::string ObjectSpecText(const ObjectSpec& spec) {
  std::ostringstream text;
  const ElasticLimits limits = DeriveElasticLimits(spec);
  text << "name=" << spec.name << "\nmodel=" << ModelTypeName(spec.type)
       << "\nlength=" << Number(spec.length) << "\nwidth=" << Number(spec.width)
       << "\nthickness=" << Number(spec.thickness) << "\nradius=" << Number(spec.radius)
       << "\nyoungs_modulus=" << Number(spec.youngs_modulus)
       << "\npoisson_ratio=" << Number(spec.poisson_ratio)
       << "\nmax_stretch=" << Number(limits.max_stretch)
       << "\nmax_curvature=" << Number(limits.max_curvature)
       << "\ncontrol_points=" << spec.control_points << "\nsimpson_points=" << spec.simpson_points
       << "\nsegments=" << spec.segments << "\ngauss_points=" << spec.gauss_points
       << "\nlattice=" << spec.lattice_n1 << "x" << spec.lattice_n2 << "x" << spec.lattice_n3
       << "\nsamples=" << spec.samples_along << "x" << spec.samples_across << "\n";
  for (const ConstraintParameter& p : spec.constraints) {
    text << "constraint." << p.name << "=[" << Number(p.min) << "," << Number(p.max) << "] "
         << p.unit << "\n";
  }
  return text.str();
}

}  // namespace deformd::planner
