// Triangle meshes from STL, OBJ or PLY files, through assimp: the mesh obstacles of scenarios.
// Its own library (deformd::mesh_file), so that only what reads such files links assimp.
#pragma once

#include <string>

#include "deformd/planner/geometry.h"

namespace deformd::perception {

// Loads the triangles of an STL, OBJ or PLY file through assimp (all meshes of the file, node
// transforms applied, faces triangulated), scaled by `scale` (e.g. 0.001 for a file in mm).
// Returns a shape with vertices, triangles and bounds in M (samples are the vertices).
// @throws std::runtime_error naming the file when it cannot be read or holds no triangles.
planner::Shape LoadMesh(const std::string& path, double scale = 1.0);

}  // namespace deformd::perception
