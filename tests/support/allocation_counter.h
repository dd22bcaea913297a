// Counts every operator new of a test process (the replacement lives in allocation_counter.cc),
// to show that a hot path allocates nothing.
#pragma once

namespace deformd::perception::testing {
long AllocationCount();
}
