#include "ompl_baseline.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "deformd/planner/roadmap/placement.h"

namespace deformd::bench {
namespace ob = ompl::base;
namespace og = ompl::geometric;

const char* ToString(OmplPlannerKind kind) {
  return kind == OmplPlannerKind::kLazyPrm ? "OMPL LazyPRM" : "OMPL PRM";
}

void SeedOmpl(std::uint64_t seed) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed & 0xffffffffu));
}

namespace {

// Roll, pitch, yaw of R = Rz(yaw)·Ry(pitch)·Rx(roll), the convention of PoseFromXyzRpy.
Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
          std::atan2(R(1, 0), R(0, 0))};
}

// Maps the compound state (m | xyz | free rpy angles) to constraint values and a placement.
struct StateLayout {
  int k = 0;
  std::vector<int> free_rpy;  // which of roll, pitch, yaw the third subspace holds.
  Eigen::Vector3d fixed_rpy = Eigen::Vector3d::Zero();

  void Decode(const ob::State* s, Eigen::VectorXd* m, planner::Pose* X_WO) const {
    const auto* c = s->as<ob::CompoundState>();
    const double* mv = c->as<ob::RealVectorStateSpace::StateType>(0)->values;
    const double* tv = c->as<ob::RealVectorStateSpace::StateType>(1)->values;
    m->resize(k);
    for (int i = 0; i < k; ++i) (*m)[i] = mv[i];
    Eigen::Vector3d rpy = fixed_rpy;
    if (!free_rpy.empty()) {
      const double* rv = c->as<ob::RealVectorStateSpace::StateType>(2)->values;
      for (std::size_t i = 0; i < free_rpy.size(); ++i) rpy[free_rpy[i]] = rv[i];
    }
    *X_WO = planner::PoseFromXyzRpy(Eigen::Vector3d(tv[0], tv[1], tv[2]), rpy);
  }

  // The state's constraint values, translation and all three roll-pitch-yaw angles.
  void DecodeParts(const ob::State* s, Eigen::VectorXd* m, Eigen::Vector3d* xyz,
                   Eigen::Vector3d* rpy) const {
    const auto* c = s->as<ob::CompoundState>();
    const double* mv = c->as<ob::RealVectorStateSpace::StateType>(0)->values;
    const double* tv = c->as<ob::RealVectorStateSpace::StateType>(1)->values;
    m->resize(k);
    for (int i = 0; i < k; ++i) (*m)[i] = mv[i];
    *xyz = Eigen::Vector3d(tv[0], tv[1], tv[2]);
    *rpy = fixed_rpy;
    if (!free_rpy.empty()) {
      const double* rv = c->as<ob::RealVectorStateSpace::StateType>(2)->values;
      for (std::size_t i = 0; i < free_rpy.size(); ++i) (*rpy)[free_rpy[i]] = rv[i];
    }
  }

  void Encode(const Eigen::VectorXd& m, const planner::Pose& X_WO, ob::State* s) const {
    auto* c = s->as<ob::CompoundState>();
    double* mv = c->as<ob::RealVectorStateSpace::StateType>(0)->values;
    double* tv = c->as<ob::RealVectorStateSpace::StateType>(1)->values;
    for (int i = 0; i < k; ++i) mv[i] = m[i];
    for (int i = 0; i < 3; ++i) tv[i] = X_WO.translation()[i];
    if (!free_rpy.empty()) {
      const Eigen::Vector3d rpy = RollPitchYaw(X_WO.rotation());
      double* rv = c->as<ob::RealVectorStateSpace::StateType>(2)->values;
      for (std::size_t i = 0; i < free_rpy.size(); ++i) rv[i] = rpy[free_rpy[i]];
    }
  }
};

// Solves equilibria on demand with one EquilibriumSolver and one warm-start cache per thread (the
// solver owns a workspace and serves one thread), and checks the shape against the world.
class EquilibriumOracle {
 public:
  struct Counters {
    std::atomic<std::size_t> validity{0}, equilibria{0}, collisions{0}, motions{0};
    std::atomic<std::size_t> unsolved{0}, outside{0}, colliding{0}, valid{0};
  };

  EquilibriumOracle(const OmplProblem& p, StateLayout layout)
      : problem_(p), layout_(std::move(layout)), scale_(p.model->num_constraints()) {
    const auto& params = p.model->constraint_parameters();
    for (int i = 0; i < scale_.size(); ++i) {
      scale_[i] = 1.0 / std::max(params[i].max - params[i].min, 1e-12);
    }
  }

  const StateLayout& layout() const { return layout_; }

  // The equilibrium a motion from exactly m starts from (the first this thread keeps for m, as
  // Nearest picks it), or null.
  const Eigen::VectorXd* Solved(const Eigen::VectorXd& m) const {
    const Workspace& w = ThisThread();
    for (const auto& [cm, cx] : w.cache) {
      if (cm == m) return &cx;
    }
    return nullptr;
  }
  Counters& counters() const { return counters_; }
  double check_step() const { return problem_.check_step; }

  // Solves the equilibrium at m (from `warm` when given, else from the nearest state this thread
  // has solved, else cold) and checks it; without `collide`, not against the map (a state OMPL
  // has already found valid). On success fills the shape's samples in W.
  bool Evaluate(const Eigen::VectorXd& m, const planner::Pose& X_WO, const Eigen::VectorXd* warm,
                Eigen::VectorXd* x, std::vector<Eigen::Vector3d>* p_WS, double* radius,
                bool collide = true) const {
    Workspace& w = ThisThread();
    counters_.equilibria.fetch_add(1, std::memory_order_relaxed);
    planner::EquilibriumResult r;
    const Eigen::VectorXd* from = warm != nullptr ? warm : w.Nearest(m, scale_);
    if (from != nullptr) r = w.solver.Solve(m, *from);
    auto fine = [](const planner::EquilibriumResult& e) {
      return e.converged() && e.stable && e.admissible();
    };
    if (from == nullptr || !fine(r)) {
      // A warm start can converge to an unstable branch (a compressed flat plate): retry from the
      // model's own initial guess, as a practitioner would.
      if (from != nullptr) counters_.equilibria.fetch_add(1, std::memory_order_relaxed);
      r = w.solver.SolveCold(m);
    }
    if (!fine(r)) {
      counters_.unsolved.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    w.Remember(m, r.x);
    const planner::Shape shape = problem_.model->ComputeShape(r.x);
    const planner::Box3& ws = problem_.bounds.workspace;
    for (const auto& p : shape.vertices) {
      if (!ws.contains(X_WO * p)) {
        counters_.outside.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    p_WS->resize(shape.samples.size());
    for (std::size_t i = 0; i < shape.samples.size(); ++i) {
      (*p_WS)[i] = X_WO * shape.samples[i];
      if (!ws.contains((*p_WS)[i])) {
        counters_.outside.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    if (!collide) {
      if (radius != nullptr) *radius = planner::ShapeRadius(shape);
      *x = std::move(r.x);
      return true;
    }
    counters_.collisions.fetch_add(1, std::memory_order_relaxed);
    // Every solved shape is new to the BVH cache: keys from a range the roadmap never uses.
    const std::uint64_t key = next_key_.fetch_add(1, std::memory_order_relaxed);
    if (problem_.checker->InCollision(key, shape, X_WO)) {
      counters_.colliding.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    counters_.valid.fetch_add(1, std::memory_order_relaxed);
    if (radius != nullptr) *radius = planner::ShapeRadius(shape);
    *x = std::move(r.x);
    return true;
  }

 private:
  struct Workspace {
    explicit Workspace(const OmplProblem& p) : solver(*p.model, p.solver) {}
    planner::EquilibriumSolver solver;
    std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> cache;  // (m, x), a ring.
    std::size_t next = 0;
    static constexpr std::size_t kCapacity = 4096;

    const Eigen::VectorXd* Nearest(const Eigen::VectorXd& m, const Eigen::VectorXd& scale) const {
      const Eigen::VectorXd* best = nullptr;
      double best_d = std::numeric_limits<double>::infinity();
      for (const auto& [cm, cx] : cache) {
        const double d = ((cm - m).cwiseProduct(scale)).squaredNorm();
        if (d < best_d) {
          best_d = d;
          best = &cx;
        }
      }
      return best;
    }
    void Remember(const Eigen::VectorXd& m, const Eigen::VectorXd& x) {
      if (cache.size() < kCapacity) {
        cache.emplace_back(m, x);
      } else {
        cache[next] = {m, x};
        next = (next + 1) % kCapacity;
      }
    }
  };

  Workspace& ThisThread() const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& w = workspaces_[std::this_thread::get_id()];
    if (!w) w = std::make_unique<Workspace>(problem_);
    return *w;
  }

  const OmplProblem& problem_;
  StateLayout layout_;
  Eigen::VectorXd scale_;
  mutable std::mutex mutex_;
  mutable std::map<std::thread::id, std::unique_ptr<Workspace>> workspaces_;
  mutable Counters counters_;
  mutable std::atomic<std::uint64_t> next_key_{std::uint64_t{1} << 62};
};

class EquilibriumValidityChecker : public ob::StateValidityChecker {
 public:
  EquilibriumValidityChecker(const ob::SpaceInformationPtr& si, const EquilibriumOracle& oracle)
      : ob::StateValidityChecker(si), oracle_(oracle) {}

  bool isValid(const ob::State* s) const override {
    oracle_.counters().validity.fetch_add(1, std::memory_order_relaxed);
    if (!si_->satisfiesBounds(s)) return false;
    Eigen::VectorXd m, x;
    planner::Pose X_WO;
    oracle_.layout().Decode(s, &m, &X_WO);
    std::vector<Eigen::Vector3d> p;
    return oracle_.Evaluate(m, X_WO, nullptr, &x, &p, nullptr);
  }

 private:
  const EquilibriumOracle& oracle_;
};

// Walks the space's interpolation from s1 to s2 with continuation (each step warm-started from the
// previous one), at steps that move no surface sample more than check_step: deformd's resolution.
class EquilibriumMotionValidator : public ob::MotionValidator {
 public:
  EquilibriumMotionValidator(const ob::SpaceInformationPtr& si, const EquilibriumOracle& oracle)
      : ob::MotionValidator(si), oracle_(oracle) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    double t = 0.0;
    return Walk(s1, s2, &t);
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    double t = 0.0;
    const bool ok = Walk(s1, s2, &t);
    if (!ok) {
      if (last_valid.first != nullptr)
        si_->getStateSpace()->interpolate(s1, s2, t, last_valid.first);
      last_valid.second = t;
    }
    return ok;
  }

 private:
  bool Walk(const ob::State* s1, const ob::State* s2, double* t_valid) const {
    oracle_.counters().motions.fetch_add(1, std::memory_order_relaxed);
    const StateLayout& layout = oracle_.layout();
    const double step = oracle_.check_step();
    Eigen::VectorXd m, x, x_next;
    planner::Pose X1, X2;
    std::vector<Eigen::Vector3d> p, p_next;
    double radius = 0.0;
    oracle_.layout().Decode(s1, &m, &X1);
    // PRM and LazyPRM only join states they have found valid: s1 needs its shape, not a check.
    if (!oracle_.Evaluate(m, X1, nullptr, &x, &p, &radius, false)) return false;
    oracle_.layout().Decode(s2, &m, &X2);
    const double rigid = planner::RigidMotionBound(X1, X2, radius);
    const double max_dt = 1.0 / std::max(1.0, std::ceil(rigid / step));
    double dt = max_dt, t = 0.0;
    ob::State* s = si_->allocState();
    bool ok = true;
    while (t < 1.0) {
      const double t1 = std::min(1.0, t + dt);
      si_->getStateSpace()->interpolate(s1, s2, t1, s);
      planner::Pose X;
      layout.Decode(s, &m, &X);
      if (!oracle_.Evaluate(m, X, &x, &x_next, &p_next, nullptr)) {
        ok = false;
        break;
      }
      double moved = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) moved = std::max(moved, (p_next[i] - p[i]).norm());
      if (moved > step) {
        if (dt <= 1e-4) {  // the shape jumps: another equilibrium branch, not a continuous motion.
          ok = false;
          break;
        }
        dt *= 0.5;  // the shape moved too far in one step: check finer here.
        continue;
      }
      x.swap(x_next);
      p.swap(p_next);
      t = t1;
      if (moved < 0.5 * step) dt = std::min(max_dt, 2.0 * dt);
    }
    si_->freeState(s);
    *t_valid = t;
    return ok;
  }

  const EquilibriumOracle& oracle_;
};

}  // namespace

struct KeptOmplPlanner::Impl {
  OmplProblem problem;
  OmplPlannerKind kind = OmplPlannerKind::kLazyPrm;
  StateLayout layout;
  ob::StateSpacePtr space;
  ob::SpaceInformationPtr si;
  std::unique_ptr<EquilibriumOracle> oracle;
  ob::ProblemDefinitionPtr pdef;
  ob::PlannerPtr planner;
};

KeptOmplPlanner::KeptOmplPlanner(OmplPlannerKind kind, const OmplProblem& problem_in)
    : impl_(std::make_unique<Impl>()) {
  if (problem_in.model == nullptr || problem_in.checker == nullptr) {
    throw std::invalid_argument("OMPL baseline: the model and the collision checker must be given");
  }
  const int k = problem_in.model->num_constraints();
  if (problem_in.start_m.size() != k || problem_in.goal_m.size() != k) {
    throw std::invalid_argument("OMPL baseline: start or goal has the wrong number of constraints");
  }
  impl_->problem = problem_in;
  impl_->kind = kind;
  const OmplProblem& problem = impl_->problem;
  auto space = std::make_shared<ob::CompoundStateSpace>();
  auto m_space = std::make_shared<ob::RealVectorStateSpace>(k);
  ob::RealVectorBounds m_bounds(k);
  const auto& params = problem.model->constraint_parameters();
  for (int i = 0; i < k; ++i) {
    m_bounds.setLow(i, params[i].min);
    m_bounds.setHigh(i, params[i].max);
  }
  m_space->setBounds(m_bounds);
  space->addSubspace(m_space, 1.0);

  const planner::PlacementBounds& pb = problem.bounds;
  auto t_space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds t_bounds(3);
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({pb.origin.min()[i], problem.start_X_WO.translation()[i],
                                problem.goal_X_WO.translation()[i]});
    const double hi = std::max({pb.origin.max()[i], problem.start_X_WO.translation()[i],
                                problem.goal_X_WO.translation()[i]});
    t_bounds.setLow(i, lo);
    t_bounds.setHigh(i, hi > lo ? hi : lo + 1e-9);
  }
  t_space->setBounds(t_bounds);
  space->addSubspace(t_space, 1.0);

  StateLayout& layout = impl_->layout;
  layout.k = k;
  const Eigen::Vector3d rpy_start = RollPitchYaw(problem.start_X_WO.rotation());
  const Eigen::Vector3d rpy_goal = RollPitchYaw(problem.goal_X_WO.rotation());
  std::vector<std::pair<double, double>> rpy_ranges;
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({pb.rpy_min[i], rpy_start[i], rpy_goal[i]});
    const double hi = std::max({pb.rpy_max[i], rpy_start[i], rpy_goal[i]});
    if (hi - lo > 1e-9) {
      layout.free_rpy.push_back(i);
      rpy_ranges.emplace_back(lo, hi);
    } else {
      layout.fixed_rpy[i] = lo;
    }
  }
  if (!layout.free_rpy.empty()) {
    auto r_space = std::make_shared<ob::RealVectorStateSpace>(layout.free_rpy.size());
    ob::RealVectorBounds r_bounds(layout.free_rpy.size());
    for (std::size_t i = 0; i < rpy_ranges.size(); ++i) {
      r_bounds.setLow(i, rpy_ranges[i].first);
      r_bounds.setHigh(i, rpy_ranges[i].second);
    }
    r_space->setBounds(r_bounds);
    // Angles weighted by the object's size, as deformd's d_r scales rotations.
    planner::EquilibriumSolver solver(*problem.model, problem.solver);
    const double radius =
        planner::ShapeRadius(problem.model->ComputeShape(solver.SolveCold(problem.start_m).x));
    space->addSubspace(r_space, std::max(radius, 1e-3));
  }

  auto si = std::make_shared<ob::SpaceInformation>(space);
  impl_->oracle = std::make_unique<EquilibriumOracle>(problem, layout);
  si->setStateValidityChecker(std::make_shared<EquilibriumValidityChecker>(si, *impl_->oracle));
  si->setMotionValidator(std::make_shared<EquilibriumMotionValidator>(si, *impl_->oracle));
  si->setup();

  ob::ScopedState<> start(space), goal(space);
  layout.Encode(problem.start_m, problem.start_X_WO, start.get());
  layout.Encode(problem.goal_m, problem.goal_X_WO, goal.get());
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
  pdef->setOptimizationObjective(objective);

  ob::PlannerPtr planner;
  if (kind == OmplPlannerKind::kLazyPrm) {
    planner = std::make_shared<og::LazyPRM>(si);
  } else {
    planner = std::make_shared<og::PRM>(si);
  }
  planner->setProblemDefinition(pdef);
  planner->setup();
  impl_->space = space;
  impl_->si = si;
  impl_->pdef = pdef;
  impl_->planner = planner;
}

KeptOmplPlanner::~KeptOmplPlanner() = default;

OmplRunResult KeptOmplPlanner::Solve(double seconds) {
  Impl& im = *impl_;
  OmplRunResult out;
  auto& c = im.oracle->counters();
  const std::size_t validity0 = c.validity.load(), equilibria0 = c.equilibria.load(),
                    collisions0 = c.collisions.load(), motions0 = c.motions.load(),
                    unsolved0 = c.unsolved.load(), outside0 = c.outside.load(),
                    colliding0 = c.colliding.load(), valid0 = c.valid.load();
  im.pdef->clearSolutionPaths();
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus status = im.planner->solve(ob::timedPlannerTerminationCondition(seconds));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.status = status.asString();
  out.solved = status == ob::PlannerStatus::EXACT_SOLUTION;
  ob::PlannerData data(im.si);
  im.planner->getPlannerData(data);
  out.roadmap_vertices = data.numVertices();
  out.roadmap_edges = data.numEdges();
  out.validity_checks = c.validity.load() - validity0;
  out.equilibria = c.equilibria.load() - equilibria0;
  out.collision_checks = c.collisions.load() - collisions0;
  out.motions_checked = c.motions.load() - motions0;
  out.refused_equilibrium = c.unsolved.load() - unsolved0;
  out.refused_workspace = c.outside.load() - outside0;
  out.refused_collision = c.colliding.load() - colliding0;
  out.valid_states = c.valid.load() - valid0;
  if (out.solved) {
    auto* path = im.pdef->getSolutionPath()->as<og::PathGeometric>();
    const auto& states = path->getStates();
    for (std::size_t i = 0; i + 1 < states.size(); ++i) {
      PathMotion mo;
      im.layout.DecodeParts(states[i], &mo.m_a, &mo.xyz_a, &mo.rpy_a);
      im.layout.DecodeParts(states[i + 1], &mo.m_b, &mo.xyz_b, &mo.rpy_b);
      mo.rpy_linear = true;
      mo.X_a = planner::PoseFromXyzRpy(mo.xyz_a, mo.rpy_a);
      mo.X_b = planner::PoseFromXyzRpy(mo.xyz_b, mo.rpy_b);
      if (const Eigen::VectorXd* x = im.oracle->Solved(mo.m_b)) mo.x_b = *x;
      mo.guided = true;
      if (i == 0) {
        if (const Eigen::VectorXd* x = im.oracle->Solved(mo.m_a)) out.path_start_x = *x;
      }
      out.path.push_back(std::move(mo));
    }
  }
  return out;
}

double KeptOmplPlanner::ChangeMap(const planner::CollisionChecker* checker) {
  if (checker == nullptr) throw std::invalid_argument("OMPL baseline: no collision checker given");
  if (impl_->kind != OmplPlannerKind::kLazyPrm) {
    throw std::logic_error("OMPL baseline: only LazyPRM keeps its roadmap across map updates");
  }
  impl_->problem.checker = checker;
  const auto t0 = std::chrono::steady_clock::now();
  static_cast<og::LazyPRM&>(*impl_->planner).clearValidity();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

OmplRunResult RunOmplBaseline(OmplPlannerKind kind, const OmplProblem& problem, double seconds) {
  KeptOmplPlanner planner(kind, problem);
  return planner.Solve(seconds);
}

}  // namespace deformd::bench
