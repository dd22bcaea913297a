#include "deformd/planner/check.h"

#include <cstdio>
#include <cstdlib>

namespace deformd::planner {

void FailDemand(const std::string& why, const char* condition, const char* file, int line) {
  std::fprintf(stderr, "deformd: internal error: %s (%s is false at %s:%d)\n", why.c_str(),
               condition, file, line);
  std::fflush(stderr);
  std::abort();
}

}  // namespace deformd::planner
