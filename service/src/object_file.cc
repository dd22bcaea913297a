#include "deformd/service/object_file.h"

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace deformd::service {
namespace {

using planner::ModelType;
using planner::ObjectSpec;

[[noreturn]] void Refuse(const std::string& field, const std::string& what) {
  throw std::runtime_error(field + ": " + what);
}

void CheckKeys(const YAML::Node& node, const std::string& section,
               const std::set<std::string>& allowed) {
  if (!node.IsMap()) Refuse(section, "must be a mapping");
  for (const auto& entry : node) {
    const std::string key = entry.first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Refuse(section.empty() ? key : section + "." + key,
             "unknown field (expected one of " + list + ")");
    }
  }
}

double Number(const YAML::Node& parent, const std::string& section, const std::string& key,
              bool required) {
  const YAML::Node node = parent[key];
  const std::string field = section + "." + key;
  if (!node) {
    if (required) Refuse(field, "missing");
    return 0.0;
  }
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    Refuse(field, "must be a number");
  }
}

int Integer(const YAML::Node& parent, const std::string& section, const std::string& key,
            int fallback) {
  const YAML::Node node = parent[key];
  if (!node) return fallback;
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    Refuse(section + "." + key, "must be an integer");
  }
}

}  // namespace

ObjectSpec ParseObjectSpec(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    Refuse("yaml", e.what());
  }
  if (!root.IsMap()) Refuse("file", "must be a YAML mapping");
  CheckKeys(root, "", {"name", "model", "geometry", "material", "discretisation", "constraints"});
  for (const char* key : {"name", "model", "geometry", "material", "constraints"}) {
    if (!root[key]) Refuse(key, "missing");
  }
  ObjectSpec spec;
  spec.name = root["name"].as<std::string>();
  try {
    spec.type = planner::ParseModelType(root["model"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    Refuse("model", e.what());
  }
  const bool rod = spec.type == ModelType::kElasticRod;

  const YAML::Node geometry = root["geometry"];
  if (rod) {
    CheckKeys(geometry, "geometry", {"length", "radius"});
    spec.length = Number(geometry, "geometry", "length", true);
    spec.radius = Number(geometry, "geometry", "radius", true);
  } else {
    CheckKeys(geometry, "geometry", {"length", "width", "thickness"});
    spec.length = Number(geometry, "geometry", "length", true);
    spec.width = Number(geometry, "geometry", "width", true);
    spec.thickness = Number(geometry, "geometry", "thickness", true);
  }

  const YAML::Node material = root["material"];
  CheckKeys(material, "material",
            {"youngs_modulus", "poisson_ratio", "yield_strain", "max_stretch", "max_curvature"});
  spec.youngs_modulus = Number(material, "material", "youngs_modulus", true);
  spec.poisson_ratio = Number(material, "material", "poisson_ratio", true);
  spec.yield_strain = Number(material, "material", "yield_strain", false);
  spec.max_stretch = Number(material, "material", "max_stretch", false);
  spec.max_curvature = Number(material, "material", "max_curvature", false);

  const YAML::Node discretisation = root["discretisation"];
  if (discretisation) {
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
    CheckKeys(discretisation, "discretisation", allowed);
    const std::string s = "discretisation";
    spec.control_points = Integer(discretisation, s, "control_points", spec.control_points);
    spec.simpson_points = Integer(discretisation, s, "simpson_points", spec.simpson_points);
    spec.segments = Integer(discretisation, s, "segments", rod ? 50 : spec.segments);
    spec.gauss_points = Integer(discretisation, s, "gauss_points", spec.gauss_points);
    spec.samples_along = Integer(discretisation, s, "samples_along", spec.samples_along);
    spec.samples_across = Integer(discretisation, s, "samples_across", spec.samples_across);
    if (discretisation["lattice"]) {
      const YAML::Node lattice = discretisation["lattice"];
      if (!lattice.IsSequence() || lattice.size() != 3) {
        Refuse("discretisation.lattice", "must be [n1, n2, n3]");
      }
      spec.lattice_n1 = lattice[0].as<int>();
      spec.lattice_n2 = lattice[1].as<int>();
      spec.lattice_n3 = lattice[2].as<int>();
    }
  } else if (rod) {
    spec.segments = 50;
  }

  const YAML::Node constraints = root["constraints"];
  const std::vector<planner::ConstraintParameter> expected =
      planner::DefaultConstraintParameters(spec.type);
  std::set<std::string> names;
  for (const auto& p : expected) names.insert(p.name);
  CheckKeys(constraints, "constraints", names);
  for (planner::ConstraintParameter p : expected) {
    const YAML::Node range = constraints[p.name];
    if (!range) Refuse("constraints." + p.name, "missing");
    if (!range.IsSequence() || range.size() != 2) {
      Refuse("constraints." + p.name, "must be [min, max] in " + p.unit);
    }
    try {
      p.min = range[0].as<double>();
      p.max = range[1].as<double>();
    } catch (const YAML::Exception&) {
      Refuse("constraints." + p.name, "must be [min, max] numbers");
    }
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
