#include <memory>
#include <stdexcept>
#include <string>

#include "deformd/perception/mesh_file.h"
#include "deformd/service/scenario_file.h"

namespace deformd::service {

Scenario LoadScenario(const std::string& path) {
  Scenario s = ReadScenario(path);
  for (std::size_t i = 0; i < s.mesh_files.size(); ++i) {
    const ScenarioMesh& file = s.mesh_files[i];
    perception::MeshObstacle mesh;
    try {
      mesh.mesh =
          std::make_shared<const planner::Shape>(perception::LoadMesh(file.file, file.scale));
    } catch (const std::exception& e) {
      throw std::runtime_error("scenario " + path + ": field 'obstacles.meshes[" +
                               std::to_string(i) + "].file': " + e.what());
    }
    mesh.X_WM = file.X_WM;
    s.obstacles.meshes.push_back(std::move(mesh));
  }
  return s;
}

}  // namespace deformd::service
