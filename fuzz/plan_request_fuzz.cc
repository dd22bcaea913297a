// libFuzzer target: the plan request's validation (service/src/plan_request.cc). Every field of a
// Plan_Request is drawn from the input (strings, sequences of any length, any double bit pattern);
// the validation must answer without crashing, and what it accepts must be finite and in range.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <variant>

#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/plan_request.h"

namespace {

using deformd::service::ObjectConfig;
using deformd::service::ServiceConfig;

ServiceConfig MakeConfig() {
  ServiceConfig c;
  c.workspace.min = {-1.0, -1.0, 0.0};
  c.workspace.max = {1.0, 1.0, 1.5};
  for (const auto& spec :
       {deformd::planner::PaperSteelPlate(), deformd::planner::PaperSplinePlate()}) {
    ObjectConfig o;
    o.id = spec.name.empty() ? "plate" : spec.name;
    o.spec = spec;
    const Eigen::Vector3d lo(-1, -1, 0), hi(1, 1, 1.5);
    o.bounds.workspace = deformd::planner::Box3(lo, hi);
    o.bounds.origin = deformd::planner::Box3(lo, hi);
    c.objects.push_back(o);
  }
  c.objects[1].id = "spline";
  return c;
}

double AnyDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: {
      const std::uint64_t bits = in.ConsumeIntegral<std::uint64_t>();
      double v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    case 1:
      return in.ConsumeFloatingPointInRange<double>(-2.0, 2.0);
    case 2:
      return in.ConsumeProbability<double>();
    default:
      return in.ConsumeFloatingPoint<double>();
  }
}

void FillPose(FuzzedDataProvider& in, geometry_msgs::msg::Pose& p) {
  p.position().x(AnyDouble(in));
  p.position().y(AnyDouble(in));
  p.position().z(AnyDouble(in));
  p.orientation().x(AnyDouble(in));
  p.orientation().y(AnyDouble(in));
  p.orientation().z(AnyDouble(in));
  p.orientation().w(AnyDouble(in));
}

std::vector<double> AnyValues(FuzzedDataProvider& in) {
  std::vector<double> v(in.ConsumeIntegralInRange<std::size_t>(0, in.ConsumeBool() ? 4 : 4096));
  for (double& x : v) x = AnyDouble(in);
  return v;
}

}  // namespace

// The one function of config.cc the validation calls: this target links plan_request.cc alone,
// without the configuration's YAML parser.
const deformd::service::ObjectConfig* deformd::service::ServiceConfig::FindObject(
    const std::string& id) const {
  for (const ObjectConfig& o : objects) {
    if (o.id == id) return &o;
  }
  return nullptr;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ServiceConfig config = MakeConfig();
  FuzzedDataProvider in(data, size);
  deformd::srv::Plan_Request r;
  const int which = in.ConsumeIntegralInRange<int>(0, 2);
  r.object_id(which == 0   ? config.objects[0].id
              : which == 1 ? config.objects[1].id
                           : in.ConsumeRandomLengthString(1 << 16));
  r.start_from_last_trajectory(in.ConsumeBool());
  r.start_constraint(AnyValues(in));
  FillPose(in, r.start_pose());
  r.goal_constraint(AnyValues(in));
  FillPose(in, r.goal_pose());
  r.deadline_s(AnyDouble(in));
  r.stream_rate_hz(AnyDouble(in));
  r.velocity_scaling(AnyDouble(in));
  r.acceleration_scaling(AnyDouble(in));
  r.seed(in.ConsumeIntegral<std::uint64_t>());
  // The enum's values and beyond: on the wire it is any uint32.
  r.quality(static_cast<deformd::srv::PathQuality>(
      in.ConsumeBool() ? in.ConsumeIntegralInRange<std::uint32_t>(0, 3)
                       : in.ConsumeIntegral<std::uint32_t>()));
  const auto v = deformd::service::ValidatePlanRequest(r, config);
  if (const auto* ok = std::get_if<deformd::service::ValidatedPlanRequest>(&v)) {
    if (!std::isfinite(ok->deadline_s) || !(ok->deadline_s > 0) ||
        !ok->X_WO_goal.matrix().allFinite() || !ok->goal_constraint.allFinite() ||
        !(ok->velocity_scaling > 0 && ok->velocity_scaling <= 1) ||
        (ok->quality != deformd::planner::PathQuality::kBest &&
         ok->quality != deformd::planner::PathQuality::kFirst)) {
      __builtin_trap();
    }
  } else {
    const auto& refusal = std::get<deformd::service::RequestRefusal>(v);
    // Said in words, and never echoing the request's text unbounded.
    if (refusal.message.empty() || refusal.message.size() > 4096) __builtin_trap();
  }
  return 0;
}
