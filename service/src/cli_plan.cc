#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/service/cli.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_options.h"
#include "deformd/service/message_text.h"

namespace deformd::service {
namespace {

struct PlanOptions {
  DdsOptions dds;
  std::string object;
  std::vector<double> start;
  std::vector<double> start_pose{0, 0, 0, 0, 0, 0, 1};
  std::vector<double> goal;
  std::vector<double> goal_pose{0, 0, 0, 0, 0, 0, 1};
  bool from_last = false;
  double deadline_s = 1.0;
  double rate_hz = 100.0;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  std::uint64_t seed = 0;
  double timeout_s = 10.0;
  bool json = false;
  planner::PathQuality quality = planner::PathQuality::kBest;
};

// x,y,z or x,y,z,qx,qy,qz,qw (ROS order) into a Pose message.
geometry_msgs::msg::Pose ToPose(const std::vector<double>& v, const std::string& option) {
  if (v.size() != 3 && v.size() != 7) {
    throw std::runtime_error(option +
                             " takes x,y,z or x,y,z,qx,qy,qz,qw (m; unit quaternion), got " +
                             std::to_string(v.size()) + " numbers");
  }
  geometry_msgs::msg::Pose p;
  p.position().x(v[0]);
  p.position().y(v[1]);
  p.position().z(v[2]);
  p.orientation().w(1.0);
  if (v.size() == 7) {
    p.orientation().x(v[3]);
    p.orientation().y(v[4]);
    p.orientation().z(v[5]);
    p.orientation().w(v[6]);
  }
  return p;
}

void RunPlan(const PlanOptions& o, int& exit_code) {
  if (!std::isfinite(o.timeout_s) || o.timeout_s <= 0.0 || o.timeout_s > 3600.0) {
    throw std::runtime_error("--timeout must be between 0 and 3600 seconds");
  }
  if (!o.from_last && o.start.empty()) {
    throw std::runtime_error("give --start (the start constraint values) or --from-last");
  }
  deformd::srv::Plan_Request r;
  r.object_id(o.object);
  r.start_from_last_trajectory(o.from_last);
  r.start_constraint(o.start);
  r.start_pose(ToPose(o.start_pose, "--start-pose"));
  r.goal_constraint(o.goal);
  r.goal_pose(ToPose(o.goal_pose, "--goal-pose"));
  r.deadline_s(o.deadline_s);
  r.stream_rate_hz(o.rate_hz);
  r.velocity_scaling(o.velocity_scaling);
  r.acceleration_scaling(o.acceleration_scaling);
  r.seed(o.seed);
  r.quality(o.quality == planner::PathQuality::kFirst ? deformd::srv::FIRST : deformd::srv::BEST);

  const auto timeout = std::chrono::milliseconds(static_cast<long long>(o.timeout_s * 1000.0));
  Client client(o.dds.profile, o.dds.domain_id,
                ClientQos{o.dds.exclusive_ownership, o.dds.liveliness_lease_s}, o.dds.security);
  if (!client.WaitForService(timeout)) {
    std::ostringstream what;
    what << "no deformd plan service on DDS domain " << o.dds.domain_id << " within " << o.timeout_s
         << " s: is deformd serving there with --config?";
    throw std::runtime_error(what.str());
  }
  const auto sent = std::chrono::steady_clock::now();
  auto reply = client.Plan(r, timeout);
  const double latency_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count();
  if (!reply) {
    std::ostringstream what;
    what << "no reply from deformd within " << o.timeout_s << " s";
    throw std::runtime_error(what.str());
  }
  if (o.json) {
    const nlohmann::json j = {{"status", PlanStatusName(reply->status())},
                              {"message", reply->message()},
                              {"invalid_field", reply->invalid_field()},
                              {"map_version", reply->map_version()},
                              {"plan_time_s", reply->plan_time_s()},
                              {"roadmap_nodes", reply->roadmap_nodes()},
                              {"roadmap_edges", reply->roadmap_edges()},
                              {"trajectory_duration_s", reply->trajectory_duration_s()},
                              {"distinct_deformations", reply->distinct_deformations()},
                              {"trajectory_id", reply->trajectory_id()},
                              {"validated", reply->validated()},
                              {"min_clearance_m", reply->min_clearance_m()},
                              {"quality", PathQualityName(reply->quality())},
                              {"length_bound", reply->length_bound()},
                              {"reply_latency_ms", latency_ms}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << PlanStatusName(reply->status()) << ": " << reply->message() << "\n";
    if (reply->status() == deformd::srv::SOLVED) {
      std::cout << "  plan time " << reply->plan_time_s() << " s, map version "
                << reply->map_version() << ", roadmap " << reply->roadmap_nodes() << " nodes / "
                << reply->roadmap_edges() << " edges, trajectory " << reply->trajectory_duration_s()
                << " s with " << reply->distinct_deformations() << " distinct deformations\n"
                << "  validated " << (reply->validated() ? "yes" : "no") << ", least clearance "
                << reply->min_clearance_m() << " m\n"
                << "  quality " << PathQualityName(reply->quality())
                << ": the fewest deformation changes of the roadmap, length at most "
                << reply->length_bound() << " x the shortest with as few\n";
    } else if (reply->map_version() != 0) {
      std::cout << "  map version " << reply->map_version() << "\n";
    }
    std::cout << "  reply latency " << latency_ms << " ms\n";
  }
  exit_code = reply->status() == deformd::srv::SOLVED ? 0 : 1;
}

}  // namespace

void AddPlanCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plan",
      "Ask a running deformd for a plan (rq/deformd/planRequest) and print its reply; exit 0 "
      "only when SOLVED");
  AddDdsOptions(*cmd, o->dds);
  AddClientQosOptions(*cmd, o->dds);
  cmd->add_option("--object", o->object, "Object to plan for, as deformd's configuration names it")
      ->required();
  cmd->add_option("--start", o->start,
                  "Start actuator constraint m, comma separated (the object's units: m, rad)")
      ->delimiter(',');
  cmd->add_option("--start-pose", o->start_pose,
                  "Start object pose X_WO: x,y,z[,qx,qy,qz,qw] in m (default: origin, identity)")
      ->delimiter(',');
  cmd->add_flag("--from-last", o->from_last,
                "Start where the last trajectory streamed to this client ended");
  cmd->add_option("--goal", o->goal, "Goal actuator constraint m, comma separated")
      ->delimiter(',')
      ->required();
  cmd->add_option("--goal-pose", o->goal_pose,
                  "Goal object pose X_WO: x,y,z[,qx,qy,qz,qw] in m (default: origin, identity)")
      ->delimiter(',');
  cmd->add_option("--deadline", o->deadline_s, "Planning time budget, s (default 1)");
  cmd->add_option("--rate", o->rate_hz, "Trajectory stream rate, Hz (default 100)");
  cmd->add_option("--velocity-scaling", o->velocity_scaling,
                  "Fraction (0, 1] of the velocity limits (default 1)");
  cmd->add_option("--acceleration-scaling", o->acceleration_scaling,
                  "Fraction (0, 1] of the acceleration limits (default 1)");
  cmd->add_option("--seed", o->seed, "Planner random seed (default 0: deformd chooses)");
  cmd->add_option("--timeout", o->timeout_s,
                  "Seconds to wait for the service and for the reply (default 10)");
  AddQualityOption(*cmd, &o->quality);
  cmd->add_flag("--json", o->json, "Print the reply as JSON");
  cmd->callback([o, &exit_code] { RunPlan(*o, exit_code); });
}

}  // namespace deformd::service
