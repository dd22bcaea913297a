// The equilibrium branches the library seeds at every constraint sample. A thin plate whose held
// edges are pushed together buckles up or down: two stable equilibria at one d (§5.1), and a
// minimisation finds only the one its initial guess leans towards, so the library asks for both.
#pragma once

#include <Eigen/Core>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner {

// How many initial guesses the library minimises from at each constraint sample: 2 for the
// bezier_plate (bulging towards +x3 and towards -x3), 1 for models without a discrete symmetry.
int NumBranches(const ElasticModel& model);

// The initial guess for `branch` in [0, NumBranches(model)): branch 0 is model.InitialGuess(m),
// branch 1 of a bezier_plate its mirror image through the plane x3 = 0 (the held edges lie in it,
// so the mirror satisfies the same constraint). @throws std::invalid_argument for another branch.
Eigen::VectorXd BranchGuess(const ElasticModel& model, const Eigen::VectorXd& m, int branch);

}  // namespace deformd::planner
