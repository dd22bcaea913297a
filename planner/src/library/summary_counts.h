// Counting refused edges in a build summary: the build and the file reader both do.
#pragma once

#include "deformd/planner/library/deformation_library.h"

namespace deformd::planner::library_detail {

inline void CountRefusal(EdgeRefusal reason, LibraryBuildSummary* s) {
  switch (reason) {
    case EdgeRefusal::kBranchJump:
      ++s->edges_refused_jump;
      break;
    case EdgeRefusal::kUnstable:
      ++s->edges_refused_unstable;
      break;
    case EdgeRefusal::kInadmissible:
      ++s->edges_refused_inadmissible;
      break;
    case EdgeRefusal::kNotConverged:
      ++s->edges_refused_not_converged;
      break;
  }
}

}  // namespace deformd::planner::library_detail
