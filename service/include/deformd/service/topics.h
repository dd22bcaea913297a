// deformd's DDS endpoints: ROS 2 topic names ("rt/" topics, "rq/"+"rr/" service pairs, as
// rmw_fastrtps maps them) and the QoS each uses (DESIGN.md §7). Server and clients both use these.
#pragma once

#include "deformd/service/dds_entities.h"

namespace deformd::service {

/// OctoMaps in, as octomap_server publishes them: octomap_msgs::msg::dds_::Octomap_.
inline constexpr const char* kOctomapTopic = "rt/octomap_binary";
/// The planning service (ROS 2 service "deformd/plan"): deformd::srv::dds_::Plan_Request_ and
/// Plan_Response_, replies matched to requests by DDS sample identity.
inline constexpr const char* kPlanRequestTopic = "rq/deformd/planRequest";
inline constexpr const char* kPlanReplyTopic = "rr/deformd/planReply";
/// deformd's own trajectory stream: deformd::msg::dds_::TrajectoryChunk_.
inline constexpr const char* kTrajectoryTopic = "rt/deformd/trajectory";
/// The same trajectory for ros2_control: trajectory_msgs::msg::dds_::JointTrajectory_.
inline constexpr const char* kJointTrajectoryTopic = "rt/deformd/joint_trajectory";
/// The heartbeat: deformd::msg::dds_::ServiceStatus_.
inline constexpr const char* kStatusTopic = "rt/deformd/status";

/// octomap_server's latched map: RELIABLE, TRANSIENT_LOCAL, depth 1. Asynchronous writes, since a
/// map is far larger than one datagram.
inline constexpr EndpointQos kOctomapQos{true, true, 1, true};
/// ROS 2 services' default (rmw_qos_profile_services_default): RELIABLE, VOLATILE, depth 10.
inline constexpr EndpointQos kServiceQos{true, false, 10, false};
/// The same for the service's reply writer, with heartbeats on demand: each reply goes out right
/// after a heartbeat, so a client's reply reader of another vendor, new since the last reply,
/// does not take the reply for history (see kJointTrajectoryQos).
inline constexpr EndpointQos kServiceReplyQos{true, false, 10, false, true};
/// Trajectory streams: RELIABLE, VOLATILE, the last 4000 chunks (8 s at 500 Hz, 4 s at 1 kHz),
/// within the writer's default resource_limits.max_samples (5000). Not KEEP_ALL: with keep-all, a
/// matched controller that stops acknowledging fills the writer's history (max_samples), and every
/// write then blocks for Fast DDS's max_blocking_time and fails, starving every client's stream;
/// with keep last, writes never wait, and such a controller, once it goes on, gets the chunks still
/// kept (the final marker among them) and a gap in the chunks' sequence numbers for the rest.
/// Heartbeats on demand: the streamer sends every reader one just before a stream's first chunk,
/// for the reason given at kJointTrajectoryQos.
inline constexpr EndpointQos kTrajectoryQos{true, false, 4000, false, true};
/// The whole JointTrajectory, sent once per stream: RELIABLE, VOLATILE, the last 10 (ROS 2's
/// default profile), written asynchronously since a long trajectory is far larger than one
/// datagram. Not KEEP_ALL, for the reason above: a stopped ros2_control subscriber would pile up
/// trajectories until max_samples and then hold up the start of every stream.
/// Heartbeats on demand: the streamer sends every reader one just before each trajectory, since
/// a reader of another vendor may drop what arrives before its first heartbeat (see
/// trajectory_streamer.cc). Liveliness MANUAL_BY_TOPIC for that, compatible with the default.
inline constexpr EndpointQos kJointTrajectoryQos{true, false, 10, true, true};
/// The heartbeat: RELIABLE, TRANSIENT_LOCAL, depth 1, so a late subscriber gets the latest at once.
/// Liveliness MANUAL_BY_TOPIC, asserted by deformd every third of its lease (compatible with the
/// default AUTOMATIC readers): Fast DDS 2.9 readers that watch AUTOMATIC writers keep them all
/// alive while any one lives, so a dead deformd beside a live one would never be reported lost.
inline constexpr EndpointQos kStatusQos{true, true, 1, false, true};

}  // namespace deformd::service
