// What the in-process service tests hand Planners for a scenario: its map as the OctoMap message
// deformd takes in, and its start-to-goal request as the plan service validates it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/config.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "octomap_msgs/msg/Octomap.h"

namespace deformd::testing {

/// The scenario's map (ScenarioMap, with `extra` boxes) as a binary OcTree message.
inline octomap_msgs::msg::Octomap ScenarioMapMessage(const service::Scenario& scenario,
                                                     const perception::Scene& extra = {}) {
  const std::string bytes = perception::EncodeOctomapBinary(service::ScenarioMap(scenario, extra));
  octomap_msgs::msg::Octomap m;
  m.binary(true);
  m.id("OcTree");
  m.resolution(scenario.resolution);
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

/// The scenario's start and goal for `object` within `deadline_s`, streamed at 50 Hz.
inline service::ValidatedPlanRequest ScenarioRequest(const service::ObjectConfig& object,
                                                     const service::Scenario& scenario,
                                                     double deadline_s) {
  service::ValidatedPlanRequest r;
  r.object = &object;
  r.start_constraint = scenario.start.m;
  r.X_WO_start = scenario.start.X_WO;
  r.goal_constraint = scenario.goal.m;
  r.X_WO_goal = scenario.goal.X_WO;
  r.deadline_s = deadline_s;
  r.stream_rate_hz = 50.0;
  return r;
}

}  // namespace deformd::testing
