// deformd serving an object with a `ros2` section: the trajectories a ROS 2 cell's controllers
// take arrive on the object's own topics: the JointTrajectory under the configured joint names
// and stamp (zero: start on receipt), and the two actuators' poses as a MultiDOFJointTrajectory
// whose transforms are the grip frames of the object model at every point, X_WA1 = X_WO·X_OA1
// and X_WA2 = X_WO·X_OA2(m), computed here from the model (planner::MakeModel), not taken from
// the message.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/topics.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "profile_under_test.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"
#include "trajectory_msgs/msg/MultiDOFJointTrajectoryPubSubTypes.h"

namespace deformd::testing {
namespace {

using JointTrajectoryType = trajectory_msgs::msg::JointTrajectoryPubSubType;
using ActuatorTrajectoryType = trajectory_msgs::msg::MultiDOFJointTrajectoryPubSubType;

planner::Pose FromTransform(const geometry_msgs::msg::Transform& t) {
  planner::Pose X = planner::Pose::Identity();
  X.translation() = Eigen::Vector3d(t.translation().x(), t.translation().y(), t.translation().z());
  X.linear() =
      Eigen::Quaterniond(t.rotation().w(), t.rotation().x(), t.rotation().y(), t.rotation().z())
          .toRotationMatrix();
  return X;
}

void ExpectSamePose(const planner::Pose& expected, const planner::Pose& actual,
                    const std::string& what) {
  EXPECT_LT((expected.translation() - actual.translation()).norm(), 1e-9) << what;
  EXPECT_LT((expected.rotation() - actual.rotation()).norm(), 1e-9) << what;
}

TEST(ActuatorTrajectory, ObjectTopicsCarryTheModelsGripFramesAndTheConfiguredNames) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kActuatorTrajectoryUdp, kActuatorTrajectoryShm);
  DeformdUnderTest deformd(domain, "actuators", 2, "", "",
                           "    ros2:\n"
                           "      joint_trajectory_topic: /plate_controller/joint_trajectory\n"
                           "      joint_names: [gap, x, y, z, rx, ry, rz]\n"
                           "      actuator_names: [left_gripper, right_gripper]\n"
                           "      stamp: zero\n");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));

  service::Participant participant(domain, "controllers");
  service::Topic<JointTrajectoryType> joint_topic(participant,
                                                  "rt/plate_controller/joint_trajectory");
  service::Topic<ActuatorTrajectoryType> actuator_topic(participant,
                                                        "rt/deformd/plate/actuator_trajectory");
  service::Reader<JointTrajectoryType> joints(joint_topic, service::kJointTrajectoryQos, 4,
                                              service::QueueOverflow::kDropOldest);
  service::Reader<ActuatorTrajectoryType> actuators(actuator_topic, service::kJointTrajectoryQos, 4,
                                                    service::QueueOverflow::kDropOldest);
  ASSERT_TRUE(joints.WaitForWriters(1, kSafety));
  ASSERT_TRUE(actuators.WaitForWriters(1, kSafety));

  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  ASSERT_TRUE(WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); }));
  const auto reply = client.Plan(ScenarioRequest(30.0), kSafety);
  ASSERT_TRUE(reply.has_value());
  ASSERT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();

  const auto joint = joints.queue().PopFor(kSafety);
  const auto actuator = actuators.queue().PopFor(kSafety);
  ASSERT_TRUE(joint.has_value());
  ASSERT_TRUE(actuator.has_value());
  const trajectory_msgs::msg::JointTrajectory& jt = joint->data;
  const trajectory_msgs::msg::MultiDOFJointTrajectory& mt = actuator->data;
  EXPECT_EQ(jt.joint_names(), (std::vector<std::string>{"gap", "x", "y", "z", "rx", "ry", "rz"}));
  EXPECT_EQ(jt.header().stamp().sec(), 0);
  EXPECT_EQ(jt.header().stamp().nanosec(), 0u);
  EXPECT_EQ(mt.header().stamp().sec(), 0);
  EXPECT_EQ(mt.header().frame_id(), "world");
  // Which request: the reply's trajectory id, in the JointTrajectory's frame_id.
  EXPECT_EQ(jt.header().frame_id(),
            "deformd/plate/trajectory/" + std::to_string(reply->trajectory_id()));
  EXPECT_EQ(mt.joint_names(), (std::vector<std::string>{"left_gripper", "right_gripper"}));
  ASSERT_EQ(mt.points().size(), jt.points().size());
  ASSERT_GT(jt.points().size(), 1u);

  const auto model = planner::MakeModel(service::LoadScenario(kScenario).object);
  for (std::size_t i = 0; i < jt.points().size(); ++i) {
    const auto& q = jt.points()[i].positions();
    ASSERT_EQ(q.size(), 7u);
    const Eigen::VectorXd m = Eigen::VectorXd::Constant(1, q[0]);
    const Eigen::Vector3d r(q[4], q[5], q[6]);
    planner::Pose X_WO = planner::Pose::Identity();
    X_WO.translation() = Eigen::Vector3d(q[1], q[2], q[3]);
    if (r.norm() > 0.0)
      X_WO.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
    const planner::GraspFrames grasp = model->ComputeGraspFrames(m);
    const auto& point = mt.points()[i];
    ASSERT_EQ(point.transforms().size(), 2u);
    ASSERT_EQ(point.velocities().size(), 2u);
    EXPECT_EQ(point.time_from_start().sec(), jt.points()[i].time_from_start().sec());
    EXPECT_EQ(point.time_from_start().nanosec(), jt.points()[i].time_from_start().nanosec());
    ExpectSamePose(X_WO * grasp.X_OA1, FromTransform(point.transforms()[0]),
                   "X_WA1 at point " + std::to_string(i));
    ExpectSamePose(X_WO * grasp.X_OA2, FromTransform(point.transforms()[1]),
                   "X_WA2 at point " + std::to_string(i));
  }
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
