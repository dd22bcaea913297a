// The parameters of one elastic object (geometry, material, elastic limits, discretisation and
// constraint ranges) as plain values, and the factory that turns them into an ElasticModel. The
// service reads them from deploy/objects/*.yaml; planner code and tests build them directly.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner {

enum class ModelType { kBezierPlate, kSplinePlate, kSpringPipe, kElasticRod };

// "bezier_plate", "spline_plate", "spring_pipe", "elastic_rod".
std::string_view ModelTypeName(ModelType type);
// @throws std::invalid_argument naming the accepted types when `name` is none of them.
ModelType ParseModelType(std::string_view name);

// Names and units of the constraint coordinates m of each model type, in order (DESIGN.md §3).
std::vector<ConstraintParameter> DefaultConstraintParameters(ModelType type);

// Every field in SI units. Fields that a model type does not use are ignored by it.
struct ObjectSpec {
  std::string name;
  ModelType type = ModelType::kBezierPlate;

  // Geometry (m). Plates: L, W, h of Eq. 3. Pipe: L1 (length), L2 (width), L3 (thickness) of §5.3.
  // Rod: length and the radius of its circular cross-section.
  double length = 0.0;
  double width = 0.0;
  double thickness = 0.0;
  double radius = 0.0;

  // Material: Young's modulus E (Pa), Poisson ratio ν.
  double youngs_modulus = 0.0;
  double poisson_ratio = 0.0;
  // Elastic limits (Definition 4): either a yield strain σ_y / E, from which e_max = yield and
  // χ_max = 2·e_max / h (plates), e_max / radius (rod) or the shear limit (1+ν)·e_max (pipe angular
  // springs) derive, or max_stretch and max_curvature given explicitly. Not both.
  double yield_strain = 0.0;
  double max_stretch = 0.0;    // e_max (dimensionless).
  double max_curvature = 0.0;  // χ_max (1/m); for the pipe the largest |cos| of an angular spring.

  // Discretisation.
  int control_points = 10;  // bezier_plate: Bézier control points (§5.1: 10).
  int simpson_points = 41;  // bezier_plate: Simpson samples of Eq. 3 (odd, ≥ 3).
  int segments = 3;         // spline_plate: Hermite segments (§5.2: 4 control points = 3);
                            // elastic_rod: rod edges.
  int gauss_points = 5;     // spline_plate: Gauss-Legendre points per segment (1..8).
  int lattice_n1 = 32;      // spring_pipe: points along L1, L2, L3 (§5.3: 32×3×3).
  int lattice_n2 = 3;
  int lattice_n3 = 3;
  int samples_along = 33;  // shape samples along the length (plates, rod) (≥ 2).
  int samples_across = 5;  // shape samples across the width (plates) or around the rod (≥ 2).

  // Ranges of the constraint coordinates, in the order of DefaultConstraintParameters(type).
  std::vector<ConstraintParameter> constraints;
};

// e_max and χ_max of a spec (derived from the yield strain where given).
struct ElasticLimits {
  double max_stretch = 0.0;
  double max_curvature = 0.0;
};
ElasticLimits DeriveElasticLimits(const ObjectSpec& spec);

// Checks every field the spec's model type uses.
// @throws std::invalid_argument with a message naming the field, e.g.
//         "thickness must be positive, got -0.001".
void ValidateObjectSpec(const ObjectSpec& spec);

// Builds the model the spec describes. @throws std::invalid_argument as ValidateObjectSpec.
std::shared_ptr<const ElasticModel> MakeModel(const ObjectSpec& spec);

// The objects shipped in deploy/objects/, as specs (the YAML files hold the same values).
ObjectSpec PaperSteelPlate();   // §5.1: 0.5 m × 0.2 m × 0.5 mm steel, 10-point Bézier, d.
ObjectSpec PaperSplinePlate();  // §5.2: the same sheet as a 4-segment Hermite spline.
ObjectSpec PaperPipe();         // §5.3: 32×3×3 lattice.
ObjectSpec Cable();             // a 1 m cable as a 50-edge discrete elastic rod.

// The canonical text shared by every model's ParameterText().
std::string ObjectSpecText(const ObjectSpec& spec);

}  // namespace deformd::planner
