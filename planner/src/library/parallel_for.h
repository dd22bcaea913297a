// Runs independent work items on a fixed number of threads. Each item writes only its own result
// slot, so what is computed never depends on the number of threads (byte-identical libraries).
#pragma once

#include <cstddef>
#include <functional>

namespace deformd::planner::library_detail {

// Calls body(index, worker) for every index in [0, count) on `jobs` threads (worker in
// [0, jobs)); the calling thread reports progress(done) at least after every `report_every`
// finished items and at the end. The first exception a body throws stops the rest and is
// rethrown here. jobs <= 1 runs everything on the calling thread.
void ParallelFor(std::size_t count, int jobs,
                 const std::function<void(std::size_t index, int worker)>& body,
                 const std::function<void(std::size_t done)>& progress);

}  // namespace deformd::planner::library_detail
