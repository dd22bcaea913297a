#include "deformd/service/scenario_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <utility>
#include <vector>

#include "deformd/planner/roadmap/placement.h"
#include "deformd/service/object_file.h"
#include "yaml_fields.h"

namespace deformd::service {
namespace {

using planner::Pose;
using yaml_fields::Refuse;
using yaml_fields::Section;

Eigen::VectorXd Numbers(const Section& f, const std::string& key, int size) {
  const std::vector<double> v = f.Numbers(key, size);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
Eigen::Vector3d Vector3(const Section& f, const std::string& key) { return Numbers(f, key, 3); }
Eigen::Vector3d Vector3(const Section& f, const std::string& key, const Eigen::Vector3d& fallback) {
  return f.Has(key) ? Vector3(f, key) : fallback;
}
// A whole number >= least (and at most 1e9), or `fallback` when absent.
int Count(const Section& f, const std::string& key, int fallback, int least) {
  return static_cast<int>(f.Integer(key, fallback, least, 1000000000));
}

Pose ReadPose(const Section& f) {
  return planner::PoseFromXyzRpy(Vector3(f, "xyz"), Vector3(f, "rpy", Eigen::Vector3d::Zero()));
}

// `may_be_a_point`: the box may have max == min (the single placement of an object fixed to a
// base, §5.3); it never has max < min.
planner::Box3 ReadBox(const Section& f, bool may_be_a_point = false) {
  const Eigen::Vector3d lo = Vector3(f, "min"), hi = Vector3(f, "max");
  if (may_be_a_point) {
    if ((hi.array() < lo.array()).any()) Refuse(f.Field("max"), "a max is below its min");
  } else if ((hi.array() <= lo.array()).any()) {
    Refuse(f.Field("max"), "every max must exceed its min");
  }
  return planner::Box3(lo, hi);
}

ScenarioEnd ReadEnd(const Section& f, int num_constraints) {
  ScenarioEnd end;
  end.m = Numbers(f, "m", num_constraints);
  end.X_WO = ReadPose(f);
  f.Done();
  return end;
}

// The scenario's fields; every refusal a FieldError.
Scenario ReadFields(const YAML::Node& root, const std::string& path) {
  const Section top(root, "");
  Scenario s;

  s.file = path;
  s.name = top.String("name");
  s.description = top.String("description", "");

  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::string object = top.String("object");
  s.object_file = (folder / object).lexically_normal().string();
  try {
    s.object = LoadObjectFile(s.object_file);
  } catch (const std::exception& e) {
    Refuse("object", e.what());
  }
  const int nm = static_cast<int>(s.object.constraints.size());

  {
    const Section map = top.Map("map");
    if (map.Has("file")) {
      s.map_file = (folder / map.String("file")).lexically_normal().string();
      perception::DecodeResult decoded = perception::ReadOctomapFile(s.map_file);
      if (!decoded.ok()) Refuse(map.Field("file"), decoded.error);
      s.resolution = decoded.map->resolution();
      if (map.Has("resolution") &&
          std::abs(map.Positive("resolution", 0.0) - s.resolution) > 1e-9 * s.resolution) {
        Refuse(map.Field("resolution"),
               "the map file's resolution is " + std::to_string(s.resolution) + " m; leave it out");
      }
      s.map = std::move(decoded.map);
    } else {
      s.resolution = map.Positive("resolution", 0.0);
    }
    map.Done();
  }
  if (top.Has("clearance")) s.clearance = top.Number("clearance", 0.0, 0.0, 10.0);
  if (top.Has("unknown_space")) {
    const std::string v = top.String("unknown_space");
    if (v != "occupied" && v != "free") {
      Refuse(top.Field("unknown_space"), "must be occupied or free, got '" + v + "'");
    }
    s.unknown_is_occupied = v == "occupied";
  }
  if (top.Has("obstacles")) {
    const Section obstacles = top.Map("obstacles");
    if (obstacles.Has("boxes")) {
      const YAML::Node boxes = obstacles.Get("boxes");
      if (!boxes.IsSequence()) Refuse("obstacles.boxes", "expected a list of boxes");
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        const Section b(boxes[i], "obstacles.boxes[" + std::to_string(i) + "]");
        b.String("name", "");
        perception::BoxObstacle box;
        if (b.Has("min") || b.Has("max")) {
          const planner::Box3 aabb = ReadBox(b);
          box.size = aabb.sizes();
          box.X_WB = Pose::Identity();
          box.X_WB.translation() = aabb.center();
        } else {
          box.size = Vector3(b, "size");
          if ((box.size.array() <= 0.0).any())
            Refuse(b.Field("size"), "every size must be positive");
          box.X_WB = ReadPose(b);
        }
        b.Done();
        s.obstacles.boxes.push_back(box);
      }
    }
    if (obstacles.Has("meshes")) {
      const YAML::Node meshes = obstacles.Get("meshes");
      if (!meshes.IsSequence()) Refuse("obstacles.meshes", "expected a list of meshes");
      for (std::size_t i = 0; i < meshes.size(); ++i) {
        const Section m(meshes[i], "obstacles.meshes[" + std::to_string(i) + "]");
        const std::string mesh_file = (folder / m.String("file")).lexically_normal().string();
        ScenarioMesh mesh;
        mesh.file = mesh_file;
        mesh.scale = m.Positive("scale", 1.0);
        mesh.X_WM = ReadPose(m);
        m.Done();
        s.mesh_files.push_back(std::move(mesh));
      }
    }
    obstacles.Done();
  }
  {
    const Section w = top.Map("workspace");
    s.bounds.workspace = ReadBox(w);
    w.Done();
  }
  {
    const Section p = top.Map("placements");
    if (p.Has("origin") && p.Get("origin").IsSequence()) {
      // A list of boxes (e.g. a corridor and a room): origins in their union.
      const YAML::Node list = p.Get("origin");
      if (list.size() == 0)
        Refuse("placements.origin", "expected a box or a list of boxes, got []");
      std::vector<planner::Box3> boxes;
      for (std::size_t i = 0; i < list.size(); ++i) {
        const Section o(list[i], "placements.origin[" + std::to_string(i) + "]");
        boxes.push_back(ReadBox(o, /*may_be_a_point=*/true));
        o.Done();
      }
      s.bounds.SetOriginBoxes(std::move(boxes));
    } else {
      const Section o = p.Map("origin");
      s.bounds.origin = ReadBox(o, /*may_be_a_point=*/true);
      o.Done();
    }
    s.bounds.rpy_min = Vector3(p, "rpy_min", Eigen::Vector3d::Zero());
    s.bounds.rpy_max = Vector3(p, "rpy_max", Eigen::Vector3d::Zero());
    if ((s.bounds.rpy_max.array() < s.bounds.rpy_min.array()).any()) {
      Refuse("placements.rpy_max", "every maximum must be at least its minimum");
    }
    p.Done();
  }
  // A scenario for serving only names no query; one that names a start names a goal too.
  s.has_query = top.Has("start") || top.Has("goal");
  if (s.has_query) {
    s.start = ReadEnd(top.Map("start"), nm);
    s.goal = ReadEnd(top.Map("goal"), nm);
  }
  if (top.Has("planner")) {
    const Section p = top.Map("planner");
    planner::RoadmapOptions& r = s.roadmap;
    r.placements_per_deformation =
        Count(p, "placements_per_deformation", r.placements_per_deformation, 1);
    r.neighbors = Count(p, "neighbors", r.neighbors, 1);
    r.enhancement_nodes = Count(p, "enhancement_nodes", r.enhancement_nodes, 0);
    r.walk_reflections = Count(p, "walk_reflections", r.walk_reflections, 0);
    r.walk_steps = Count(p, "walk_steps", r.walk_steps, 1);
    r.query_connections = Count(p, "query_connections", r.query_connections, 1);
    r.shortcut_attempts = Count(p, "shortcut_attempts", r.shortcut_attempts, 0);
    if (p.Has("check_step")) r.check_step = p.Positive("check_step", 0.0);
    if (p.Has("cell_size")) r.cell_size = p.Positive("cell_size", 0.0);
    s.seed = static_cast<std::uint64_t>(Count(p, "seed", 1, 0));
    p.Done();
  }
  if (top.Has("library")) {
    const Section l = top.Map("library");
    s.library.samples = Count(l, "samples", s.library.samples, 1);
    s.library.neighbors = Count(l, "neighbors", s.library.neighbors, 1);
    s.library.max_step_displacement =
        l.Positive("max_step_displacement", s.library.max_step_displacement);
    s.library.seed = static_cast<std::uint64_t>(Count(l, "seed", 1, 0));
    l.Done();
  }
  if (top.Has("budget")) {
    const Section b = top.Map("budget");
    s.budget.max_collision_checks =
        static_cast<std::size_t>(Count(b, "max_collision_checks", 200000, 1));
    s.budget.max_nodes = static_cast<std::size_t>(Count(b, "max_nodes", 100000, 2));
    s.budget.max_new_nodes = static_cast<std::size_t>(
        Count(b, "max_new_nodes", static_cast<int>(s.budget.max_new_nodes), 1));
    s.budget.max_new_edges = static_cast<std::size_t>(
        Count(b, "max_new_edges", static_cast<int>(s.budget.max_new_edges), 1));
    // 0 (the default): no memory bound offline; deformd serve gives each object one.
    s.budget.max_memory_bytes = static_cast<std::size_t>(Count(b, "max_memory_mb", 0, 0)) << 20;
    b.Done();
  }
  s.limits.m_velocity = Eigen::VectorXd::Constant(nm, 0.05);
  s.limits.m_acceleration = Eigen::VectorXd::Constant(nm, 0.1);
  if (top.Has("limits")) {
    const Section l = top.Map("limits");
    if (l.Has("m_velocity")) s.limits.m_velocity = Numbers(l, "m_velocity", nm);
    if (l.Has("m_acceleration")) s.limits.m_acceleration = Numbers(l, "m_acceleration", nm);
    if (l.Has("placement_velocity"))
      s.limits.placement_velocity = Numbers(l, "placement_velocity", 6);
    if (l.Has("placement_acceleration")) {
      s.limits.placement_acceleration = Numbers(l, "placement_acceleration", 6);
    }
    s.sample_rate_hz = l.Positive("sample_rate_hz", s.sample_rate_hz);
    l.Done();
    for (const Eigen::VectorXd* v : {&s.limits.m_velocity, &s.limits.m_acceleration}) {
      if ((v->array() <= 0.0).any())
        Refuse("limits", "every velocity and acceleration limit must be positive");
    }
    if ((s.limits.placement_velocity.array() <= 0.0).any() ||
        (s.limits.placement_acceleration.array() <= 0.0).any()) {
      Refuse("limits", "every velocity and acceleration limit must be positive");
    }
  }
  top.Done();
  return s;
}

}  // namespace

Scenario ReadScenario(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error("scenario " + path +
                             ": cannot be read (missing file or no permission)");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("scenario " + path + ": not valid YAML: " + e.what());
  }
  try {
    return ReadFields(root, path);
  } catch (const yaml_fields::FieldError& e) {
    throw std::runtime_error("scenario " + path + ": field '" + e.field() + "': " + e.problem());
  }
}

}  // namespace deformd::service
