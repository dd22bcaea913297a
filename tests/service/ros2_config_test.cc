// The configuration keys of a ROS 2 cell: dds.map_durability, each object's ros2 section (topics,
// joint and actuator names, stamp) and the top-level ros2 node name and namespace; defaults, and
// each wrong value refused with its field and what is wrong.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "deformd/service/config.h"
#include "service_config_text.h"

namespace deformd::service {
namespace {

const std::string kConfigDir = DEFORMD_SOURCE_DIR "/deploy/config";

std::string Config(const std::string& dds_extra, const std::string& object_extra,
                   const std::string& top_extra = "") {
  return "dds: {domain_id: 20, profile: ../fastdds/udp_loopback.xml" + dds_extra +
         "}\n"
         "objects:\n"
         "  - id: plate\n"
         "    object_file: ../objects/paper-steel-plate.yaml\n"
         "    library: /tmp/plate.dlib\n" +
         object_extra + "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n" + top_extra;
}

std::string Refusal(const std::string& text) { return testing::ConfigRefusal(text, kConfigDir); }

TEST(Ros2Config, DefaultsAreLatchedMapsAndTopicsUnderTheObjectsName) {
  const ServiceConfig c = ParseServiceConfig(Config("", ""), kConfigDir);
  EXPECT_EQ(c.map_durability, MapDurability::kTransientLocal);
  EXPECT_EQ(c.ros2_node_name, "deformd");
  EXPECT_EQ(c.ros2_node_namespace, "/");
  const ObjectRos2Outputs& r = c.objects[0].ros2;
  EXPECT_EQ(r.joint_trajectory_topic, "rt/deformd/plate/joint_trajectory");
  EXPECT_EQ(r.actuator_trajectory_topic, "rt/deformd/plate/actuator_trajectory");
  EXPECT_TRUE(r.joint_names.empty());
  EXPECT_EQ(r.actuator_names[0], "actuator_1");
  EXPECT_EQ(r.actuator_names[1], "actuator_2");
  EXPECT_FALSE(r.stamp_zero);
}

TEST(Ros2Config, DefaultTopicsTurnAnIdIntoAValidRos2Name) {
  const ServiceConfig c = ParseServiceConfig(
      Config("", "").replace(Config("", "").find("id: plate"), 9, "id: 3-point-plate"), kConfigDir);
  EXPECT_EQ(c.objects[0].ros2.joint_trajectory_topic, "rt/deformd/_3_point_plate/joint_trajectory");
}

TEST(Ros2Config, ReadsEveryKey) {
  const ServiceConfig c =
      ParseServiceConfig(Config(", map_durability: volatile",
                                "    ros2:\n"
                                "      joint_trajectory_topic: /plate_controller/joint_trajectory\n"
                                "      actuator_trajectory_topic: /arms/follow\n"
                                "      joint_names: [gap, x, y, z, rx, ry, rz]\n"
                                "      actuator_names: [left, right]\n"
                                "      stamp: zero\n",
                                "ros2: {node_name: cell_planner, node_namespace: /cell_1}\n"),
                         kConfigDir);
  EXPECT_EQ(c.map_durability, MapDurability::kVolatile);
  EXPECT_EQ(c.ros2_node_name, "cell_planner");
  EXPECT_EQ(c.ros2_node_namespace, "/cell_1");
  const ObjectRos2Outputs& r = c.objects[0].ros2;
  EXPECT_EQ(r.joint_trajectory_topic, "rt/plate_controller/joint_trajectory");
  EXPECT_EQ(r.actuator_trajectory_topic, "rt/arms/follow");
  EXPECT_EQ(r.joint_names, (std::vector<std::string>{"gap", "x", "y", "z", "rx", "ry", "rz"}));
  EXPECT_EQ(r.actuator_names[1], "right");
  EXPECT_TRUE(r.stamp_zero);
}

TEST(Ros2Config, RefusesWhatIsWrongNamingTheField) {
  EXPECT_EQ(Refusal(Config(", map_durability: latched", "")),
            "dds.map_durability: must be transient_local (maps latched by their publisher, e.g. "
            "octomap_server with latch: true) or volatile (latch: false), got 'latched'");
  EXPECT_EQ(Refusal(Config("", "    ros2: {joint_trajectory_topic: arm/joint_trajectory}\n")),
            "objects[0].ros2.joint_trajectory_topic: must be an absolute ROS 2 topic name such as "
            "/arm_controller/joint_trajectory (letters, digits and _ between slashes), got "
            "'arm/joint_trajectory'");
  EXPECT_EQ(Refusal(Config("", "    ros2: {joint_names: [gap, x]}\n")),
            "objects[0].ros2.joint_names: must be a list of 7 names");
  EXPECT_EQ(Refusal(Config("", "    ros2: {actuator_names: [left, left]}\n")),
            "objects[0].ros2.actuator_names[1]: 'left' is used twice");
  EXPECT_EQ(Refusal(Config("", "    ros2: {stamp: now}\n")),
            "objects[0].ros2.stamp: must be planned_start (the wall-clock time the trajectory "
            "starts) or zero (start on receipt), got 'now'");
  EXPECT_EQ(
      Refusal(Config("", "    ros2: {actuator_trajectory_topic: /deformd/joint_trajectory}\n")),
      "objects[0].ros2: topic /deformd/joint_trajectory is already used by deformd");
  EXPECT_EQ(Refusal(Config("", "", "ros2: {node_name: 9lives}\n")),
            "ros2.node_name: must be a ROS 2 node name (letters, digits and _, not starting with a "
            "digit), got '9lives'");
  EXPECT_EQ(Refusal(Config("", "", "ros2: {node_namespace: cell}\n")),
            "ros2.node_namespace: must be / or an absolute ROS 2 namespace such as /cell_1, got "
            "'cell'");
}

}  // namespace
}  // namespace deformd::service
