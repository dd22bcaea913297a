// scenario_bench: every scenario of deploy/scenarios/ for N seeds, side by side with the paper's
// published figures (§5), with an OMPL PRM / LazyPRM baseline and with what a map change costs
// (DESIGN.md §1, §5). Prints Markdown tables, writes JSON and a PNG plot; progress on stderr.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench_plot.h"
#include "deformd/perception/collision_checker.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "map_change.h"
#include "ompl_baseline.h"
#include "path_quality.h"

namespace deformd::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Args {
  std::string scenarios = DEFORMD_SOURCE_DIR "/deploy/scenarios";
  std::vector<std::string> only;
  int seeds = 5;
  int ompl_seeds = 3;
  double ompl_seconds = 20.0;
  double deadline_seconds = 20.0;
  double minutes = 28.0;  // the whole run's wall time, shared out among the scenarios.
  std::vector<double> changes = {0.1, 1.0, 10.0};
  std::uint64_t seed = 1;
  int jobs = 2;
  bool quick = false;
  bool no_ompl = false;
  bool no_validate = false;
  bool no_changes = false;
  bool spread = false;
  std::string out_md, out_json, plot;
};

// The paper's figures (§5), SGI R10000.
struct PaperFigures {
  double seconds = 0.0;
  double nodes = 0.0;
  double components = 0.0;
  double minimisation_seconds = 0.0;  // §5.3 only.
  const char* where = "";
};
std::optional<PaperFigures> PaperFor(const std::string& name) {
  if (name == "plate-u-hole") return PaperFigures{22.7 * 60, 12500, 14, 0.0, "§5.1, Fig. 6"};
  if (name == "ship-box") return PaperFigures{4 * 3600 + 12 * 60, 33600, 12, 0.0, "§5.2, Fig. 8"};
  if (name == "pipe-base") return PaperFigures{14.2 * 60, 200, 3, 1.12, "§5.3, Fig. 11"};
  return std::nullopt;
}

// Median and 90th percentile (nearest rank) of values where a failure counts as +inf.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}
double Median(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  const std::size_t n = s.size();
  if (n % 2 == 1) return s[n / 2];
  if (!std::isfinite(s[n / 2])) return s[n / 2];
  return 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

std::string Fixed(double v, int digits) {
  if (std::isnan(v)) return "—";
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}
// A time in the unit that reads best; inf (a failure) as "> budget".
std::string Time(double seconds, double budget) {
  if (std::isnan(seconds)) return "—";
  if (!std::isfinite(seconds)) return "> " + Fixed(budget, 0) + " s";
  if (seconds < 1.0) return Fixed(seconds * 1e3, seconds < 0.01 ? 2 : 1) + " ms";
  if (seconds < 120.0) return Fixed(seconds, 2) + " s";
  if (seconds < 7200.0) return Fixed(seconds / 60.0, 1) + " min";
  return Fixed(seconds / 3600.0, 2) + " h";
}
std::string Ratio(double num, double den) {
  if (std::isnan(num) || std::isnan(den) || den <= 0.0 || !std::isfinite(den)) return "—";
  if (!std::isfinite(num)) return "> " + Fixed(num, 0);
  const double r = num / den;
  return Fixed(r, r < 10 ? 2 : (r < 1000 ? 1 : 0)) + "×";
}

struct SeedRun {
  std::uint64_t seed = 0;
  planner::PlanStats stats;  // the warm plan's, stages included.
  std::string status;
  bool solved = false;
  std::optional<bool> valid;  // validator verdict on the found path.
  std::string invalid_reason;
  double plan_seconds = 0.0;
  double plan_check_seconds = 0.0;  // of plan_seconds, inside CollisionChecker::InCollision.
  double requery_seconds = kInf;    // the same query again, same map: the fixed cost of a query.
  std::size_t requery_checks = 0;
  std::size_t nodes = 0, edges = 0, components = 0, collision_checks = 0;
  int distinct_deformations = 0;
  PathQuality quality;  // the warm plan's path, walked again (untimed).
};

// OMPL LazyPRM kept across the map changes of one seed: its re-plan after one change.
struct OmplReplan {
  bool ran = false;
  double clear_seconds = 0.0;  // LazyPRM::clearValidity.
  double seconds = kInf;       // clearValidity + the query; inf when unsolved.
  OmplRunResult r;
  PathQuality quality;
};

struct ChangeRun {
  double percent = 0.0;
  std::uint64_t seed = 0;
  std::size_t occupied = 0, freed = 0, filled = 0;
  double snapshot_seconds = 0.0;  // perception's cost of the new snapshot and its changed region.
  std::size_t region_boxes = 0;
  std::size_t nodes_marked = 0, edges_marked = 0, roadmap_nodes = 0, roadmap_edges = 0;
  // Of the nodes + edges re-opened, how many had been found blocked (rather than free), and the
  // changed region's boxes' total volume (m³).
  std::size_t blocked_reopened = 0;
  std::size_t resolved = 0, resolve_checks = 0;  // decided by ApplyChange against the new map.
  double region_volume = 0.0;
  double repair_seconds = kInf, rebuild_seconds = kInf;  // inf when no path was found.
  double apply_seconds = 0.0;
  double repair_check_seconds = 0.0, rebuild_check_seconds = 0.0;  // inside InCollision.
  planner::PlanStats repair_stats, rebuild_stats;
  // Every collision check behind the roadmap's validity before the change, redone on the new map.
  double recheck_seconds = 0.0;
  std::size_t recheck_checks = 0;
  bool repair_solved = false, rebuild_solved = false;
  std::optional<bool> repair_valid;
  std::string repair_invalid_reason;
  std::optional<bool> rebuild_valid;  // the lazy rebuild's path, same validator.
  std::string rebuild_invalid_reason;
  std::size_t repair_checks = 0, rebuild_checks = 0;
  PathQuality repair_quality;  // the repaired path, walked again on the new map (untimed).
  OmplReplan ompl;
};

struct OmplRun {
  std::string planner;
  std::uint64_t seed = 0;
  OmplRunResult r;
  PathQuality quality;  // its path, walked again (untimed).
  bool kept = false;    // LazyPRM kept for the seed's map changes (the same run as deformd's).
};

struct ScenarioReport {
  std::string name, file, model;
  std::string error;  // set when the scenario could not be run at all.
  std::size_t library_deformations = 0, library_edges = 0;
  double library_build_seconds = 0.0, library_load_seconds = 0.0, world_seconds = 0.0;
  std::size_t occupied_voxels = 0;
  double resolution = 0.0, check_step = 0.0;
  std::vector<double> minimisation_seconds;  // cold solves at random constraints.
  std::size_t minimisations_converged = 0;
  std::vector<SeedRun> runs;
  std::vector<ChangeRun> changes;
  std::vector<OmplRun> ompl;
  std::size_t max_collision_checks = 0;
  double seconds = 0.0;  // wall time of the whole scenario.
  double share = 0.0;    // its share of --minutes, s.
  std::string cut;       // what the share left out, in words; empty when nothing.

  std::vector<double> Warm() const {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.solved ? r.plan_seconds : kInf);
    return v;
  }
  std::vector<double> Cold() const {
    std::vector<double> v;
    for (const auto& r : runs) {
      v.push_back(r.solved ? library_build_seconds + world_seconds + r.plan_seconds : kInf);
    }
    return v;
  }
  std::vector<const ChangeRun*> ChangesAt(double percent) const {
    std::vector<const ChangeRun*> v;
    for (const auto& c : changes) {
      if (std::abs(c.percent - percent) < 1e-9) v.push_back(&c);
    }
    return v;
  }
};

void Progress(const std::string& scenario, const std::string& text) {
  std::cerr << "[" << scenario << "] " << text << "\n" << std::flush;
}

std::string TempFolder() {
  const fs::path dir =
      fs::temp_directory_path() / ("deformd-scenario-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir.string();
}

double CheckerBudgetSeconds(const Args& a) { return a.deadline_seconds; }

planner::PlanQuery QueryWithDeadline(const service::Scenario& s, double seconds) {
  planner::PlanQuery q = service::ScenarioQuery(s);
  q.budget.deadline =
      Clock::now() + std::chrono::microseconds(static_cast<std::int64_t>(seconds * 1e6));
  return q;
}

// Forwards every check to `inner` and times it, so a plan's time splits into collision checks and
// the rest; with `record`, keeps each check's shape key and placement (and one copy of each shape)
// so that exactly the same checks can be redone against another map.
class TimedChecker final : public planner::CollisionChecker {
 public:
  TimedChecker(const planner::CollisionChecker& inner, bool record)
      : inner_(inner), record_(record) {}

  bool InCollision(std::uint64_t key, const planner::Shape& shape,
                   const planner::Pose& X_WO) const override {
    planner::Box3 witness;
    return FindCollision(key, shape, X_WO, &witness);
  }
  bool FindCollision(std::uint64_t key, const planner::Shape& shape, const planner::Pose& X_WO,
                     planner::Box3* witness) const override {
    if (record_) {
      shapes_.try_emplace(key, shape);
      calls_.emplace_back(key, X_WO);
    }
    const auto t = Clock::now();
    const bool hit = inner_.FindCollision(key, shape, X_WO, witness);
    seconds_ += Since(t);
    return hit;
  }
  double resolution() const override { return inner_.resolution(); }
  std::uint64_t version() const override { return inner_.version(); }

  double seconds() const { return seconds_; }
  std::size_t recorded() const { return calls_.size(); }

  // Redoes every recorded check against `other`; returns the wall time.
  double Replay(const planner::CollisionChecker& other) const {
    const auto t = Clock::now();
    std::size_t hits = 0;
    for (const auto& [key, X] : calls_) hits += other.InCollision(key, shapes_.at(key), X);
    volatile std::size_t sink = hits;  // keeps the loop from being optimised away.
    (void)sink;
    return Since(t);
  }

 private:
  const planner::CollisionChecker& inner_;
  bool record_;
  mutable double seconds_ = 0.0;
  mutable std::map<std::uint64_t, planner::Shape> shapes_;
  mutable std::vector<std::pair<std::uint64_t, planner::Pose>> calls_;
};

// Seconds left until `t` (negative once past).
double Until(Clock::time_point t) {
  return std::chrono::duration<double>(t - Clock::now()).count();
}

void RunScenario(const std::string& file, const Args& args, const std::string& tmp,
                 Clock::time_point share_end, ScenarioReport* rep) {
  const auto scenario_t0 = Clock::now();
  service::Scenario scenario = service::LoadScenario(file);
  rep->name = scenario.name;
  rep->file = fs::path(file).filename().string();
  rep->resolution = scenario.resolution;
  rep->max_collision_checks = scenario.budget.max_collision_checks;
  const std::string& name = scenario.name;

  // Cold: the library built from nothing, with the scenario's options.
  auto model = planner::MakeModel(scenario.object);
  rep->model = std::string(model->type());
  planner::LibraryBuildOptions build = scenario.library;
  build.jobs = args.jobs;
  Progress(name, "building the library from nothing (" + std::to_string(build.samples) +
                     " samples, " + std::to_string(build.jobs) + " jobs)");
  auto t0 = Clock::now();
  // On a terminal one line counts up; in a log, a line per phase and every tenth of it.
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::string last_key;
  planner::DeformationLibrary built =
      planner::BuildLibrary(model, build, [&](const planner::LibraryBuildProgress& p) {
        const std::size_t tenth = p.total > 0 ? 10 * p.done / p.total : 10;
        if (tty && (p.done == p.total || p.done % 16 == 0)) {
          std::cerr << "\r[" << name << "] library " << p.phase << " " << p.done << "/" << p.total
                    << "   " << (p.done == p.total ? "\n" : "") << std::flush;
        } else if (!tty && std::string(p.phase) + std::to_string(tenth) != last_key) {
          last_key = std::string(p.phase) + std::to_string(tenth);
          Progress(name, std::string("library ") + p.phase + " " + std::to_string(p.done) + "/" +
                             std::to_string(p.total) + " (" + Time(Since(t0), 0) + ")");
        }
      });
  rep->library_build_seconds = Since(t0);
  const std::string lib_path = tmp + "/" + name + ".dlib";
  built.Save(lib_path);
  t0 = Clock::now();
  const planner::DeformationLibrary library = planner::DeformationLibrary::Load(lib_path, model);
  rep->library_load_seconds = Since(t0);
  rep->library_deformations = library.num_deformations();
  rep->library_edges = library.num_edges();
  Progress(name, "library: " + std::to_string(library.num_deformations()) + " deformations, " +
                     std::to_string(library.num_edges()) + " edges, built in " +
                     Time(rep->library_build_seconds, 0) + ", loaded in " +
                     Time(rep->library_load_seconds, 0));

  // The cost of one minimisation from nothing (the paper's §5.3 figure): random constraints.
  {
    planner::EquilibriumSolver solver(*model, library.build_options().solver);
    std::mt19937_64 rng(args.seed);
    const int n = args.quick ? 10 : 30;
    const auto tm = Clock::now();
    for (int i = 0; i < n && (i < 3 || Since(tm) < 10.0); ++i) {  // at most ~10 s of them.
      Eigen::VectorXd m(model->num_constraints());
      for (int j = 0; j < m.size(); ++j) {
        const auto& p = model->constraint_parameters()[j];
        m[j] = std::uniform_real_distribution<double>(p.min, p.max)(rng);
      }
      const auto ts = Clock::now();
      const planner::EquilibriumResult r = solver.SolveCold(m);
      rep->minimisation_seconds.push_back(Since(ts));
      if (r.converged()) ++rep->minimisations_converged;
    }
  }

  t0 = Clock::now();
  const auto world = service::BuildScenarioWorld(scenario);
  rep->world_seconds = Since(t0);
  rep->occupied_voxels = world->num_occupied_voxels();

  // Path quality, the same walk for deformd's paths and OMPL's (untimed): a fresh solver, the
  // planners' check step, a checker of its own on the map the path was planned in.
  double library_radius = 0.0;
  for (const auto& d : library.deformations()) {
    library_radius = std::max(library_radius, planner::ShapeRadius(d.shape));
  }
  auto quality_of = [&](const std::vector<PathMotion>& motions, const Eigen::VectorXd& x_start,
                        const auto& snapshot) {
    const perception::WorldCollisionChecker qc(
        snapshot, std::make_shared<perception::ShapeBvhCache>(std::size_t{16} << 20));
    PathQualityOptions o;
    o.check_step = rep->check_step > 0.0 ? rep->check_step : 0.5 * scenario.resolution;
    o.radius = library_radius;
    o.clearance_search = snapshot->clearance_margin() + 4.0 * scenario.resolution;
    return MeasurePath(motions, x_start, *model, library.build_options().solver, qc,
                       scenario.bounds.workspace, o);
  };
  auto ompl_problem = [&](const planner::CollisionChecker* ompl_checker) {
    OmplProblem problem;
    problem.model = model.get();
    problem.solver = library.build_options().solver;
    problem.checker = ompl_checker;
    problem.bounds = scenario.bounds;
    problem.check_step = rep->check_step > 0.0 ? rep->check_step : 0.5 * scenario.resolution;
    problem.start_m = scenario.start.m;
    problem.goal_m = scenario.goal.m;
    problem.start_X_WO = scenario.start.X_WO;
    problem.goal_X_WO = scenario.goal.X_WO;
    return problem;
  };

  // The OMPL runs come after the seeds; keep their budget out of the seeds' time.
  const double ompl_reserve =
      args.no_ompl ? 0.0 : 2.0 * args.ompl_seeds * (args.ompl_seconds + 1.0);
  double slowest_seed = 0.0;
  for (int i = 0; i < args.seeds; ++i) {
    if (i > 0 && Until(share_end) < slowest_seed + ompl_reserve) {
      rep->cut = std::to_string(i) + " of " + std::to_string(args.seeds) +
                 " seeds run: the scenario's share of --minutes (" + Time(rep->share, 0) +
                 ") was used up";
      Progress(name, "stopping after " + rep->cut);
      break;
    }
    const auto seed_t0 = Clock::now();
    SeedRun run;
    run.seed = args.seed + static_cast<std::uint64_t>(i);
    // Warm: the library in memory, a fresh map checker and BVH cache, a fresh roadmap.
    auto cache = std::make_shared<perception::ShapeBvhCache>();
    const perception::WorldCollisionChecker checker(world, cache);
    planner::RoadmapPlanner roadmap(library, scenario.bounds, scenario.roadmap, scenario.resolution,
                                    run.seed);
    rep->check_step = roadmap.check_step();
    const planner::PlanQuery query = QueryWithDeadline(scenario, CheckerBudgetSeconds(args));
    // Records every check, so the validity the roadmap holds can be redone on a changed map.
    const TimedChecker recorded(checker, !args.changes.empty());
    const planner::PlanResult res = roadmap.Plan(query, recorded);
    run.plan_check_seconds = recorded.seconds();
    run.stats = res.stats;
    run.status = planner::ToString(res.status);
    run.solved = res.solved();
    run.plan_seconds = res.stats.seconds;
    run.nodes = res.stats.nodes;
    run.edges = res.stats.edges;
    run.components = roadmap.NumComponents();
    run.collision_checks = res.stats.collision_checks;
    run.distinct_deformations = res.stats.distinct_deformations;
    if (run.solved && !args.no_validate) {
      const planner::ValidationReport v =
          planner::ValidatePath(res.path, library.model(), checker, scenario.bounds.workspace);
      run.valid = v.valid;
      run.invalid_reason = v.reason;
      run.quality = quality_of(MotionsOf(res.path), res.path.front().x, world);
    }
    // The roadmap as it stood after this query, for the cost-of-change copies below.
    std::string rm_path = tmp;
    rm_path.append("/")
        .append(name)
        .append("-")
        .append(std::to_string(run.seed))
        .append(".roadmap");
    if (run.solved) roadmap.Save(rm_path);
    if (run.solved) {
      const planner::PlanResult again =
          roadmap.Plan(QueryWithDeadline(scenario, CheckerBudgetSeconds(args)), checker);
      if (again.solved()) run.requery_seconds = again.stats.seconds;
      run.requery_checks = again.stats.collision_checks;
    }
    Progress(name,
             "seed " + std::to_string(run.seed) + " (" + std::to_string(i + 1) + "/" +
                 std::to_string(args.seeds) + "): " + run.status + " in " +
                 Time(run.plan_seconds, 0) + ", " + std::to_string(run.nodes) + " nodes, " +
                 std::to_string(run.collision_checks) + " checks" +
                 (run.valid ? (*run.valid ? ", valid" : ", INVALID: " + run.invalid_reason) : ""));
    if (run.solved) {
      Progress(name, "  the same query again, same map: " +
                         Time(run.requery_seconds, args.deadline_seconds) + ", " +
                         std::to_string(run.requery_checks) + " checks");
    }
    // OMPL LazyPRM in the same run, on the same map with a checker of its own: from nothing, then
    // kept across this seed's map changes (clearValidity after each), as a service would keep it.
    // Declared in this order so that the planner goes before the checkers it points to.
    const auto ompl_cache = std::make_shared<perception::ShapeBvhCache>(std::size_t{64} << 20);
    const perception::WorldCollisionChecker ompl_checker(world, ompl_cache);
    std::unique_ptr<perception::WorldCollisionChecker> ompl_checker2;  // the changed map's.
    std::unique_ptr<KeptOmplPlanner> ompl;
    if (!args.no_ompl && i < args.ompl_seeds) {
      OmplRun o;
      o.planner = ToString(OmplPlannerKind::kLazyPrm);
      o.seed = run.seed;
      o.kept = true;
      Progress(name, o.planner + " from nothing, kept for the map changes (budget " +
                         Fixed(args.ompl_seconds, 0) + " s)");
      try {
        ompl = std::make_unique<KeptOmplPlanner>(OmplPlannerKind::kLazyPrm,
                                                 ompl_problem(&ompl_checker));
        o.r = ompl->Solve(args.ompl_seconds);
      } catch (const std::exception& e) {  // the deformd rows stand; this run is a failure.
        o.r.status = std::string("not run: ") + e.what();
        ompl.reset();
      }
      if (o.r.solved && !args.no_validate)
        o.quality = quality_of(o.r.path, o.r.path_start_x, world);
      Progress(name, "  " + o.r.status + " in " + Time(o.r.seconds, 0) + ", " +
                         std::to_string(o.r.equilibria) + " equilibria, " +
                         std::to_string(o.r.roadmap_vertices) + " vertices" +
                         (o.quality.checked ? (o.quality.passed ? "; path re-checked: passed"
                                                                : "; path re-checked: FAILED, " +
                                                                      o.quality.reason)
                                            : ""));
      rep->ompl.push_back(o);
    }
    rep->runs.push_back(run);
    if (!run.solved) {
      slowest_seed = std::max(slowest_seed, Since(seed_t0));
      continue;
    }

    // The cost of change: the roadmap as it stood after this query (saved and loaded back), the
    // map changed near its path; repaired (ApplyChange, then the query) against the same roadmap
    // with all validity dropped (every check redone on the new map).
    auto replay = [&]() {
      return planner::RoadmapPlanner::Load(rm_path, library, scenario.bounds, scenario.roadmap);
    };
    const std::vector<Eigen::Vector3d> near =
        PathSurfacePoints(res.path, library.model(), scenario.resolution);
    bool first_change = true;
    for (double percent : args.changes) {
      ChangeRun c;
      c.percent = percent;
      c.seed = run.seed;
      // Filled voxels stay 2 voxels beyond the checker's margin (clearance and check step) from
      // the path's surface: a change near the path, not one that puts the path's own
      // configurations, its query ends among them, inside the clearance.
      const double margin = world->clearance_margin();
      const ChangedMap changed =
          ChangeMapNear(*world->map(), percent / 100.0, near, 2.0 * scenario.resolution + margin,
                        4.0 * scenario.resolution + margin, scenario.bounds.workspace, !args.spread,
                        run.seed * 7919 + 13);
      c.occupied = changed.occupied_before;
      c.freed = changed.freed;
      c.filled = changed.filled;
      auto ts = Clock::now();
      const auto world2 = perception::WorldSnapshot::Build(changed.map, perception::Scene{},
                                                           world->options(), world.get());
      c.snapshot_seconds = Since(ts);
      c.region_boxes = world2->changed_region().boxes.size();
      for (const auto& b : world2->changed_region().boxes) c.region_volume += b.volume();
      const perception::WorldCollisionChecker checker2(world2, cache);

      auto repaired = replay();
      c.roadmap_nodes = repaired->num_nodes();
      c.roadmap_edges = repaired->num_edges();
      using State = planner::RoadmapPlanner::CheckState;
      std::vector<State> before;
      for (const auto& n : repaired->nodes()) before.push_back(n.state);
      for (const auto& e : repaired->edges()) before.push_back(e.state);
      ts = Clock::now();
      const planner::ChangeReport marked =
          repaired->ApplyChange(world2->changed_region(), checker2);
      c.apply_seconds = Since(ts);
      std::size_t k = 0;
      for (const auto& n : repaired->nodes()) {
        c.blocked_reopened += before[k++] == State::kBlocked && n.state == State::kUnchecked;
      }
      for (const auto& e : repaired->edges()) {
        c.blocked_reopened += before[k++] == State::kBlocked && e.state == State::kUnchecked;
      }
      c.nodes_marked = marked.nodes_marked;
      c.edges_marked = marked.edges_marked;
      c.resolved = marked.nodes_resolved + marked.edges_resolved;
      c.resolve_checks = marked.checks;
      const TimedChecker timed2(checker2, false);
      const planner::PlanResult r1 =
          repaired->Plan(QueryWithDeadline(scenario, CheckerBudgetSeconds(args)), timed2);
      c.repair_check_seconds = timed2.seconds();
      c.repair_stats = r1.stats;
      c.repair_solved = r1.solved();
      c.repair_checks = r1.stats.collision_checks;
      if (r1.solved()) c.repair_seconds = c.apply_seconds + r1.stats.seconds;
      if (r1.solved() && !args.no_validate) {
        const planner::ValidationReport v =
            planner::ValidatePath(r1.path, library.model(), checker2, scenario.bounds.workspace);
        c.repair_valid = v.valid;
        c.repair_invalid_reason = v.reason;
      }
      repaired.reset();
      auto rebuilt = replay();
      const TimedChecker timed3(checker2, false);
      const planner::PlanResult r2 =
          rebuilt->Plan(QueryWithDeadline(scenario, CheckerBudgetSeconds(args)), timed3);
      c.rebuild_check_seconds = timed3.seconds();
      c.rebuild_stats = r2.stats;
      // All validity from scratch, eagerly: every check the roadmap's validity rests on, redone.
      c.recheck_checks = recorded.recorded();
      c.recheck_seconds = recorded.Replay(checker2);
      c.rebuild_solved = r2.solved();
      c.rebuild_checks = r2.stats.collision_checks;
      if (r2.solved()) c.rebuild_seconds = r2.stats.seconds;
      if (r2.solved() && !args.no_validate) {
        const planner::ValidationReport v =
            planner::ValidatePath(r2.path, library.model(), checker2, scenario.bounds.workspace);
        c.rebuild_valid = v.valid;
        c.rebuild_invalid_reason = v.reason;
      }
      if (r1.solved() && !args.no_validate) {
        c.repair_quality = quality_of(MotionsOf(r1.path), r1.path.front().x, world2);
      }
      if (ompl) {
        c.ompl.ran = true;
        try {
          if (!first_change) {
            // Back to the roadmap as it stood on this seed's map, so every change starts there.
            ompl->ChangeMap(&ompl_checker);
            (void)ompl->Solve(args.ompl_seconds);
          }
          ompl_checker2 = std::make_unique<perception::WorldCollisionChecker>(world2, ompl_cache);
          c.ompl.clear_seconds = ompl->ChangeMap(ompl_checker2.get());
          c.ompl.r = ompl->Solve(args.ompl_seconds);
          if (c.ompl.r.solved) c.ompl.seconds = c.ompl.clear_seconds + c.ompl.r.seconds;
          if (c.ompl.r.solved && !args.no_validate) {
            c.ompl.quality = quality_of(c.ompl.r.path, c.ompl.r.path_start_x, world2);
          }
        } catch (const std::exception& e) {
          c.ompl.r.status = std::string("not run: ") + e.what();
        }
        first_change = false;
        Progress(name, "  OMPL LazyPRM kept, after the change: " + c.ompl.r.status + " in " +
                           Time(c.ompl.seconds, args.ompl_seconds) + " (clearValidity " +
                           Time(c.ompl.clear_seconds, 0) + "), " +
                           std::to_string(c.ompl.r.equilibria) + " equilibria, " +
                           std::to_string(c.ompl.r.roadmap_vertices) + " vertices" +
                           (c.ompl.quality.checked && !c.ompl.quality.passed
                                ? "; path re-checked: FAILED, " + c.ompl.quality.reason
                                : ""));
      }
      Progress(name,
               "  change " + Fixed(percent, 1) + " % (" + std::to_string(c.freed) + " freed, " +
                   std::to_string(c.filled) + " filled): " + std::to_string(c.nodes_marked) +
                   " nodes and " + std::to_string(c.edges_marked) + " edges re-opened (" +
                   std::to_string(c.blocked_reopened) + " had been blocked; " +
                   std::to_string(c.resolved) + " resolved against the new map in " +
                   std::to_string(c.resolve_checks) + " checks; " + std::to_string(c.region_boxes) +
                   " changed boxes, " + Fixed(c.region_volume * 1e6, 0) + " cm³); repair " +
                   Time(c.repair_seconds, args.deadline_seconds) + " (" +
                   Time(c.repair_check_seconds, 0) + " in " + std::to_string(c.repair_checks) +
                   " checks), rebuild " + Time(c.rebuild_seconds, args.deadline_seconds) + " (" +
                   Time(c.rebuild_check_seconds, 0) + " in " + std::to_string(c.rebuild_checks) +
                   " checks), all " + std::to_string(c.recheck_checks) + " checks redone " +
                   Time(c.recheck_seconds, 0) +
                   (c.repair_valid && !*c.repair_valid
                        ? "; repaired path INVALID: " + c.repair_invalid_reason
                        : "") +
                   (c.rebuild_valid && !*c.rebuild_valid
                        ? "; rebuilt path INVALID: " + c.rebuild_invalid_reason
                        : "") +
                   (r1.solved() ? "" : "; repair unsolved: " + r1.message) +
                   (r2.solved() ? "" : "; rebuild unsolved: " + r2.message));
      rep->changes.push_back(c);
    }
    fs::remove(rm_path);
    slowest_seed = std::max(slowest_seed, Since(seed_t0));
  }

  if (!args.no_ompl) {
    perception::WorldCollisionChecker ompl_checker(
        world, std::make_shared<perception::ShapeBvhCache>(std::size_t{64} << 20));
    const OmplProblem problem = ompl_problem(&ompl_checker);
    for (int i = 0; i < args.ompl_seeds; ++i) {
      if (i > 0 && Until(share_end) < 2.0 * (args.ompl_seconds + 1.0)) {
        const std::string c = std::to_string(i) + " of " + std::to_string(args.ompl_seeds) +
                              " OMPL runs per planner: the scenario's share was used up";
        rep->cut += (rep->cut.empty() ? "" : "; ") + c;
        Progress(name, "stopping after " + c);
        break;
      }
      // LazyPRM ran beside each seed above (from nothing, then kept); PRM here.
      for (OmplPlannerKind kind : {OmplPlannerKind::kPrm}) {
        OmplRun o;
        o.planner = ToString(kind);
        o.seed = args.seed + static_cast<std::uint64_t>(i);
        Progress(name, std::string(o.planner) + " run " + std::to_string(i + 1) + "/" +
                           std::to_string(args.ompl_seeds) + " (budget " +
                           Fixed(args.ompl_seconds, 0) + " s)");
        try {
          o.r = RunOmplBaseline(kind, problem, args.ompl_seconds);
        } catch (const std::exception& e) {  // the deformd rows stand; this run is a failure.
          o.r.status = std::string("not run: ") + e.what();
        }
        Progress(name, "  " + o.r.status + " in " + Time(o.r.seconds, 0) + ", " +
                           std::to_string(o.r.validity_checks) + " validity checks, " +
                           std::to_string(o.r.equilibria) + " equilibria, " +
                           std::to_string(o.r.roadmap_vertices) + " vertices; evaluated " +
                           std::to_string(o.r.valid_states) + " valid, " +
                           std::to_string(o.r.refused_equilibrium) +
                           " unsolved/unstable/inadmissible, " +
                           std::to_string(o.r.refused_workspace) + " outside, " +
                           std::to_string(o.r.refused_collision) + " colliding");
        rep->ompl.push_back(o);
      }
    }
  }
  rep->seconds = Since(scenario_t0);
}

// ------------------------------------------------------------------------------------------------
// Output.

std::string MachineText() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model_name;
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model_name = line.substr(line.find(':') + 2);
      break;
    }
  }
  return std::to_string(std::thread::hardware_concurrency()) + " cores, " +
         (model_name.empty() ? "unknown CPU" : model_name);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

// The stages RoadmapPlanner::Plan reports, by name.
std::vector<std::pair<const char*, const planner::PlanStage*>> Stages(const planner::PlanStats& s) {
  return {{"query_ends", &s.query_ends},   {"growth", &s.growth},
          {"search", &s.search},           {"node_checks", &s.node_checks},
          {"edge_checks", &s.edge_checks}, {"shortcut", &s.shortcut}};
}

// Medians over seeds of each stage's seconds (and checks), for the warm plan and, at 1 %, the
// repair and the lazy rebuild; "InCollision" is the time inside the checker, of any stage.
std::string WhereTimeGoes(const std::vector<ScenarioReport>& reps, const Args& a) {
  std::ostringstream md;
  md << "\n### Where a query's time goes (medians over seeds: time (collision checks; for the "
        "search, searches run))\n\n"
     << "| scenario | query | total | query ends | growth | search | node checks | edge checks | "
        "shortcut + path | inside InCollision | rest |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& scenario, const std::string& what,
                 const std::vector<std::pair<const planner::PlanStats*, double>>& runs) {
    if (runs.empty()) return;
    std::vector<double> total, in_checks, rest;
    for (const auto& [st, ic] : runs) {
      total.push_back(st->seconds);
      in_checks.push_back(ic);
      double staged = 0.0;
      for (const auto& [name, stage] : Stages(*st)) staged += stage->seconds;
      rest.push_back(st->seconds - staged);
    }
    md << "| " << scenario << " | " << what << " | " << Time(Median(total), 0) << " | ";
    for (std::size_t k = 0; k < 6; ++k) {
      std::vector<double> t, n;
      for (const auto& [st, ic] : runs) {
        t.push_back(Stages(*st)[k].second->seconds);
        // The search makes no checks: how many searches ran instead.
        const planner::PlanStage& stage = *Stages(*st)[k].second;
        n.push_back(static_cast<double>(k == 2 ? stage.runs : stage.checks));
      }
      md << Time(Median(t), 0) << " (" << Fixed(Median(n), 0) << ") | ";
    }
    md << Time(Median(in_checks), 0) << " | " << Time(Median(rest), 0) << " |\n";
  };
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    std::vector<std::pair<const planner::PlanStats*, double>> warm, repair, rebuild;
    for (const auto& s : r.runs) warm.emplace_back(&s.stats, s.plan_check_seconds);
    const double pct = std::find(a.changes.begin(), a.changes.end(), 1.0) != a.changes.end()
                           ? 1.0
                           : (a.changes.empty() ? 0.0 : a.changes.front());
    for (const ChangeRun* c : r.ChangesAt(pct)) {
      repair.emplace_back(&c->repair_stats, c->repair_check_seconds);
      rebuild.emplace_back(&c->rebuild_stats, c->rebuild_check_seconds);
    }
    row(r.name, "warm", warm);
    row(r.name, "repair " + Fixed(pct, 1) + " %", repair);
    row(r.name, "lazy rebuild " + Fixed(pct, 1) + " %", rebuild);
  }
  md << "\n\"rest\" is the part of `Plan` outside the six stages (setup, bookkeeping).\n";
  return md.str();
}

// deformd beside OMPL LazyPRM run in the same seed: the first plan on a map neither has seen, and
// the re-plan after each change with LazyPRM's roadmap kept (clearValidity after the change).
std::string ServiceComparison(const std::vector<ScenarioReport>& reps, const Args& a) {
  std::ostringstream md;
  md << "\n### The comparison a service user makes: deformd against OMPL LazyPRM kept across map "
        "updates (same run, map, checker and change)\n\n"
     << "first plan = deformd's warm plan (library in memory, fresh roadmap, on a map it has not "
        "seen) against LazyPRM from nothing; re-plan = deformd's repair (`ApplyChange` + the "
        "query) against LazyPRM keeping its roadmap (`clearValidity()` + the same query: its "
        "start and goal stay in the roadmap). The change is the one of the cost-of-change table, "
        "drawn near deformd's path. Medians over the seeds both ran (paired); a failure counts "
        "as +∞.\n\n"
     << "| scenario | query | seeds | deformd (solved) | OMPL LazyPRM (solved) | LazyPRM "
        "equilibria "
        "| LazyPRM roadmap vertices | OMPL / deformd | goal |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  auto ratio_text = [&](double o, double d) {
    if (!std::isfinite(d)) return std::string("— (deformd unsolved)");
    if (!std::isfinite(o)) return "> " + Ratio(a.ompl_seconds, d) + " (OMPL unsolved)";
    return Ratio(o, d);
  };
  auto goal_text = [](double o, double d, double want) {
    if (!std::isfinite(d)) return std::string("no");
    const std::string w = "≥ " + Fixed(want, 0) + "×: ";
    if (!std::isfinite(o)) return w + "unknown (OMPL unsolved)";
    return w + (o / d >= want ? "yes" : "no");
  };
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    std::vector<double> d, o, eq, vx;
    std::size_t d_ok = 0, o_ok = 0;
    for (const auto& run : r.ompl) {
      if (!run.kept) continue;
      const auto s = std::find_if(r.runs.begin(), r.runs.end(),
                                  [&](const SeedRun& x) { return x.seed == run.seed; });
      if (s == r.runs.end()) continue;
      d.push_back(s->solved ? s->plan_seconds : kInf);
      o.push_back(run.r.solved ? run.r.seconds : kInf);
      d_ok += s->solved;
      o_ok += run.r.solved;
      eq.push_back(static_cast<double>(run.r.equilibria));
      vx.push_back(static_cast<double>(run.r.roadmap_vertices));
    }
    if (d.empty()) continue;
    const bool strict = r.name == "plate-u-hole" || r.name == "pipe-base";
    md << "| " << r.name << " | first plan | " << d.size() << " | "
       << Time(Median(d), a.deadline_seconds) << " (" << d_ok << "/" << d.size() << ") | "
       << Time(Median(o), a.ompl_seconds) << " (" << o_ok << "/" << o.size() << ") | "
       << Fixed(Median(eq), 0) << " | " << Fixed(Median(vx), 0) << " | "
       << ratio_text(Median(o), Median(d)) << " | "
       << goal_text(Median(o), Median(d), strict ? 100.0 : 10.0) << " |\n";
    for (double pct : a.changes) {
      std::vector<double> dr, orr, req, rvx;
      std::size_t dr_ok = 0, or_ok = 0;
      for (const ChangeRun* c : r.ChangesAt(pct)) {
        if (!c->ompl.ran) continue;
        dr.push_back(c->repair_seconds);
        orr.push_back(c->ompl.seconds);
        dr_ok += c->repair_solved;
        or_ok += c->ompl.r.solved;
        req.push_back(static_cast<double>(c->ompl.r.equilibria));
        rvx.push_back(static_cast<double>(c->ompl.r.roadmap_vertices));
      }
      if (dr.empty()) continue;
      const bool at1 = std::abs(pct - 1.0) < 1e-9;
      md << "| " << r.name << " | re-plan after " << Fixed(pct, 1) << " % | " << dr.size() << " | "
         << Time(Median(dr), a.deadline_seconds) << " (" << dr_ok << "/" << dr.size() << ") | "
         << Time(Median(orr), a.ompl_seconds) << " (" << or_ok << "/" << orr.size() << ") | "
         << Fixed(Median(req), 0) << " | " << Fixed(Median(rvx), 0) << " | "
         << ratio_text(Median(orr), Median(dr)) << " | "
         << (at1 ? goal_text(Median(orr), Median(dr), 100.0) : "—") << " |\n";
    }
  }
  return md.str();
}

// The quality of the paths of the comparison above, for both planners.
std::string QualityTable(const std::vector<ScenarioReport>& reps, const Args& a) {
  std::ostringstream md;
  md << "\n### Path quality beside the time (deformd's and OMPL's paths walked again the same "
        "way)\n\n"
     << "Each found path walked again with a fresh solver (each step from the previous one or "
        "from the planner's own state at the motion's end, whichever equilibrium is nearer), at "
        "steps that move no surface sample more than "
        "the check step, on the map it was planned for: every state a converged, stable, "
        "admissible equilibrium, inside the workspace and at least the checker's clearance from "
        "the map's obstacles (measured by `MeasureProximity`); \"re-checked\" counts "
        "the paths that passed; a path must also arrive at each of its states (OMPL: waypoints) in "
        "the shape the planner judged there, else it jumps equilibrium branch. distinct "
        "deformations = distinct constraint values among the path's segment ends (every OMPL "
        "waypoint is a new equilibrium); length = Σ d_d + d_r (§4.3, rotations scaled by the "
        "library's largest shape radius) over the segments; "
        "strain = the largest of stretch / limit and curvature / limit over the checked "
        "states; clearance = the least distance to the map's obstacles measured at the checked "
        "states (`MeasureProximity`; \"≥\" when nothing was within the distance searched). "
        "deformd's paths also go through the independent validator (`ValidatePath`). Medians "
        "over the paths that passed the re-check (strain: median, and the largest in "
        "brackets); a path that failed is counted in \"found\" only, and the first failure "
        "is named.\n\n"
     << "| scenario | query | planner | re-checked / found | validator | distinct deformations | "
        "length (m) | strain / limit | least clearance (mm) | first failure of the re-check |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& scenario, const std::string& query, const char* planner,
                 const std::vector<const PathQuality*>& qs, std::size_t found,
                 const std::string& validator) {
    if (found == 0) return;
    std::vector<double> dd, len, strain, clear;
    std::size_t passed = 0;
    double searched = 0.0, worst = 0.0;
    std::string failure;
    for (const PathQuality* q : qs) {
      if (!q->checked) continue;
      if (!q->passed) {
        if (failure.empty()) failure = q->reason;
        continue;  // figures of a path cut short at its failure would mislead.
      }
      ++passed;
      dd.push_back(q->distinct_deformations);
      len.push_back(q->length);
      strain.push_back(q->max_strain_ratio);
      worst = std::max(worst, q->max_strain_ratio);
      clear.push_back(q->min_clearance);
      searched = q->clearance_searched;
    }
    const double cm = Median(clear);
    md << "| " << scenario << " | " << query << " | " << planner << " | " << passed << "/" << found
       << " | " << validator << " | " << Fixed(Median(dd), 0) << " | " << Fixed(Median(len), 3)
       << " | " << (strain.empty() ? "—" : Fixed(Median(strain), 2) + " (" + Fixed(worst, 2) + ")")
       << " | "
       << (std::isfinite(cm) ? Fixed(cm * 1e3, 1)
                             : (clear.empty() ? "—" : "≥ " + Fixed(searched * 1e3, 0)))
       << " | " << (failure.empty() ? "—" : failure) << " |\n";
  };
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    std::vector<const PathQuality*> dq, oq;
    std::size_t d_found = 0, o_found = 0, valid = 0, validated = 0;
    for (const auto& s : r.runs) {
      if (!s.solved) continue;
      ++d_found;
      dq.push_back(&s.quality);
      if (s.valid) {
        ++validated;
        valid += *s.valid;
      }
    }
    for (const auto& o : r.ompl) {
      if (!o.kept || !o.r.solved) continue;
      ++o_found;
      oq.push_back(&o.quality);
    }
    const std::string v = validated ? std::to_string(valid) + "/" + std::to_string(validated) : "—";
    row(r.name, "first plan", "deformd", dq, d_found, v);
    row(r.name, "first plan", "OMPL LazyPRM", oq, o_found, "—");
    for (double pct : a.changes) {
      std::vector<const PathQuality*> drq, orq;
      std::size_t dr_found = 0, or_found = 0, rv = 0, rvd = 0;
      for (const ChangeRun* c : r.ChangesAt(pct)) {
        if (c->repair_solved) {
          ++dr_found;
          drq.push_back(&c->repair_quality);
          if (c->repair_valid) {
            ++rvd;
            rv += *c->repair_valid;
          }
        }
        if (c->ompl.ran && c->ompl.r.solved) {
          ++or_found;
          orq.push_back(&c->ompl.quality);
        }
      }
      const std::string q = "re-plan after " + Fixed(pct, 1) + " %";
      row(r.name, q, "deformd", drq, dr_found,
          rvd ? std::to_string(rv) + "/" + std::to_string(rvd) : "—");
      row(r.name, q, "OMPL LazyPRM", orq, or_found, "—");
    }
  }
  return md.str();
}

std::string MarkdownTables(const std::vector<ScenarioReport>& reps, const Args& a) {
  std::ostringstream md;
  md << "Budget: every deformd query (warm, repair, rebuild) gets " << Fixed(a.deadline_seconds, 0)
     << " s of wall time besides its scenario's work budget; every OMPL query gets "
     << Fixed(a.ompl_seconds, 0) << " s. Settings: " << a.seeds << " seeds per scenario, "
     << (a.no_ompl ? 0 : a.ompl_seeds) << " OMPL runs per planner, changes";
  for (double c : a.changes) md << " " << Fixed(c, 1) << " %";
  md << "; the run is boxed to " << Fixed(a.minutes, 0)
     << " min, shared evenly among the scenarios still to run.\n\n";
  for (const auto& r : reps) {
    md << "- " << r.name << ": " << Time(r.seconds, 0) << " of a " << Time(r.share, 0) << " share"
       << (r.cut.empty() ? "" : "; " + r.cut) << (r.error.empty() ? "" : "; not run: " + r.error)
       << "\n";
  }
  md << "\n### deformd against the paper (§5)\n\n"
     << "| scenario | model | runs solved | validator | cold median / p90 | warm median / p90 | "
        "warm in checks (median) | re-plan 1 % median / p90 | same query again, no change "
        "(median) | nodes (median) | components (median) | collision checks (median) | paper time "
        "| paper nodes | paper time / deformd cold | paper nodes / deformd nodes |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : reps) {
    if (!r.error.empty()) {
      md << "| " << r.name << " | — | not run: " << r.error << " ||||||||||||\n";
      continue;
    }
    std::size_t solved = 0, valid = 0, validated = 0;
    std::vector<double> nodes, comps, checks, replan, requery, in_checks;
    for (const auto& s : r.runs) {
      solved += s.solved;
      if (s.valid) {
        ++validated;
        valid += *s.valid;
      }
      nodes.push_back(static_cast<double>(s.nodes));
      comps.push_back(static_cast<double>(s.components));
      checks.push_back(static_cast<double>(s.collision_checks));
      in_checks.push_back(s.plan_check_seconds);
      if (s.solved) requery.push_back(s.requery_seconds);
    }
    for (const ChangeRun* c : r.ChangesAt(1.0)) replan.push_back(c->repair_seconds);
    const auto cold = r.Cold(), warm = r.Warm();
    const auto paper = PaperFor(r.name);
    md << "| " << r.name << " | " << r.model << " | " << solved << "/" << r.runs.size() << " | "
       << (validated ? std::to_string(valid) + "/" + std::to_string(validated) + " valid" : "—")
       << " | " << Time(Median(cold), a.deadline_seconds) << " / "
       << Time(Quantile(cold, 0.9), a.deadline_seconds) << " | "
       << Time(Median(warm), a.deadline_seconds) << " / "
       << Time(Quantile(warm, 0.9), a.deadline_seconds) << " | " << Time(Median(in_checks), 0)
       << " | "
       << (replan.empty() ? "—"
                          : Time(Median(replan), a.deadline_seconds) + " / " +
                                Time(Quantile(replan, 0.9), a.deadline_seconds))
       << " | " << Time(Median(requery), a.deadline_seconds) << " | " << Fixed(Median(nodes), 0)
       << " | " << Fixed(Median(comps), 0) << " | " << Fixed(Median(checks), 0) << " | "
       << (paper ? Time(paper->seconds, 0) + " (" + paper->where + ")" : "—") << " | "
       << (paper ? Fixed(paper->nodes, 0) + " (" + Fixed(paper->components, 0) + " components)"
                 : "—")
       << " | " << (paper ? Ratio(paper->seconds, Median(cold)) : "—") << " | "
       << (paper ? Ratio(paper->nodes, Median(nodes)) : "—") << " |\n";
  }
  md << "\n### Library and minimisation\n\n"
     << "| scenario | library deformations | library edges | build from nothing | load | map "
        "(rasterise + snapshot) | occupied voxels | cold minimisation median (converged) | paper "
        "minimisation | ratio |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    const auto paper = PaperFor(r.name);
    const double mmed = Median(r.minimisation_seconds);
    const bool has = paper && paper->minimisation_seconds > 0.0;
    md << "| " << r.name << " | " << r.library_deformations << " | " << r.library_edges << " | "
       << Time(r.library_build_seconds, 0) << " | " << Time(r.library_load_seconds, 0) << " | "
       << Time(r.world_seconds, 0) << " | " << r.occupied_voxels << " | " << Time(mmed, 0) << " ("
       << r.minimisations_converged << "/" << r.minimisation_seconds.size() << ") | "
       << (has ? Time(paper->minimisation_seconds, 0) + " (mean, §5.3)" : "—") << " | "
       << (has ? Ratio(paper->minimisation_seconds, mmed) : "—") << " |\n";
  }
  if (!a.no_ompl) {
    md << "\n### OMPL baseline (same space, same checker and map, " << Fixed(a.ompl_seconds, 0)
       << " s wall time per query)\n\n"
       << "| scenario | planner | runs solved | median / p90 time | validity checks (median) | "
          "equilibria (median) | roadmap vertices (median) | deformd warm median | OMPL median / "
          "deformd warm median | goal ≥ 100× |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : reps) {
      if (!r.error.empty()) continue;
      const double warm = Median(r.Warm());
      for (const char* kind : {"OMPL LazyPRM", "OMPL PRM"}) {
        std::vector<double> t, vc, eq, vx;
        std::size_t solved = 0;
        for (const auto& o : r.ompl) {
          if (o.planner != kind) continue;
          t.push_back(o.r.solved ? o.r.seconds : kInf);
          solved += o.r.solved;
          vc.push_back(static_cast<double>(o.r.validity_checks));
          eq.push_back(static_cast<double>(o.r.equilibria));
          vx.push_back(static_cast<double>(o.r.roadmap_vertices));
        }
        if (t.empty()) continue;
        const double med = Median(t);
        std::string ratio, goal;
        if (!std::isfinite(warm)) {
          ratio = "— (deformd unsolved)";
          goal = "no";
        } else if (!std::isfinite(med)) {
          ratio = "> " + Ratio(a.ompl_seconds, warm) + " (OMPL unsolved)";
          goal =
              a.ompl_seconds / warm >= 100.0 ? "yes (lower bound)" : "unknown (budget too short)";
        } else {
          ratio = Ratio(med, warm);
          goal = med / warm >= 100.0 ? "yes" : "no";
        }
        md << "| " << r.name << " | " << kind << " | " << solved << "/" << t.size() << " | "
           << Time(med, a.ompl_seconds) << " / " << Time(Quantile(t, 0.9), a.ompl_seconds) << " | "
           << Fixed(Median(vc), 0) << " | " << Fixed(Median(eq), 0) << " | " << Fixed(Median(vx), 0)
           << " | " << Time(warm, a.deadline_seconds) << " | " << ratio << " | " << goal << " |\n";
      }
    }
  }
  md << "\n### Cost of change (voxels flipped "
     << (a.spread ? "along the whole found path" : "in one cluster at a point of the found path")
     << ", filled ones kept 2 voxels beyond the clearance margin from it)\n\n"
     << "repair = `ApplyChange` + the query; lazy rebuild = the query on the same roadmap with all "
        "validity dropped (only what the search asks for is checked again); re-check all = every "
        "collision check the roadmap's validity rested on, redone on the new map (the query not "
        "included). Medians over seeds; \"in checks\" is the part of the time spent inside "
        "`CollisionChecker::InCollision`.\n\n"
     << "| scenario | change | voxels freed + filled | nodes + edges re-opened (of them blocked "
        "before) | of roadmap nodes + edges | repair (solved) | repair in checks (checks) | lazy "
        "rebuild (solved) | lazy rebuild in checks (checks) | lazy rebuild / repair | re-check all "
        "(checks) | re-check all / repair | goal at 1 %: ≥ 20× | paths valid: repaired / rebuilt | "
        "snapshot "
        "build |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    for (double pct : a.changes) {
      const auto cs = r.ChangesAt(pct);
      if (cs.empty()) continue;
      std::vector<double> flipped, opened, size, rep_t, reb_t, snap, rep_c, reb_c, rep_n, reb_n,
          all_t, all_n, was_blocked;
      std::size_t rep_ok = 0, reb_ok = 0, valid = 0, validated = 0, rebuild_valid = 0,
                  rebuild_validated = 0;
      for (const ChangeRun* c : cs) {
        flipped.push_back(static_cast<double>(c->freed + c->filled));
        opened.push_back(static_cast<double>(c->nodes_marked + c->edges_marked));
        was_blocked.push_back(static_cast<double>(c->blocked_reopened));
        size.push_back(static_cast<double>(c->roadmap_nodes + c->roadmap_edges));
        rep_t.push_back(c->repair_seconds);
        reb_t.push_back(c->rebuild_seconds);
        snap.push_back(c->snapshot_seconds);
        rep_c.push_back(c->repair_check_seconds);
        reb_c.push_back(c->rebuild_check_seconds);
        rep_n.push_back(static_cast<double>(c->repair_checks));
        reb_n.push_back(static_cast<double>(c->rebuild_checks));
        all_t.push_back(c->recheck_seconds);
        all_n.push_back(static_cast<double>(c->recheck_checks));
        rep_ok += c->repair_solved;
        reb_ok += c->rebuild_solved;
        if (c->repair_valid) {
          ++validated;
          valid += *c->repair_valid;
        }
        if (c->rebuild_valid) {
          ++rebuild_validated;
          rebuild_valid += *c->rebuild_valid;
        }
      }
      const double rm = Median(rep_t), bm = Median(reb_t), am = Median(all_t);
      const std::string ratio = std::isfinite(rm) && std::isfinite(bm) ? Ratio(bm, rm) : "—";
      const std::string ratio_all = std::isfinite(rm) ? Ratio(am, rm) : "—";
      std::string goal = "—";
      if (std::abs(pct - 1.0) < 1e-9) {
        auto met = [&](double num) {
          return std::isfinite(rm) && std::isfinite(num) && num / rm >= 20.0 ? "yes" : "no";
        };
        goal = std::string("lazy: ") + met(bm) + ", re-check all: " + met(am);
      }
      md << "| " << r.name << " | " << Fixed(pct, 1) << " % | " << Fixed(Median(flipped), 0)
         << " | " << Fixed(Median(opened), 0) << " (" << Fixed(Median(was_blocked), 0) << ") | "
         << Fixed(Median(size), 0) << " | " << Time(rm, a.deadline_seconds) << " (" << rep_ok << "/"
         << cs.size() << ") | " << Time(Median(rep_c), 0) << " (" << Fixed(Median(rep_n), 0)
         << ") | " << Time(bm, a.deadline_seconds) << " (" << reb_ok << "/" << cs.size() << ") | "
         << Time(Median(reb_c), 0) << " (" << Fixed(Median(reb_n), 0) << ") | " << ratio << " | "
         << Time(am, 0) << " (" << Fixed(Median(all_n), 0) << ") | " << ratio_all << " | " << goal
         << " | " << (validated ? std::to_string(valid) + "/" + std::to_string(validated) : "—")
         << " / "
         << (rebuild_validated
                 ? std::to_string(rebuild_valid) + "/" + std::to_string(rebuild_validated)
                 : "—")
         << " | " << Time(Median(snap), 0) << " |\n";
    }
  }
  if (!a.no_ompl) md << ServiceComparison(reps, a);
  md << QualityTable(reps, a);
  md << WhereTimeGoes(reps, a);
  return md.str();
}

nlohmann::json StagesJson(const planner::PlanStats& st) {
  nlohmann::json j;
  for (const auto& [name, stage] : Stages(st)) {
    j[name] = {{"runs", stage->runs}, {"checks", stage->checks}, {"seconds", stage->seconds}};
  }
  return j;
}

nlohmann::json QualityJson(const PathQuality& q) {
  if (!q.checked) return nullptr;
  nlohmann::json j = {
      {"passed", q.passed},
      {"distinct_deformations", q.distinct_deformations},
      {"length_m", q.length},
      {"max_strain_ratio", q.max_strain_ratio},
      {"min_clearance_m",
       std::isfinite(q.min_clearance) ? nlohmann::json(q.min_clearance) : nlohmann::json(nullptr)},
      {"clearance_searched_m", q.clearance_searched},
      {"states", q.states},
      {"motions", q.motions}};
  if (!q.reason.empty()) j["reason"] = q.reason;
  return j;
}

nlohmann::json ReportJson(const std::vector<ScenarioReport>& reps, const Args& a,
                          const std::string& command) {
  nlohmann::json j;
  j["date"] = UtcNow();
  j["machine"] = MachineText();
  j["command"] = command;
  j["settings"] = {
      {"seeds", a.seeds},
      {"ompl_seeds", a.ompl_seeds},
      {"ompl_seconds", a.ompl_seconds},
      {"deadline_seconds", a.deadline_seconds},
      {"changes_percent", a.changes},
      {"seed", a.seed},
      {"jobs", a.jobs},
      {"quick", a.quick},
      {"minutes", a.minutes},
      {"change_shape", a.spread ? "spread along the path" : "one cluster on the path"}};
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  for (const auto& r : reps) {
    nlohmann::json s = {{"name", r.name}, {"file", r.file}, {"model", r.model}};
    if (!r.error.empty()) {
      s["error"] = r.error;
      j["scenarios"].push_back(s);
      continue;
    }
    s["library"] = {{"deformations", r.library_deformations},
                    {"edges", r.library_edges},
                    {"build_seconds", r.library_build_seconds},
                    {"load_seconds", r.library_load_seconds}};
    s["world"] = {{"seconds", r.world_seconds},
                  {"occupied_voxels", r.occupied_voxels},
                  {"resolution", r.resolution},
                  {"check_step", r.check_step}};
    s["minimisation_seconds"] = r.minimisation_seconds;
    s["seconds"] = r.seconds;
    s["share_seconds"] = r.share;
    if (!r.cut.empty()) s["cut"] = r.cut;
    s["minimisations_converged"] = r.minimisations_converged;
    const auto cold = r.Cold(), warm = r.Warm();
    s["summary"] = {{"cold_median", num(Median(cold))},
                    {"cold_p90", num(Quantile(cold, 0.9))},
                    {"warm_median", num(Median(warm))},
                    {"warm_p90", num(Quantile(warm, 0.9))}};
    if (const auto p = PaperFor(r.name)) {
      s["paper"] = {{"seconds", p->seconds},
                    {"nodes", p->nodes},
                    {"components", p->components},
                    {"minimisation_seconds", p->minimisation_seconds},
                    {"where", p->where}};
    }
    for (const auto& run : r.runs) {
      nlohmann::json x = {{"seed", run.seed},
                          {"status", run.status},
                          {"plan_seconds", run.plan_seconds},
                          {"plan_check_seconds", run.plan_check_seconds},
                          {"stages", StagesJson(run.stats)},
                          {"requery_seconds", num(run.requery_seconds)},
                          {"requery_collision_checks", run.requery_checks},
                          {"nodes", run.nodes},
                          {"edges", run.edges},
                          {"components", run.components},
                          {"collision_checks", run.collision_checks},
                          {"distinct_deformations", run.distinct_deformations}};
      if (run.quality.checked) x["quality"] = QualityJson(run.quality);
      if (run.valid) x["valid"] = *run.valid;
      if (!run.invalid_reason.empty()) x["invalid_reason"] = run.invalid_reason;
      s["runs"].push_back(x);
    }
    for (const auto& c : r.changes) {
      nlohmann::json x = {{"percent", c.percent},
                          {"seed", c.seed},
                          {"occupied_before", c.occupied},
                          {"freed", c.freed},
                          {"filled", c.filled},
                          {"snapshot_seconds", c.snapshot_seconds},
                          {"region_boxes", c.region_boxes},
                          {"nodes_marked", c.nodes_marked},
                          {"edges_marked", c.edges_marked},
                          {"blocked_reopened", c.blocked_reopened},
                          {"resolved", c.resolved},
                          {"resolve_checks", c.resolve_checks},
                          {"region_volume_m3", c.region_volume},
                          {"roadmap_nodes", c.roadmap_nodes},
                          {"roadmap_edges", c.roadmap_edges},
                          {"apply_seconds", c.apply_seconds},
                          {"repair_seconds", num(c.repair_seconds)},
                          {"rebuild_seconds", num(c.rebuild_seconds)},
                          {"repair_solved", c.repair_solved},
                          {"rebuild_solved", c.rebuild_solved},
                          {"repair_collision_checks", c.repair_checks},
                          {"repair_check_seconds", c.repair_check_seconds},
                          {"rebuild_check_seconds", c.rebuild_check_seconds},
                          {"recheck_all_seconds", c.recheck_seconds},
                          {"repair_stages", StagesJson(c.repair_stats)},
                          {"rebuild_stages", StagesJson(c.rebuild_stats)},
                          {"recheck_all_collision_checks", c.recheck_checks},
                          {"rebuild_collision_checks", c.rebuild_checks}};
      if (c.repair_quality.checked) x["repair_quality"] = QualityJson(c.repair_quality);
      if (c.ompl.ran) {
        x["ompl_lazyprm_kept"] = {{"status", c.ompl.r.status},
                                  {"solved", c.ompl.r.solved},
                                  {"seconds", num(c.ompl.seconds)},
                                  {"clear_validity_seconds", c.ompl.clear_seconds},
                                  {"solve_seconds", c.ompl.r.seconds},
                                  {"validity_checks", c.ompl.r.validity_checks},
                                  {"equilibria", c.ompl.r.equilibria},
                                  {"collision_checks", c.ompl.r.collision_checks},
                                  {"roadmap_vertices", c.ompl.r.roadmap_vertices},
                                  {"roadmap_edges", c.ompl.r.roadmap_edges},
                                  {"quality", QualityJson(c.ompl.quality)}};
      }
      if (c.repair_valid) x["repair_valid"] = *c.repair_valid;
      if (!c.repair_invalid_reason.empty()) x["repair_invalid_reason"] = c.repair_invalid_reason;
      if (c.rebuild_valid) x["rebuild_valid"] = *c.rebuild_valid;
      if (!c.rebuild_invalid_reason.empty()) x["rebuild_invalid_reason"] = c.rebuild_invalid_reason;
      s["changes"].push_back(x);
    }
    for (const auto& o : r.ompl) {
      s["ompl"].push_back({{"planner", o.planner},
                           {"seed", o.seed},
                           {"status", o.r.status},
                           {"solved", o.r.solved},
                           {"seconds", o.r.seconds},
                           {"validity_checks", o.r.validity_checks},
                           {"equilibria", o.r.equilibria},
                           {"collision_checks", o.r.collision_checks},
                           {"motions_checked", o.r.motions_checked},
                           {"valid_states", o.r.valid_states},
                           {"refused_equilibrium", o.r.refused_equilibrium},
                           {"refused_workspace", o.r.refused_workspace},
                           {"refused_collision", o.r.refused_collision},
                           {"roadmap_vertices", o.r.roadmap_vertices},
                           {"roadmap_edges", o.r.roadmap_edges},
                           {"kept_for_changes", o.kept},
                           {"quality", QualityJson(o.quality)}});
    }
    j["scenarios"].push_back(s);
  }
  return j;
}

void Plot(const std::vector<ScenarioReport>& reps, const Args& a, const std::string& path) {
  PlotPanel change{"Cost of a map change (median)",
                   "voxels changed (% of occupied)",
                   "time (ms)",
                   true,
                   true,
                   {}};
  PlotPanel size{
      "Time against roadmap size (each seed)", "roadmap nodes", "time (ms)", false, true, {}};
  int color = 0;
  for (const auto& r : reps) {
    if (!r.error.empty()) continue;
    PlotSeries rep{r.name + " repair", {}, true, 0, color};
    PlotSeries reb{r.name + " lazy rebuild", {}, true, 1, color};
    PlotSeries all{r.name + " re-check all", {}, true, 2, color};
    for (double pct : a.changes) {
      std::vector<double> rt, bt, at;
      for (const ChangeRun* c : r.ChangesAt(pct)) {
        rt.push_back(c->repair_seconds);
        bt.push_back(c->rebuild_seconds);
        at.push_back(c->recheck_seconds);
      }
      if (rt.empty()) continue;
      if (std::isfinite(Median(rt))) rep.points.emplace_back(pct, 1e3 * Median(rt));
      if (std::isfinite(Median(bt))) reb.points.emplace_back(pct, 1e3 * Median(bt));
      if (std::isfinite(Median(at))) all.points.emplace_back(pct, 1e3 * Median(at));
    }
    change.series.push_back(rep);
    change.series.push_back(reb);
    change.series.push_back(all);
    PlotSeries warm{r.name + " warm plan", {}, false, 0, color};
    PlotSeries replan{r.name + " repair at 1 %", {}, false, 0, color + 4};
    for (const auto& s : r.runs) {
      if (s.solved) warm.points.emplace_back(static_cast<double>(s.nodes), 1e3 * s.plan_seconds);
    }
    for (const ChangeRun* c : r.ChangesAt(1.0)) {
      if (c->repair_solved) {
        replan.points.emplace_back(static_cast<double>(c->roadmap_nodes), 1e3 * c->repair_seconds);
      }
    }
    size.series.push_back(warm);
    size.series.push_back(replan);
    ++color;
  }
  WritePlot(path, {change, size});
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f || !(f << text) || !f.flush()) throw std::runtime_error("cannot write " + path);
}

int Run(const Args& args_in, const std::string& command) {
  Args args = args_in;
  if (args.seeds < 1 || args.ompl_seeds < 0)
    throw std::runtime_error("--seeds must be >= 1 and --ompl-seeds >= 0");
  if (!(args.minutes > 0.0)) throw std::runtime_error("--minutes must be positive");
  if (!(args.ompl_seconds > 0.0) || !(args.deadline_seconds > 0.0)) {
    throw std::runtime_error("--ompl-seconds and --deadline-s must be positive");
  }
  for (double c : args.changes) {
    if (!(c > 0.0 && c <= 100.0))
      throw std::runtime_error("--changes: each value must be in (0, 100] %");
  }
  if (!fs::is_directory(args.scenarios)) {
    throw std::runtime_error("--scenarios: " + args.scenarios + " is not a folder");
  }
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(args.scenarios)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".yaml" || ext == ".yml"))
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (!args.only.empty()) {
    std::vector<std::string> kept;
    for (const auto& f : files) {
      const std::string stem = fs::path(f).stem().string();
      if (std::find(args.only.begin(), args.only.end(), stem) != args.only.end()) kept.push_back(f);
    }
    files = kept;
  }
  if (files.empty()) throw std::runtime_error("no scenario files (*.yaml) in " + args.scenarios);
  SeedOmpl(args.seed);
  const std::string tmp = TempFolder();
  std::vector<ScenarioReport> reports;
  const auto t0 = Clock::now();
  const auto run_end =
      t0 + std::chrono::microseconds(static_cast<std::int64_t>(args.minutes * 60e6));
  for (std::size_t i = 0; i < files.size(); ++i) {
    ScenarioReport rep;
    rep.name = fs::path(files[i]).stem().string();
    // What is left of --minutes, shared evenly among the scenarios still to run.
    rep.share = std::max(0.0, Until(run_end)) / static_cast<double>(files.size() - i);
    const auto share_end =
        Clock::now() + std::chrono::microseconds(static_cast<std::int64_t>(rep.share * 1e6));
    std::cerr << "== scenario " << (i + 1) << "/" << files.size() << ": " << files[i] << " ("
              << Time(Since(t0), 0) << " elapsed, " << Time(rep.share, 0) << " for this one)\n";
    try {
      RunScenario(files[i], args, tmp, share_end, &rep);
    } catch (const std::exception& e) {
      rep.error = e.what();
      std::cerr << "[" << rep.name << "] not run: " << e.what() << "\n";
    }
    reports.push_back(std::move(rep));
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  std::cerr << "== done in " << Time(Since(t0), 0) << "\n";

  std::ostringstream md;
  md << "Run " << UtcNow() << " on " << MachineText() << ", " << Time(Since(t0), 0) << " in all.\n"
     << "Command: `" << command << "`\n\n"
     << MarkdownTables(reports, args);
  std::cout << md.str();
  if (!args.out_md.empty()) WriteText(args.out_md, md.str());
  if (!args.out_json.empty())
    WriteText(args.out_json, ReportJson(reports, args, command).dump(2) + "\n");
  if (!args.plot.empty()) Plot(reports, args, args.plot);
  return 0;
}

}  // namespace
}  // namespace deformd::bench

int main(int argc, char** argv) {
  using deformd::bench::Args;
  Args args;
  CLI::App app{
      "scenario_bench: every scenario of deploy/scenarios/ for N seeds: deformd cold, warm and "
      "re-plan times beside the paper's figures (§5), an OMPL PRM/LazyPRM baseline, and the cost "
      "of map changes. Tables on stdout, progress on stderr."};
  app.add_option("--scenarios", args.scenarios, "Folder of scenario files (*.yaml)")
      ->capture_default_str();
  app.add_option("--only", args.only, "Run only these scenarios (file names without .yaml)");
  app.add_option("--seeds", args.seeds, "Roadmap seeds per scenario (default 5, --quick 2)");
  app.add_option("--ompl-seeds", args.ompl_seeds,
                 "OMPL runs per planner and scenario (default 3, --quick 1; 0 = none)");
  app.add_option("--ompl-seconds", args.ompl_seconds,
                 "Wall-time budget of one OMPL query, s (default 20, --quick 10)");
  app.add_option("--deadline-s", args.deadline_seconds,
                 "Wall-time bound on one deformd query, s, besides the scenario's work budget "
                 "(default: the OMPL budget)");
  app.add_option("--changes", args.changes,
                 "Map changes to measure, % of occupied voxels (default 0.1 1 10; --quick 1)");
  app.add_option("--minutes", args.minutes,
                 "Wall time of the whole run, min (default 28, --quick 5): shared evenly among the "
                 "scenarios; a scenario whose share runs out runs fewer seeds and OMPL runs, and "
                 "the tables say so");
  app.add_option("--seed", args.seed, "First seed (seeds are seed, seed+1, ...)")
      ->capture_default_str();
  app.add_option("--jobs", args.jobs, "Threads for building libraries")->capture_default_str();
  app.add_flag("--quick", args.quick,
               "A few minutes: 2 seeds, 1 OMPL run of 10 s per planner, 1 % change only, 5 min");
  app.add_flag("--spread", args.spread,
               "Strew the changed voxels along the whole path instead of one cluster at a point "
               "of the path drawn by the seed");
  app.add_flag("--no-ompl", args.no_ompl, "Skip the OMPL baseline");
  app.add_flag("--no-changes", args.no_changes,
               "Skip the map changes (only the first plans: what a profile of them wants)");
  app.add_flag("--no-validate", args.no_validate,
               "Do not check found paths with the independent validator (untimed either way)");
  app.add_option("--out-md", args.out_md, "Also write the Markdown tables to this file");
  app.add_option("--out-json", args.out_json, "Write every run and summary as JSON to this file");
  app.add_option("--plot", args.plot,
                 "Write a PNG plot (time against map change and roadmap size)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // --quick changes only what was not given explicitly.
  if (args.quick) {
    if (app.count("--seeds") == 0) args.seeds = 2;
    if (app.count("--minutes") == 0) args.minutes = 5.0;
    if (app.count("--ompl-seeds") == 0) args.ompl_seeds = 1;
    if (app.count("--ompl-seconds") == 0) args.ompl_seconds = 10.0;
    if (app.count("--changes") == 0) args.changes = {1.0};
  }
  if (app.count("--deadline-s") == 0) args.deadline_seconds = args.ompl_seconds;
  if (args.no_changes) args.changes.clear();
  std::ostringstream command;
  command << "build/bench/scenario_bench";
  for (int i = 1; i < argc; ++i) command << " " << argv[i];
  try {
    return deformd::bench::Run(args, command.str());
  } catch (const std::exception& e) {
    std::cerr << "scenario_bench: error: " << e.what() << "\n";
    return 1;
  }
}
