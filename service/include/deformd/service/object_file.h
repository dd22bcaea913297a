// Object files (deploy/objects/*.yaml): geometry, material, elastic limits, discretisation and
// constraint ranges of one elastic object, read into a planner::ObjectSpec. Every field is
// checked: a missing, unknown, negative or inconsistent one is refused with its name.
#pragma once

#include <string>

#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::service {

// Parses YAML text. @throws std::runtime_error "<field>: <what is wrong>" (e.g.
// "geometry.thickness: thickness must be positive, got -0.001").
planner::ObjectSpec ParseObjectSpec(const std::string& yaml_text);

// Reads and parses a file. @throws std::runtime_error "<path>: <message>".
planner::ObjectSpec LoadObjectFile(const std::string& path);

}  // namespace deformd::service
