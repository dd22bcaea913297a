#include "deformd/planner/library/branch_guess.h"

#include <stdexcept>
#include <string>

#include "deformd/planner/check.h"

namespace deformd::planner {

int NumBranches(const ElasticModel& model) { return model.num_branches(); }

Eigen::VectorXd BranchGuess(const ElasticModel& model, const Eigen::VectorXd& m, int branch) {
  DEFORMD_REQUIRE(branch >= 0 && branch < NumBranches(model),
                  "branch " + std::to_string(branch) + " of a " + std::string(model.type()) +
                      ", which has " + std::to_string(NumBranches(model)));
  return model.BranchInitialGuess(m, branch);
}

}  // namespace deformd::planner
