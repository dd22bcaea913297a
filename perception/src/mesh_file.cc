#include "deformd/perception/mesh_file.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"

namespace deformd::perception {

planner::Shape LoadMesh(const std::string& path, double scale) {
  DEFORMD_REQUIRE(scale > 0.0 && std::isfinite(scale),
                  "mesh scale " + std::to_string(scale) + " must be positive");
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene) {
    throw std::runtime_error("cannot read the mesh '" + path + "': " + importer.GetErrorString());
  }
  planner::Shape shape;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const int offset = static_cast<int>(shape.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      shape.vertices.emplace_back(scale * p.x, scale * p.y, scale * p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      shape.triangles.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                   offset + static_cast<int>(face.mIndices[1]),
                                   offset + static_cast<int>(face.mIndices[2]));
    }
  }
  if (shape.triangles.empty()) {
    throw std::runtime_error("the mesh '" + path + "' holds no triangles");
  }
  for (const Eigen::Vector3d& v : shape.vertices) {
    if (!v.allFinite()) throw std::runtime_error("the mesh '" + path + "' has a non-finite vertex");
  }
  shape.samples = shape.vertices;
  shape.UpdateBounds();
  return shape;
}

}  // namespace deformd::perception
