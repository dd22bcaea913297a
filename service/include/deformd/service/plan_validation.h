// The trajectory deformd is about to stream, checked before it goes out (DESIGN.md §8): the
// time-parameterised samples cut back into segments the independent validator walks, so that what
// is validated is exactly what is streamed; the equilibrium branch of every sample; and the one
// place a validation becomes reply fields.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/planner/world.h"
#include "deformd/service/plan_service.h"

namespace deformd::service {

/// A planned path as it will be streamed: its samples (branch filled), the path they sample, and
/// which segment each sample lies on.
struct StreamedTrajectory {
  std::vector<planner::TrajectorySample> samples;
  /// The planner's path; every sample is a configuration of it (ValidateStreamedTrajectory checks).
  planner::PlannedPath path;
  /// For each sample: the segment of `path` it lies on.
  std::vector<std::size_t> sample_segment;
  /// For each segment of `path`: the samples it runs between (first <= last).
  std::vector<std::pair<std::size_t, std::size_t>> segment_samples;
};

/// Times `path` as planner::TimeParameterize does (the same samples) and finds each sample's
/// segment. A sample's branch is that of the library deformation nearest its state (blended
/// between the two planner states that bracket it, as the planner's own sampling blends them).
/// @throws std::invalid_argument as TimeParameterize does.
StreamedTrajectory PrepareStreamedTrajectory(const planner::PlannedPath& path,
                                             const planner::DeformationLibrary& library,
                                             const planner::MotionLimits& limits, double rate_hz);

/// The equilibrium branch of state x, as `library` numbers branches: that of the library
/// deformation whose state is nearest x; 0 for a model with one branch or an empty library.
int BranchOf(const planner::DeformationLibrary& library, const Eigen::VectorXd& x);

/// What the validator said about a streamed trajectory, in the words of a reply.
struct TrajectoryValidation {
  bool validated = false;
  /// Which check failed: "trajectory" (a sample off the path), or the validator's own:
  /// "collision", "clearance", "unknown_space", "workspace", "stability", "elastic_limit",
  /// "equilibrium", "branch", "continuity", "malformed"; empty when validated.
  std::string failed_check;
  /// Where it failed, in trajectory time and place; empty when validated.
  std::string where;
  /// The validator's reason, as it gave it.
  std::string reason;
  /// m, the least distance between the object's surface and anything occupied along the
  /// trajectory that the validation establishes; 0 when not validated.
  double min_clearance_m = 0.0;
  std::size_t equilibria_solved = 0;
  std::size_t collision_checks = 0;
  /// The verdict of a validation of this very trajectory in the same snapshot and workspace,
  /// found in a ValidationCache (equilibria_solved and collision_checks are then 0: this
  /// validation solved and checked nothing).
  bool reused = false;
  double seconds = 0.0;      // wall time of the validation.
  double cpu_seconds = 0.0;  // CPU time of the validation, on the thread that ran it.
};

/// Turns the validator's report on `streamed` into a TrajectoryValidation: where a failure lies
/// (the samples `located` names, else those its segment runs between: their times and the
/// object's place), which check failed, and the least clearance the validator measured.
TrajectoryValidation FromValidationReport(
    const planner::ValidationReport& report, const StreamedTrajectory& streamed,
    const std::optional<std::pair<std::size_t, std::size_t>>& located = std::nullopt);

/// Validates the trajectory that will be streamed: first that every sample is a configuration
/// of the path (its m and X_WO on its segment, as the validator interpolates them, and its grasp
/// frames those of m at X_WO), then the path itself with the independent validator
/// (planner::ValidatePath: equilibria re-solved, stability, elastic limits, branch continuity,
/// workspace and collision, at steps of at most half the map resolution) for `model` in the world
/// of `checker`, every surface point inside `workspace` (a workspace failure gives the box in
/// numbers). A failure is located between two samples by validating its segment again, cut at
/// its samples.
TrajectoryValidation ValidateStreamedTrajectory(const StreamedTrajectory& streamed,
                                                const planner::ElasticModel& model,
                                                const planner::CollisionChecker& checker,
                                                const planner::Box3& workspace);

/// Verdicts of trajectories that passed validation, each with the exact trajectory it was given
/// for (every sample and every planner state, compared bit for bit), the snapshot it was
/// validated in (held weakly: an entry whose snapshot is gone never matches) and the workspace.
/// The validation is a deterministic function of exactly these and of the object's model, which
/// is one per cache, so a trajectory found here would pass again with the same figures. Failed
/// validations are not kept. Least recently used entries go first, past `max_entries` or
/// `max_bytes` of trajectories. Thread-safe.
class ValidationCache {
 public:
  explicit ValidationCache(std::size_t max_entries = 4,
                           std::size_t max_bytes = std::size_t{16} << 20);

  /// The verdict given for `streamed` in `world` within `workspace`, if one is kept.
  std::optional<TrajectoryValidation> Find(const StreamedTrajectory& streamed,
                                           const std::shared_ptr<const void>& world,
                                           const planner::Box3& workspace);
  /// Keeps `verdict` (ignored unless validated) for `streamed` in `world` within `workspace`.
  void Store(const StreamedTrajectory& streamed, const std::shared_ptr<const void>& world,
             const planner::Box3& workspace, const TrajectoryValidation& verdict);

  std::size_t size() const;
  std::size_t bytes() const;  // of the trajectories kept.

 private:
  struct Entry {
    std::weak_ptr<const void> world;
    planner::Box3 workspace;
    StreamedTrajectory trajectory;
    TrajectoryValidation verdict;
    std::size_t bytes = 0;
  };
  const std::size_t max_entries_, max_bytes_;
  mutable std::mutex mutex_;
  std::list<Entry> entries_;  // most recently used first.
  std::size_t bytes_ = 0;
};

/// ValidateStreamedTrajectory for the object whose verdicts `cache` keeps, in the snapshot
/// `world` that `checker` answers for: a trajectory bit-identical to one validated in that same
/// snapshot and workspace gets that verdict again (reused), any other is validated and, when it
/// passes, kept. @pre checker answers for world.
TrajectoryValidation ValidateStreamedTrajectory(const StreamedTrajectory& streamed,
                                                const planner::ElasticModel& model,
                                                const planner::CollisionChecker& checker,
                                                const planner::Box3& workspace,
                                                const std::shared_ptr<const void>& world,
                                                ValidationCache* cache);

/// A box in numbers, for messages: "[x0, x1] x [y0, y1] x [z0, z1] m".
std::string BoxText(const planner::Box3& box);

/// CPU time (s) the calling thread has used so far.
double ThreadCpuSeconds();

/// The one place a validation becomes reply fields: validated and min_clearance_m; when it
/// failed, VALIDATION_FAILED, no trajectory, and the message says which check failed and where.
void ApplyValidation(const TrajectoryValidation& validation, PlanOutcome* outcome);

}  // namespace deformd::service
