#include "deformd/planner/library/branch_guess.h"

#include <stdexcept>
#include <string>

namespace deformd::planner {

int NumBranches(const ElasticModel& model) { return model.type() == "bezier_plate" ? 2 : 1; }

Eigen::VectorXd BranchGuess(const ElasticModel& model, const Eigen::VectorXd& m, int branch) {
  if (branch < 0 || branch >= NumBranches(model)) {
    throw std::invalid_argument("branch " + std::to_string(branch) + " of a " +
                                std::string(model.type()) + ", which has " +
                                std::to_string(NumBranches(model)));
  }
  Eigen::VectorXd x = model.InitialGuess(m);
  if (branch == 1) {
    // A bezier_plate state is (x1, x3) per control point (bezier_plate.h): negate every x3.
    for (Eigen::Index i = 1; i < x.size(); i += 2) x[i] = -x[i];
    model.ApplyConstraint(m, &x);
  }
  return x;
}

}  // namespace deformd::planner
