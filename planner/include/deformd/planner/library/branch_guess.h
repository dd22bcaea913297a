// The equilibrium branches the library seeds at every constraint sample. A thin plate whose held
// edges are pushed together buckles up or down: two stable equilibria at one d (§5.1), and a
// minimisation finds only the one its initial guess leans towards, so the library asks for both.
#pragma once

#include <Eigen/Core>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner {

// How many initial guesses the library minimises from at each constraint sample: the model's
// num_branches() (2 for the plates, bulging towards +x3 and towards -x3; 1 otherwise).
int NumBranches(const ElasticModel& model);

// The initial guess for `branch` in [0, NumBranches(model)): model.BranchInitialGuess(m, branch)
// (branch 0 is model.InitialGuess(m)). @throws std::invalid_argument for another branch.
Eigen::VectorXd BranchGuess(const ElasticModel& model, const Eigen::VectorXd& m, int branch);

}  // namespace deformd::planner
