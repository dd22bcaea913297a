// The service configuration: the shipped deploy/config/deformd.yaml loads, and each wrong field is
// refused with its name and what is wrong.
#include "deformd/service/config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "service_config_text.h"

namespace deformd::service {
namespace {

const std::string kConfigDir = DEFORMD_SOURCE_DIR "/deploy/config";

// A valid configuration with `replace` substituted for the line that starts like it.
std::string ConfigText(const std::string& key = "", const std::string& line = "") {
  std::string text =
      "dds:\n"
      "  domain_id: 20\n"
      "  profile: ../fastdds/udp_loopback.xml\n"
      "objects:\n"
      "  - id: plate\n"
      "    object_file: ../objects/paper-steel-plate.yaml\n"
      "    library: /tmp/plate.dlib\n"
      "workspace:\n"
      "  min: [-1, -1, 0]\n"
      "  max: [1, 1, 1.5]\n"
      "workers: 2\n"
      "limits:\n"
      "  request_queue: 4\n"
      "log_level: info\n";
  if (!key.empty()) {
    const auto at = text.find(key);
    EXPECT_NE(at, std::string::npos) << key;
    const auto end = text.find('\n', at);
    text.replace(at, end - at, line);
  }
  return text;
}

std::string Refusal(const std::string& text) { return testing::ConfigRefusal(text, kConfigDir); }

TEST(ServiceConfig, ShippedDefaultLoads) {
  const ServiceConfig c = LoadServiceConfig(kConfigDir + "/deformd.yaml");
  EXPECT_EQ(c.domain_id, 20u);
  EXPECT_EQ(c.profile, DEFORMD_SOURCE_DIR "/deploy/fastdds/udp_loopback.xml");
  ASSERT_EQ(c.objects.size(), 2u);
  EXPECT_EQ(c.objects[0].id, "paper-steel-plate");
  EXPECT_EQ(c.objects[0].spec.constraints.size(), 1u);
  EXPECT_EQ(c.objects[0].library, DEFORMD_SOURCE_DIR "/var/paper-steel-plate.dlib");
  EXPECT_EQ(c.objects[0].roadmap, DEFORMD_SOURCE_DIR "/var/paper-steel-plate.roadmap");
  EXPECT_TRUE(c.objects[0].build_missing_library);
  // The settings are the scenario's: plan over DDS == plan-offline on it.
  EXPECT_EQ(c.objects[0].scenario, DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml");
  EXPECT_EQ(c.objects[0].object_file, DEFORMD_SOURCE_DIR "/deploy/objects/paper-steel-plate.yaml");
  EXPECT_EQ(c.objects[0].roadmap_options.placements_per_deformation, 60);
  EXPECT_EQ(c.objects[0].seed, 1u);
  EXPECT_EQ(c.objects[0].library_options.samples, 40);
  EXPECT_DOUBLE_EQ(c.objects[0].limits.m_velocity[0], 0.05);
  EXPECT_DOUBLE_EQ(c.objects[0].bounds.origin.min().x(), -0.3);
  // The §5.2 plate, with the ship-box scenario's settings.
  EXPECT_EQ(c.objects[1].id, "paper-spline-plate");
  EXPECT_EQ(c.objects[1].spec.constraints.size(), 3u);
  EXPECT_EQ(c.objects[1].scenario, DEFORMD_SOURCE_DIR "/deploy/scenarios/ship-box.yaml");
  EXPECT_EQ(c.objects[1].object_file, DEFORMD_SOURCE_DIR "/deploy/objects/paper-spline-plate.yaml");
  EXPECT_EQ(c.objects[1].library, DEFORMD_SOURCE_DIR "/var/paper-spline-plate.dlib");
  EXPECT_TRUE(c.objects[1].build_missing_library);
  EXPECT_EQ(c.workers, 2);
  EXPECT_EQ(c.request_queue, 16u);
  EXPECT_EQ(c.max_streams, 8u);
  EXPECT_EQ(LogLevelName(c.log_level), std::string("info"));
}

TEST(ServiceConfig, ValidTextParses) { EXPECT_EQ(Refusal(ConfigText()), "(accepted)"); }

TEST(ServiceConfig, WrongFieldsAreRefusedByName) {
  EXPECT_EQ(Refusal(ConfigText("  domain_id", "  domain_id: 300")),
            "dds.domain_id: must be an integer between 0 and 232, got 300");
  EXPECT_EQ(Refusal(ConfigText("  request_queue", "  request_queue: 0")),
            "limits.request_queue: must be an integer between 1 and 10000, got 0");
  EXPECT_EQ(Refusal(ConfigText("  request_queue", "  max_streams: 0")),
            "limits.max_streams: must be an integer between 1 and 1000, got 0");
  EXPECT_EQ(Refusal(ConfigText("workers", "workers: two")),
            "workers: must be an integer between 1 and 256");
  EXPECT_EQ(Refusal(ConfigText("log_level", "log_level: loud")),
            "log_level: must be one of debug, info, warning, error, got 'loud'");
  EXPECT_EQ(Refusal(ConfigText("  max:", "  max: [1, -2, 1.5]")),
            "workspace: min must be below max on every axis (axis 1: -1 >= -2)");
  EXPECT_EQ(Refusal(ConfigText("  profile", "  profile: ../fastdds/none.xml")),
            "dds.profile: no such file: " DEFORMD_SOURCE_DIR "/deploy/fastdds/none.xml");
  EXPECT_EQ(Refusal(ConfigText("log_level", "log_levl: info")),
            "log_levl: unknown field (expected one of dds, ha, limits, log_level, map_limits, "
            "objects, ros2, security, status_period_s, workers, workspace)");
  EXPECT_EQ(Refusal(ConfigText("  - id: plate", "  - id: plate\n    colour: red")),
            "objects[0].colour: unknown field (expected one of budget, build_missing_library, "
            "clearance, id, library, max_memory_mb, object_file, roadmap, ros2, scenario, "
            "unknown_space, workspace_roadmap)");
  const std::string missing =
      Refusal(ConfigText("    object_file", "    object_file: ../objects/none.yaml"));
  EXPECT_EQ(missing.rfind("objects[0].object_file: ", 0), 0u) << missing;
}

TEST(ServiceConfig, MapLimitsAreReadAndCheckedByName) {
  EXPECT_EQ(ParseServiceConfig(ConfigText(), kConfigDir).map_limits.max_memory_bytes,
            std::size_t{160} << 20);
  const ServiceConfig c = ParseServiceConfig(
      ConfigText("log_level",
                 "log_level: info\nmap_limits: {max_memory_mb: 96, max_nodes: 10, "
                 "max_occupied_leaves: 5, max_occupied_volume_m3: 2.5, "
                 "max_message_mb: 8, workspace_margin_m: 0}"),
      kConfigDir);
  EXPECT_EQ(c.map_limits.max_memory_bytes, std::size_t{96} << 20);
  EXPECT_EQ(c.map_limits.max_message_bytes, std::size_t{8} << 20);
  EXPECT_EQ(c.map_limits.max_nodes, 10u);
  EXPECT_EQ(c.map_limits.max_occupied_leaves, 5u);
  EXPECT_DOUBLE_EQ(c.map_limits.max_occupied_volume_m3, 2.5);
  EXPECT_DOUBLE_EQ(c.map_limits.workspace_margin_m, 0.0);
  EXPECT_EQ(Refusal(ConfigText("log_level", "log_level: info\nmap_limits: {max_memory_mb: 0}")),
            "map_limits.max_memory_mb: must be an integer between 1 and 65536, got 0");
  EXPECT_EQ(Refusal(ConfigText("log_level", "log_level: info\nmap_limits: {max_bytes: 1}")),
            "map_limits.max_bytes: unknown field (expected one of max_memory_mb, max_message_mb, "
            "max_nodes, max_occupied_leaves, max_occupied_volume_m3, workspace_margin_m)");
}

TEST(ServiceConfig, HaRoleStrengthAndLeaseAreReadAndCheckedByName) {
  const ServiceConfig alone = ParseServiceConfig(ConfigText(), kConfigDir);
  EXPECT_EQ(alone.ha.role, HaRole::kNone);
  EXPECT_EQ(alone.ha.ownership_strength, 0u);
  EXPECT_DOUBLE_EQ(alone.ha.peer_wait_s, alone.status_period_s + 3.0);
  EXPECT_DOUBLE_EQ(alone.liveliness_lease_s, 1.0);
  auto with = [](const std::string& lines) {
    return ConfigText("log_level", "log_level: info\n" + lines);
  };
  const ServiceConfig primary = ParseServiceConfig(with("ha: {role: primary}"), kConfigDir);
  EXPECT_EQ(primary.ha.role, HaRole::kPrimary);
  EXPECT_EQ(primary.ha.ownership_strength, 100u);
  const ServiceConfig standby = ParseServiceConfig(
      with("ha: {role: standby, ownership_strength: 7, peer_wait_s: 0.5}"), kConfigDir);
  EXPECT_EQ(standby.ha.role, HaRole::kStandby);
  EXPECT_EQ(standby.ha.ownership_strength, 7u);
  EXPECT_DOUBLE_EQ(standby.ha.peer_wait_s, 0.5);
  EXPECT_DOUBLE_EQ(
      ParseServiceConfig(ConfigText("  domain_id", "  domain_id: 20\n  liveliness_lease_s: 0.25"),
                         kConfigDir)
          .liveliness_lease_s,
      0.25);
  EXPECT_EQ(Refusal(with("ha: {role: backup}")),
            "ha.role: must be primary (the deformd whose replies and trajectories clients take), "
            "standby (takes over when the primary's liveliness lease runs out) or none, got "
            "'backup'");
  EXPECT_EQ(Refusal(with("ha: {ownership_strength: 5}")),
            "ha.ownership_strength: needs ha.role (primary or standby)");
  EXPECT_EQ(Refusal(with("ha: {role: primary, ownership_strength: 0}")),
            "ha.ownership_strength: must be an integer between 1 and 2147483647, got 0");
  EXPECT_EQ(Refusal(with("ha: {role: primary, lease: 1}")),
            "ha.lease: unknown field (expected one of ownership_strength, peer_wait_s, role)");
  EXPECT_EQ(Refusal(ConfigText("  domain_id", "  domain_id: 20\n  liveliness_lease_s: 0")),
            "dds.liveliness_lease_s: must be between 0.05 and 3600, got 0");
}

TEST(ServiceConfig, ScenarioGivesTheObjectAndItsPlanningSettings) {
  const ServiceConfig c = ParseServiceConfig(
      ConfigText("    object_file", "    scenario: ../scenarios/plate-u-hole.yaml"), kConfigDir);
  ASSERT_EQ(c.objects.size(), 1u);
  EXPECT_EQ(c.objects[0].object_file, DEFORMD_SOURCE_DIR "/deploy/objects/paper-steel-plate.yaml");
  EXPECT_EQ(c.objects[0].roadmap, "/tmp/plate.dlib.roadmap");
  EXPECT_EQ(c.objects[0].workspace_roadmap, "");  // none unless named.
  const ServiceConfig with_workspace = ParseServiceConfig(
      ConfigText("    library",
                 "    library: /tmp/plate.dlib\n    workspace_roadmap: ../../var/u.roadmap"),
      kConfigDir);
  EXPECT_EQ(with_workspace.objects[0].workspace_roadmap, DEFORMD_SOURCE_DIR "/var/u.roadmap");
  EXPECT_EQ(c.objects[0].budget.max_collision_checks, 100000u);
  EXPECT_EQ(Refusal(ConfigText("    object_file",
                               "    object_file: ../objects/cable.yaml\n"
                               "    scenario: ../scenarios/plate-u-hole.yaml")),
            "objects[0].object_file: " DEFORMD_SOURCE_DIR
            "/deploy/objects/cable.yaml is not the object of the scenario (" DEFORMD_SOURCE_DIR
            "/deploy/objects/paper-steel-plate.yaml); leave object_file out");
  const std::string bad =
      Refusal(ConfigText("    object_file", "    scenario: ../scenarios/none.yaml"));
  EXPECT_EQ(bad.rfind("objects[0].scenario: scenario ", 0), 0u) << bad;
  // Clearance and unknown space: the scenario's (2 mm, occupied), replaced by the object's own.
  ASSERT_EQ(c.objects.size(), 1u);
  EXPECT_EQ(c.objects[0].clearance, std::optional<double>(0.002));
  EXPECT_TRUE(c.objects[0].unknown_is_occupied);
  const ServiceConfig own =
      ParseServiceConfig(ConfigText("    library",
                                    "    library: /tmp/plate.dlib\n    clearance: 0.05\n"
                                    "    unknown_space: free"),
                         kConfigDir);
  EXPECT_EQ(own.objects[0].clearance, std::optional<double>(0.05));
  EXPECT_FALSE(own.objects[0].unknown_is_occupied);
  EXPECT_EQ(Refusal(ConfigText("    library",
                               "    library: /tmp/plate.dlib\n"
                               "    unknown_space: maybe")),
            "objects[0].unknown_space: must be occupied or free, got 'maybe'");
  EXPECT_EQ(Refusal(ConfigText("    object_file", "    library_x: 1")),
            "objects[0].library_x: unknown field (expected one of budget, build_missing_library, "
            "clearance, id, library, max_memory_mb, object_file, roadmap, ros2, scenario, "
            "unknown_space, workspace_roadmap)");
}

TEST(ServiceConfig, ObjectBudgetAndMemoryBoundOverTheScenarios) {
  const std::string scenario = "    scenario: ../scenarios/plate-u-hole.yaml";
  ServiceConfig c = ParseServiceConfig(ConfigText("    object_file", scenario), kConfigDir);
  EXPECT_EQ(c.objects[0].budget.max_new_nodes, planner::WorkBudget{}.max_new_nodes);
  EXPECT_EQ(c.objects[0].budget.max_new_edges, planner::WorkBudget{}.max_new_edges);
  EXPECT_EQ(c.objects[0].budget.max_memory_bytes, kDefaultMaxMemoryMb << 20);
  c = ParseServiceConfig(
      ConfigText("    object_file",
                 scenario +
                     "\n    max_memory_mb: 64\n    budget: {max_nodes: 9000, max_new_nodes: 300, "
                     "max_new_edges: 7000}"),
      kConfigDir);
  EXPECT_EQ(c.objects[0].budget.max_collision_checks, 100000u);  // the scenario's
  EXPECT_EQ(c.objects[0].budget.max_nodes, 9000u);
  EXPECT_EQ(c.objects[0].budget.max_new_nodes, 300u);
  EXPECT_EQ(c.objects[0].budget.max_new_edges, 7000u);
  EXPECT_EQ(c.objects[0].budget.max_memory_bytes, std::size_t{64} << 20);
  EXPECT_EQ(Refusal(ConfigText("    object_file", scenario + "\n    max_memory_mb: 4")),
            "objects[0].max_memory_mb: must be an integer between 16 and 1048576, got 4");
  EXPECT_EQ(Refusal(ConfigText("    object_file", scenario + "\n    budget: {max_new_node: 3}")),
            "objects[0].budget.max_new_node: unknown field (expected one of max_collision_checks, "
            "max_new_edges, max_new_nodes, max_nodes)");
}

TEST(ServiceConfig, WithoutScenarioPlacementsSpanTheWorkspace) {
  const ServiceConfig c = ParseServiceConfig(ConfigText(), kConfigDir);
  EXPECT_DOUBLE_EQ(c.objects[0].bounds.origin.min().x(), -1.0);
  EXPECT_DOUBLE_EQ(c.objects[0].bounds.workspace.max().z(), 1.5);
  EXPECT_EQ(c.objects[0].limits.m_velocity.size(), 1);
}

TEST(ServiceConfig, DuplicateObjectIdIsRefused) {
  const std::string text =
      ConfigText("workspace:",
                 "  - id: plate\n    object_file: ../objects/cable.yaml\n    library: /tmp/c.dlib\n"
                 "workspace:");
  EXPECT_EQ(Refusal(text), "objects[1].id: 'plate' is used twice");
}

TEST(ServiceConfig, MissingFileIsNamed) {
  try {
    LoadServiceConfig("/nonexistent/deformd.yaml");
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/deformd.yaml: cannot read the configuration file");
  }
}

}  // namespace
}  // namespace deformd::service
