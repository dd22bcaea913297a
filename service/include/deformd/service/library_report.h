// The figures deformctl prints about a deformation library, shared by `precompute` (after a build)
// and `library-info` (for an existing file), as text for people or JSON for scripts.
#pragma once

#include <ostream>
#include <string>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::service {

// Constraint samples `deformctl precompute` draws when --samples is not given: enough for the
// paper's figures (§5.1 plate: over 2,000 deformations from 1,100 samples on two branches, of
// which about 6 % bend past the elastic limit; §5.3 pipe: 500 samples).
int DefaultLibrarySamples(planner::ModelType type);

struct LibraryReport {
  std::string path;
  planner::LibraryFileInfo info;  // what the file holds (totals over its build and growth).
  double build_seconds = -1.0;    // wall time of this run's build, or < 0 when not built here.
  int jobs = 0;                   // threads of this run's build.
  bool object_checked = false;    // the file was loaded against an object file.
};

// Human-readable summary, one figure per line.
void PrintLibraryReport(const LibraryReport& report, std::ostream& out);
// The same figures as one JSON object (pretty-printed), newline-terminated.
std::string LibraryReportJson(const LibraryReport& report);

// A progress line printer for builds: rate and time left, on a terminal rewritten in place, else a
// line at most every few seconds. Writes to `out` (stderr in deformctl).
class BuildProgressPrinter {
 public:
  explicit BuildProgressPrinter(std::ostream& out, bool terminal);
  void operator()(const planner::LibraryBuildProgress& progress);
  // Ends the current line, if one is open.
  void Finish();

 private:
  std::ostream& out_;
  bool terminal_;
  std::string phase_;
  double last_print_ = -1e9;
  bool open_line_ = false;
};

}  // namespace deformd::service
