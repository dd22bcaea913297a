#include "deformd/service/object_file.h"

#include <yaml-cpp/yaml.h>

#include <array>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "yaml_fields.h"

namespace deformd::service {
namespace {

using planner::ModelType;
using planner::ObjectSpec;
using yaml_fields::Refuse;
using yaml_fields::Section;

}  // namespace

ObjectSpec ParseObjectSpec(const std::string& yaml_text) {
  YAML::Node root_node;
  try {
    root_node = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    Refuse("yaml", e.what());
  }
  if (!root_node.IsMap()) Refuse("file", "must be a YAML mapping");
  const Section root(root_node, "",
                     {"name", "model", "geometry", "material", "discretisation", "constraints"});
  for (const char* key : {"name", "model", "geometry", "material", "constraints"}) root.Get(key);
  ObjectSpec spec;
  spec.name = root.String("name");
  try {
    spec.type = planner::ParseModelType(root.String("model"));
  } catch (const std::invalid_argument& e) {
    Refuse("model", e.what());
  }
  const bool rod = spec.type == ModelType::kElasticRod;

  const Section geometry(root.Get("geometry"), "geometry",
                         rod ? std::set<std::string>{"length", "radius"}
                             : std::set<std::string>{"length", "width", "thickness"});
  spec.length = geometry.Number("length");
  if (rod) {
    spec.radius = geometry.Number("radius");
  } else {
    spec.width = geometry.Number("width");
    spec.thickness = geometry.Number("thickness");
  }

  const Section material(
      root.Get("material"), "material",
      {"youngs_modulus", "poisson_ratio", "yield_strain", "max_stretch", "max_curvature"});
  spec.youngs_modulus = material.Number("youngs_modulus");
  spec.poisson_ratio = material.Number("poisson_ratio");
  spec.yield_strain = material.Number("yield_strain", 0.0);
  spec.max_stretch = material.Number("max_stretch", 0.0);
  spec.max_curvature = material.Number("max_curvature", 0.0);

  if (root.Has("discretisation")) {
    std::set<std::string> allowed = {"samples_along", "samples_across"};
    switch (spec.type) {
      case ModelType::kBezierPlate:
        allowed.insert({"control_points", "simpson_points"});
        break;
      case ModelType::kSplinePlate:
        allowed.insert({"segments", "gauss_points"});
        break;
      case ModelType::kSpringPipe:
        allowed = {"lattice"};
        break;
      case ModelType::kElasticRod:
        allowed.insert("segments");
        break;
    }
    const Section d(root.Get("discretisation"), "discretisation", allowed);
    spec.control_points = d.Integer("control_points", spec.control_points);
    spec.simpson_points = d.Integer("simpson_points", spec.simpson_points);
    spec.segments = d.Integer("segments", rod ? 50 : spec.segments);
    spec.gauss_points = d.Integer("gauss_points", spec.gauss_points);
    spec.samples_along = d.Integer("samples_along", spec.samples_along);
    spec.samples_across = d.Integer("samples_across", spec.samples_across);
    if (d.Has("lattice")) {
      const std::array<int, 3> lattice = d.List<int, 3>("lattice", "[n1, n2, n3]");
      spec.lattice_n1 = lattice[0];
      spec.lattice_n2 = lattice[1];
      spec.lattice_n3 = lattice[2];
    }
  } else if (rod) {
    spec.segments = 50;
  }

  const std::vector<planner::ConstraintParameter> expected =
      planner::DefaultConstraintParameters(spec.type);
  std::set<std::string> names;
  for (const auto& p : expected) names.insert(p.name);
  const Section constraints(root.Get("constraints"), "constraints", names);
  for (planner::ConstraintParameter p : expected) {
    const std::array<double, 2> range =
        constraints.List<double, 2>(p.name, "[min, max] in " + p.unit);
    p.min = range[0];
    p.max = range[1];
    spec.constraints.push_back(p);
  }
  try {
    planner::ValidateObjectSpec(spec);
  } catch (const std::invalid_argument& e) {
    Refuse(spec.name.empty() ? "object" : spec.name, e.what());
  }
  return spec;
}

ObjectSpec LoadObjectFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path + ": cannot open the object file");
  std::stringstream text;
  text << file.rdbuf();
  try {
    return ParseObjectSpec(text.str());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace deformd::service
