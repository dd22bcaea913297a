#include "deformd/planner/mechanics/equilibrium_solver.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "banded_cholesky.h"
#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
// The free Hessian is factorised as a dense band when it has at most this many rows and a band no
// wider than kMaxBand (or is small enough to be dense): blocked dense kernels beat the simplicial
// sparse Cholesky several times over on the lattice's and the plates' Hessians. Wider or larger
// ones keep the sparse factorisation.
constexpr int kMaxBandRows = 2000;
constexpr int kMaxBand = 128;

}  // namespace

// Preallocated per-solver state (Pinocchio's Model/Data idea): the free-coordinate map, vectors,
// the Hessian and its free block with a fixed pattern, and the symbolic Cholesky analysis.
struct EquilibriumSolver::Workspace {
  int n = 0;
  std::vector<int> free;    // free coordinate indices, ascending.
  Eigen::VectorXi to_free;  // full index -> free index, or -1 when fixed.
  Eigen::VectorXd gradient, gradient_free, direction, direction_free, trial, trial_gradient;
  Eigen::VectorXd previous_gradient_free;
  Eigen::SparseMatrix<double> hessian, hessian_free;
  std::vector<int> free_position;  // for each nonzero of `hessian`, its slot in hessian_free or -1.
  bool free_block_filled = false;  // hessian_free holds the values of the current `hessian`.
  // The nonzeros of `hessian` in the free block's lower triangle: (index in its value array,
  // slot in `band`).
  std::vector<std::pair<int, Eigen::Index>> band_position;
  std::vector<int> diagonal;  // slots of the diagonal entries of hessian_free.
  Eigen::VectorXd unshifted;  // diagonal values before a shift.
  Eigen::Index pattern_nonzeros = -1;
  // The free coordinates are put in the elimination order once (their own order when the
  // Hessian is banded, as a lattice's is, else AMD's), so no further permutation is needed.
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>>
      cholesky;
  Eigen::VectorXd solve_buffer;
  bool analysed = false;
  // Envelope Cholesky L·Lᵀ of hessian_free (column j of L has its nonzeros in rows j..reach[j],
  // which holds all fill), used whenever the Hessian is positive definite; the sparse LDLᵀ above
  // handles the indefinite and singular cases.
  bool use_band = false;
  internal::BandedCholesky band;
  bool band_factorised = false;  // the last unshifted factorisation was the band one.

  void Gather(const Eigen::VectorXd& full, Eigen::VectorXd* part) const {
    for (std::size_t i = 0; i < free.size(); ++i)
      (*part)[static_cast<Eigen::Index>(i)] = full[free[i]];
  }
  void Scatter(const Eigen::VectorXd& part, Eigen::VectorXd* full) const {
    full->setZero();
    for (std::size_t i = 0; i < free.size(); ++i)
      (*full)[free[i]] = part[static_cast<Eigen::Index>(i)];
  }

  // Takes a new `hessian`: builds the free block's pattern on first use (or when the model's
  // pattern changed) and analyses it once; the values follow on demand (FillFreeBlock, or the
  // band straight from `hessian`). Returns whether the free coordinates were renumbered (then
  // vectors gathered before are stale).
  bool ExtractFreeBlock() {
    bool renumbered = false;
    if (hessian.nonZeros() != pattern_nonzeros || !hessian.isCompressed()) {
      BuildPattern();
      renumbered = ChooseOrdering();
      if (renumbered) BuildPattern();
      cholesky.analyzePattern(hessian_free);
    }
    free_block_filled = false;
    return renumbered;
  }

  // Copies the free block of `hessian` into hessian_free, once per Hessian.
  void FillFreeBlock() {
    if (free_block_filled) return;
    free_block_filled = true;
    double* values = hessian_free.valuePtr();
    std::fill(values, values + hessian_free.nonZeros(), 0.0);
    const double* source = hessian.valuePtr();
    for (Eigen::Index k = 0; k < hessian.nonZeros(); ++k) {
      if (free_position[static_cast<std::size_t>(k)] >= 0) {
        values[free_position[static_cast<std::size_t>(k)]] += source[k];
      }
    }
  }

  // Profile Σ (row - first column)² of the pattern under the numbering `index` (old -> new): the
  // work of an envelope factorisation, to compare orderings.
  double ProfileCost(const Eigen::VectorXi& index) const {
    const int nf = static_cast<int>(hessian_free.rows());
    Eigen::VectorXi first = Eigen::VectorXi::LinSpaced(nf, 0, nf - 1);
    for (int c = 0; c < nf; ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian_free, c); it; ++it) {
        const int a = index[static_cast<int>(it.row())], b = index[c];
        const int hi = std::max(a, b), lo = std::min(a, b);
        first[hi] = std::min(first[hi], lo);
      }
    }
    double cost = 0.0;
    for (int i = 0; i < nf; ++i) cost += double(i - first[i]) * double(i - first[i]);
    return cost;
  }

  // Renumbers the free coordinates in AMD order when that beats their own order's profile.
  bool ChooseOrdering() {
    const int nf = static_cast<int>(free.size());
    if (nf < 2) return false;
    Eigen::AMDOrdering<int> amd;
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;  // new -> old.
    amd(hessian_free, order);
    Eigen::VectorXi amd_index(nf);
    for (int k = 0; k < nf; ++k) amd_index[order.indices()[k]] = k;
    if (ProfileCost(amd_index) >= ProfileCost(Eigen::VectorXi::LinSpaced(nf, 0, nf - 1))) {
      return false;
    }
    std::vector<int> renumbered(free.size());
    for (int k = 0; k < nf; ++k)
      renumbered[static_cast<std::size_t>(k)] = free[static_cast<std::size_t>(order.indices()[k])];
    free = renumbered;
    for (int k = 0; k < nf; ++k) to_free[free[static_cast<std::size_t>(k)]] = k;
    return true;
  }

  void BuildPattern() {
    hessian.makeCompressed();
    const int nf = static_cast<int>(free.size());
    std::vector<Eigen::Triplet<double>> triplets;
    for (int c = 0; c < n; ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian, c); it; ++it) {
        const int r = static_cast<int>(it.row());
        if (to_free[r] >= 0 && to_free[c] >= 0) triplets.emplace_back(to_free[r], to_free[c], 0.0);
      }
    }
    for (int i = 0; i < nf; ++i) triplets.emplace_back(i, i, 0.0);
    hessian_free.resize(nf, nf);
    hessian_free.setFromTriplets(triplets.begin(), triplets.end());
    hessian_free.makeCompressed();
    auto slot = [this](int r, int c) {
      const int* inner = hessian_free.innerIndexPtr();
      const int begin = hessian_free.outerIndexPtr()[c], end = hessian_free.outerIndexPtr()[c + 1];
      return static_cast<int>(std::lower_bound(inner + begin, inner + end, r) - inner);
    };
    free_position.assign(static_cast<std::size_t>(hessian.nonZeros()), -1);
    for (int c = 0; c < n; ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian, c); it; ++it) {
        const int r = static_cast<int>(it.row());
        if (to_free[r] >= 0 && to_free[c] >= 0) {
          free_position[static_cast<std::size_t>(&it.valueRef() - hessian.valuePtr())] =
              slot(to_free[r], to_free[c]);
        }
      }
    }
    diagonal.resize(static_cast<std::size_t>(nf));
    for (int i = 0; i < nf; ++i) diagonal[static_cast<std::size_t>(i)] = slot(i, i);
    unshifted.resize(nf);
    int bandwidth = 0;
    std::vector<int> reach(static_cast<std::size_t>(nf), 0);
    for (int c = 0; c < nf; ++c) {
      int last = c;
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian_free, c); it; ++it) {
        bandwidth = std::max(bandwidth, static_cast<int>(it.row()) - c);
        last = std::max(last, static_cast<int>(it.row()));
      }
      reach[static_cast<std::size_t>(c)] =
          std::max(last, c > 0 ? reach[static_cast<std::size_t>(c - 1)] : 0);
    }
    use_band = nf > 0 && nf <= kMaxBandRows && (bandwidth <= kMaxBand || nf <= 2 * kMaxBand);
    if (use_band) band.Analyse(std::move(reach));
    band_position.clear();
    for (int c = 0; use_band && c < n; ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian, c); it; ++it) {
        const int r = to_free[static_cast<int>(it.row())], fc = to_free[c];
        if (r >= 0 && fc >= 0 && r >= fc) {
          band_position.emplace_back(static_cast<int>(&it.valueRef() - hessian.valuePtr()),
                                     band.Slot(r, fc));
        }
      }
    }
    pattern_nonzeros = hessian.nonZeros();
    analysed = true;
  }

  // Factorises hessian_free + μI as L·D·Lᵀ; returns false when a pivot vanished.
  bool Factorise(double mu) {
    band_factorised = false;
    FillFreeBlock();
    double* values = hessian_free.valuePtr();
    if (mu != 0.0) {
      for (std::size_t i = 0; i < diagonal.size(); ++i) {
        unshifted[static_cast<Eigen::Index>(i)] = values[diagonal[i]];
        values[diagonal[i]] += mu;
      }
    }
    cholesky.factorize(hessian_free);
    if (mu != 0.0) {
      for (std::size_t i = 0; i < diagonal.size(); ++i) {
        values[diagonal[i]] = unshifted[static_cast<Eigen::Index>(i)];
      }
    }
    return cholesky.info() == Eigen::Success && cholesky.vectorD().allFinite();
  }

  // Factorises hessian_free as a band L·Lᵀ, its lower triangle straight from `hessian` (whose
  // entries there are distinct). Returns false when the Hessian is not positive definite.
  bool FactoriseBand() {
    band.ClearEnvelope();
    double* data = band.data();
    const double* source = hessian.valuePtr();
    for (const auto& [from, to] : band_position) data[to] = source[from];
    band_factorised = band.Factorise();
    return band_factorised;
  }

  // Pivots of the last factorisation (D of LDLᵀ, or the squared diagonal of the band's L).
  double PivotRatio() const {
    if (band_factorised) return band.PivotRatio();
    const Eigen::VectorXd& d = cholesky.vectorD();
    return d.cwiseAbs().minCoeff() / d.cwiseAbs().maxCoeff();
  }

  // direction_free = -H⁻¹ gradient_free with the last positive definite factorisation.
  void NewtonDirection() {
    if (!band_factorised) {
      direction_free = -cholesky.solve(gradient_free);
      return;
    }
    solve_buffer = gradient_free;
    band.SolveInPlace(&solve_buffer);
    direction_free = -solve_buffer;
  }

  // Whether the last factorisation is positive definite: every pivot of D positive (Sylvester).
  bool PositiveDefinite() const { return (cholesky.vectorD().array() > 0.0).all(); }

  // direction_free = -(L·|D|·Lᵀ)⁻¹ gradient_free, negative pivots flipped and tiny ones raised to
  // `floor`: a descent direction that is Newton's step wherever the Hessian is convex.
  void ModifiedNewtonDirection(double floor) {
    // Natural ordering: no permutation (the free coordinates are already in elimination order).
    solve_buffer = gradient_free;
    cholesky.matrixL().solveInPlace(solve_buffer);
    const Eigen::VectorXd& d = cholesky.vectorD();
    for (Eigen::Index i = 0; i < solve_buffer.size(); ++i) {
      solve_buffer[i] /= std::max(std::abs(d[i]), floor);
    }
    cholesky.matrixU().solveInPlace(solve_buffer);
    direction_free = -solve_buffer;
  }
};

EquilibriumSolver::EquilibriumSolver(const ElasticModel& model, SolverOptions options)
    : model_(&model), options_(options), workspace_(std::make_unique<Workspace>()) {
  DEFORMD_REQUIRE(
      options_.gradient_tolerance > 0.0,
      "gradient_tolerance must be positive, got " + std::to_string(options_.gradient_tolerance));
  DEFORMD_REQUIRE(options_.max_iterations >= 1, "max_iterations must be at least 1, got " +
                                                    std::to_string(options_.max_iterations));
  Workspace& w = *workspace_;
  w.n = model.num_coordinates();
  w.to_free = Eigen::VectorXi::Zero(w.n);
  for (int i : model.fixed_indices()) w.to_free[i] = -1;
  for (int i = 0; i < w.n; ++i) {
    if (w.to_free[i] == 0) {
      w.to_free[i] = static_cast<int>(w.free.size());
      w.free.push_back(i);
    }
  }
  const auto nf = static_cast<Eigen::Index>(w.free.size());
  w.gradient.resize(w.n);
  w.trial.resize(w.n);
  w.trial_gradient.resize(w.n);
  w.direction.resize(w.n);
  w.gradient_free.resize(nf);
  w.direction_free.resize(nf);
  w.previous_gradient_free.resize(nf);
}

EquilibriumSolver::~EquilibriumSolver() = default;
EquilibriumSolver::EquilibriumSolver(EquilibriumSolver&&) noexcept = default;
EquilibriumSolver& EquilibriumSolver::operator=(EquilibriumSolver&&) noexcept = default;

EquilibriumResult EquilibriumSolver::SolveCold(const Eigen::VectorXd& m) {
  return Solve(m, model_->InitialGuess(m));
}

EquilibriumResult EquilibriumSolver::Solve(const Eigen::VectorXd& m, const Eigen::VectorXd& x0) {
  DEFORMD_REQUIRE(m.size() == model_->num_constraints(),
                  "constraint must have " + std::to_string(model_->num_constraints()) +
                      " values, got " + std::to_string(m.size()));
  DEFORMD_REQUIRE(x0.size() == model_->num_coordinates(),
                  "start state must have " + std::to_string(model_->num_coordinates()) +
                      " coordinates, got " + std::to_string(x0.size()));
  DEFORMD_REQUIRE(m.allFinite() && x0.allFinite(),
                  "constraint and start state must be finite numbers");
  Eigen::VectorXd x = x0;
  model_->ApplyConstraint(m, &x);
  return options_.method == SolverOptions::Method::kNewton
             ? SolveNewton(m, std::move(x))
             : SolveConjugateGradient(m, std::move(x));
}

bool EquilibriumSolver::IsStable(const Eigen::VectorXd& x) {
  Workspace& w = *workspace_;
  if (w.free.empty()) return true;
  model_->Hessian(x, &w.hessian);
  w.ExtractFreeBlock();
  if (w.use_band && w.FactoriseBand()) return true;
  return w.Factorise(0.0) && w.PositiveDefinite();
}

double EquilibriumSolver::GradientLimit(double energy) const {
  // The model's own force scale, or the state's energy per unit length where it is larger: the
  // gradient's rounding error grows with the internal forces.
  return options_.gradient_tolerance *
         (model_->force_scale() + std::abs(energy) / model_->length_scale());
}

void EquilibriumSolver::Finish(EquilibriumResult* result, int known_stability) {
  if (result->status == EquilibriumResult::Status::kFailed) {
    result->stable = false;
  } else {
    result->stable = known_stability >= 0 ? known_stability == 1 : IsStable(result->x);
  }
  result->strains = model_->Strains(result->x);
}

// Over 80 lines: one Newton loop whose steps share the iterate, its factorisation and the step.
EquilibriumResult EquilibriumSolver::SolveNewton(const Eigen::VectorXd& /*m*/, Eigen::VectorXd x) {
  Workspace& w = *workspace_;
  EquilibriumResult result;
  double energy = model_->EnergyAndGradient(x, &w.gradient);
  double mu = 0.0;  // last shift that worked; the next indefinite Hessian starts from it.
  // The unshifted factorisation of the last iterate says whether the minimum is stable when the
  // last step moved nothing by more than 1e-6 of the object's size and no pivot was within 1e-6
  // of zero relative to the largest: then it saves one Hessian and factorisation per solve.
  int last_stability = -1;  // -1 unknown, 0 indefinite, 1 positive definite.
  bool last_clear = false;
  double last_move = std::numeric_limits<double>::infinity();
  int known_stability = -1;
  for (int iteration = 0;; ++iteration) {
    w.Gather(w.gradient, &w.gradient_free);
    result.gradient_norm = w.free.empty() ? 0.0 : w.gradient_free.lpNorm<Eigen::Infinity>();
    result.iterations = iteration;
    if (result.gradient_norm <= GradientLimit(energy)) {
      result.status = EquilibriumResult::Status::kConverged;
      if (last_stability >= 0 && last_clear && last_move <= 1e-6 * model_->length_scale()) {
        known_stability = last_stability;
      }
      break;
    }
    if (!std::isfinite(energy) || !std::isfinite(result.gradient_norm)) {
      result.status = EquilibriumResult::Status::kFailed;
      break;
    }
    if (iteration >= options_.max_iterations) {
      result.status = EquilibriumResult::Status::kMaxIterations;
      break;
    }
    model_->Hessian(x, &w.hessian);
    if (w.ExtractFreeBlock()) w.Gather(w.gradient, &w.gradient_free);
    bool factorised = w.use_band && w.FactoriseBand();
    if (!factorised) factorised = w.Factorise(0.0);
    const bool unshifted = factorised && (w.band_factorised || w.PositiveDefinite());
    last_stability = factorised ? (unshifted ? 1 : 0) : -1;
    if (factorised) last_clear = w.PivotRatio() >= 1e-6;
    if (unshifted) {
      w.NewtonDirection();
    } else if (factorised) {
      // Indefinite: negative pivots flipped (negative curvature is followed downhill), tiny ones
      // raised to 1e-8 of the largest.
      const double largest = w.cholesky.vectorD().lpNorm<Eigen::Infinity>();
      w.ModifiedNewtonDirection(1e-8 * largest);
    } else {
      // A vanishing pivot: shift by μI, growing μ until the factorisation is positive definite.
      double diagonal_size = 0.0;
      w.FillFreeBlock();
      for (int slot : w.diagonal) {
        diagonal_size = std::max(diagonal_size, std::abs(w.hessian_free.valuePtr()[slot]));
      }
      mu = std::max(mu * 0.1, 1e-10 * std::max(diagonal_size, model_->force_scale()));
      while (!(w.Factorise(mu) && w.PositiveDefinite())) {
        mu *= 10.0;
        if (!std::isfinite(mu) || mu > 1e30) break;
      }
      if (!(mu <= 1e30)) {
        result.status = EquilibriumResult::Status::kFailed;
        break;
      }
      w.NewtonDirection();
    }
    const double slope = w.gradient_free.dot(w.direction_free);
    // Newton decrement: the predicted decrease is below the energy's rounding error.
    if (unshifted && -slope <= 64.0 * kEpsilon * std::abs(energy)) {
      result.status = EquilibriumResult::Status::kConverged;
      known_stability = 1;  // factorised at this very state.
      break;
    }
    w.Scatter(w.direction_free, &w.direction);
    // Armijo backtracking. The full step, which near the minimum is taken, is evaluated with its
    // gradient; a shortened one without, its gradient then follows.
    double step = 1.0;
    double trial_energy = 0.0;
    bool accepted = false;
    int k = 0;
    for (; k < 60; ++k) {
      w.trial = x + step * w.direction;
      trial_energy =
          k == 0 ? model_->EnergyAndGradient(w.trial, &w.trial_gradient) : model_->Energy(w.trial);
      if (std::isfinite(trial_energy) &&
          trial_energy <= energy + 1e-4 * step * slope + 16.0 * kEpsilon * std::abs(energy)) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      result.status = EquilibriumResult::Status::kFailed;
      break;
    }
    last_move = step * w.direction_free.lpNorm<Eigen::Infinity>();
    x.swap(w.trial);
    if (k == 0) {
      w.gradient.swap(w.trial_gradient);
      energy = trial_energy;
    } else {
      energy = model_->EnergyAndGradient(x, &w.gradient);
    }
  }
  result.x = std::move(x);
  result.energy = energy;
  Finish(&result, known_stability);
  return result;
}

// Over 80 lines: PR+ and its strong-Wolfe line search inline, sharing the bracket and slopes.
EquilibriumResult EquilibriumSolver::SolveConjugateGradient(const Eigen::VectorXd& /*m*/,
                                                            Eigen::VectorXd x) {
  Workspace& w = *workspace_;
  EquilibriumResult result;
  const long max_iterations = 200L * options_.max_iterations;
  double energy = model_->EnergyAndGradient(x, &w.gradient);
  w.Gather(w.gradient, &w.gradient_free);
  w.direction_free = -w.gradient_free;
  double step = 0.0;
  double previous_slope = 0.0;
  bool steepest = true;  // the direction is the steepest descent.
  for (long iteration = 0;; ++iteration) {
    result.gradient_norm = w.free.empty() ? 0.0 : w.gradient_free.lpNorm<Eigen::Infinity>();
    result.iterations = static_cast<int>(iteration);
    if (result.gradient_norm <= GradientLimit(energy)) {
      result.status = EquilibriumResult::Status::kConverged;
      break;
    }
    if (!std::isfinite(energy) || iteration >= max_iterations) {
      result.status = std::isfinite(energy) ? EquilibriumResult::Status::kMaxIterations
                                            : EquilibriumResult::Status::kFailed;
      break;
    }
    double slope = w.gradient_free.dot(w.direction_free);
    if (slope >= 0.0) {  // not a descent direction: restart along the steepest descent.
      w.direction_free = -w.gradient_free;
      slope = -w.gradient_free.squaredNorm();
      steepest = true;
    }
    w.Scatter(w.direction_free, &w.direction);
    // First trial step: the previous step scaled by the ratio of slopes (Nocedal & Wright 3.60),
    // or a move of a thousandth of the object's size.
    const double direction_size = w.direction_free.lpNorm<Eigen::Infinity>();
    double trial_step = iteration == 0 || step == 0.0
                            ? 1e-3 * model_->length_scale() / direction_size
                            : step * std::min(10.0, previous_slope / slope);
    // Line search for the strong Wolfe conditions, c1 = 1e-4, c2 = 0.1 (Nocedal & Wright Alg. 3.5
    // and 3.6), with safeguarded quadratic interpolation in the zoom.
    // Energies closer than the rounding slack count as equal: the derivative decides then.
    const double armijo_slack = 64.0 * kEpsilon * std::abs(energy);
    double trial_energy = energy;
    double trial_slope = slope;
    auto evaluate = [&](double t) {
      w.trial = x + t * w.direction;
      trial_energy = model_->EnergyAndGradient(w.trial, &w.trial_gradient);
      trial_slope = 0.0;
      for (int i : w.free) trial_slope += w.trial_gradient[i] * w.direction[i];
    };
    auto sufficient = [&](double t) {
      return std::isfinite(trial_energy) &&
             trial_energy <= energy + 1e-4 * t * slope + armijo_slack;
    };
    bool found = false;
    double lo = 0.0, lo_energy = energy, lo_slope = slope, hi = 0.0, hi_energy = 0.0;
    bool bracketed = false;
    for (int k = 0; k < 40 && !found && !bracketed; ++k) {
      evaluate(trial_step);
      if (!sufficient(trial_step) || (k > 0 && trial_energy > lo_energy + armijo_slack)) {
        hi = trial_step;
        hi_energy = trial_energy;
        bracketed = true;
      } else if (std::abs(trial_slope) <= -0.1 * slope) {
        found = true;
      } else if (trial_slope >= 0.0) {
        hi = lo;
        hi_energy = lo_energy;
        lo = trial_step;
        lo_energy = trial_energy;
        lo_slope = trial_slope;
        bracketed = true;
      } else {
        lo = trial_step;
        lo_energy = trial_energy;
        lo_slope = trial_slope;
        trial_step *= 4.0;
      }
    }
    for (int k = 0; k < 40 && bracketed && !found; ++k) {
      const double span = hi - lo;
      const double curvature = hi_energy - lo_energy - lo_slope * span;
      double t = lo - lo_slope * span * span / (2.0 * curvature);
      const double a = std::min(lo, hi), b = std::max(lo, hi);
      if (!std::isfinite(t) || !(curvature > 0.0) || t < a + 0.1 * (b - a) ||
          t > b - 0.1 * (b - a)) {
        t = 0.5 * (lo + hi);
      }
      evaluate(t);
      if (!sufficient(t) || trial_energy > lo_energy + armijo_slack) {
        hi = t;
        hi_energy = trial_energy;
      } else {
        if (std::abs(trial_slope) <= -0.1 * slope) {
          trial_step = t;
          found = true;
          break;
        }
        if (trial_slope * (hi - lo) >= 0.0) {
          hi = lo;
          hi_energy = lo_energy;
        }
        lo = t;
        lo_energy = trial_energy;
        lo_slope = trial_slope;
      }
      if (std::abs(hi - lo) <= 4.0 * kEpsilon * std::max(std::abs(lo), std::abs(hi))) break;
    }
    if (!found) {
      if (lo > 0.0 && lo_energy < energy) {  // the best point found still decreases the energy.
        trial_step = lo;
        evaluate(trial_step);
      } else if (!steepest) {  // retry once along the steepest descent.
        w.direction_free = -w.gradient_free;
        steepest = true;
        step = 0.0;
        continue;
      } else {
        result.status = EquilibriumResult::Status::kFailed;
        break;
      }
    }
    step = trial_step;
    previous_slope = slope;
    x.swap(w.trial);
    w.gradient.swap(w.trial_gradient);
    energy = trial_energy;
    w.previous_gradient_free = w.gradient_free;
    w.Gather(w.gradient, &w.gradient_free);
    // Polak-Ribière+, restarted every n iterations.
    const double beta =
        (iteration + 1) % std::max<long>(1, static_cast<long>(w.free.size())) == 0
            ? 0.0
            : std::max(0.0, w.gradient_free.dot(w.gradient_free - w.previous_gradient_free) /
                                w.previous_gradient_free.squaredNorm());
    w.direction_free = -w.gradient_free + beta * w.direction_free;
    steepest = beta == 0.0;
  }
  result.x = std::move(x);
  result.energy = energy;
  Finish(&result, -1);
  return result;
}

ContinuationResult FollowConstraintPath(EquilibriumSolver& solver, const Eigen::VectorXd& m0,
                                        const Eigen::VectorXd& x0, const Eigen::VectorXd& m1,
                                        const ContinuationOptions& options) {
  const ElasticModel& model = solver.model();
  DEFORMD_REQUIRE(options.steps >= 1,
                  "steps must be at least 1, got " + std::to_string(options.steps));
  DEFORMD_REQUIRE(m0.size() == model.num_constraints() && m1.size() == model.num_constraints(),
                  "constraints must have " + std::to_string(model.num_constraints()) + " values");
  DEFORMD_REQUIRE(x0.size() == model.num_coordinates(),
                  "start state must have " + std::to_string(model.num_coordinates()) +
                      " coordinates, got " + std::to_string(x0.size()));
  const double max_jump = options.max_jump > 0.0 ? options.max_jump : 0.1 * model.length_scale();
  // Below this the prediction counts as exact, whatever the predicted move: a hundredth of a
  // millimetre per metre of object.
  const double floor = 1e-5 * model.length_scale();
  ContinuationResult result;
  result.states.reserve(static_cast<std::size_t>(options.steps + 1));
  result.states.push_back(x0);
  Shape previous_shape = model.ComputeShape(x0);
  for (int i = 1; i <= options.steps; ++i) {
    const Eigen::VectorXd m = m0 + (m1 - m0) * (static_cast<double>(i) / options.steps);
    const std::vector<Eigen::VectorXd>& s = result.states;
    // Fig. 4: the first step starts from x0, the second from a linear extrapolation of the last
    // two states, the others from a quadratic extrapolation of the last three.
    Eigen::VectorXd prediction;
    if (i == 1) {
      prediction = s[0];
    } else if (i == 2) {
      prediction = 2.0 * s[1] - s[0];
    } else {
      prediction = 3.0 * s[i - 1] - 3.0 * s[i - 2] + s[i - 3];
    }
    model.ApplyConstraint(m, &prediction);
    if (i > 1) model.PrepareStart(&prediction);  // an extrapolation, not a converged state.
    const EquilibriumResult step = solver.Solve(m, prediction);
    const Shape predicted_shape = model.ComputeShape(prediction);
    const Shape shape = model.ComputeShape(step.x);
    const double predicted_move = DeformationDistance(predicted_shape, previous_shape);
    const double miss = DeformationDistance(shape, predicted_shape);
    const double move = DeformationDistance(shape, previous_shape);
    if (!step.converged()) {
      result.status = ContinuationResult::Status::kNotConverged;
    } else if (miss > max_jump ||
               (i > 1 && miss > floor && miss > options.jump_factor * predicted_move)) {
      result.status = ContinuationResult::Status::kBranchJump;
    } else if (!step.stable) {
      result.status = ContinuationResult::Status::kUnstable;
    } else if (!step.admissible()) {
      result.status = ContinuationResult::Status::kInadmissible;
    } else if (options.max_step_move > 0.0 && move > options.max_step_move) {
      result.status = ContinuationResult::Status::kStepTooLong;
      result.max_step_displacement = std::max(result.max_step_displacement, move);
    } else {
      result.max_step_displacement = std::max(result.max_step_displacement, move);
      result.states.push_back(step.x);
      previous_shape = shape;
      continue;
    }
    result.failed_step = i;
    return result;
  }
  result.status = ContinuationResult::Status::kOk;
  return result;
}

}  // namespace deformd::planner
