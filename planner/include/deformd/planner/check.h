// The three tiers of checks STYLE.md asks for (after Drake's DRAKE_ASSERT, DRAKE_DEMAND and
// DRAKE_THROW_UNLESS): an author's assumption checked in debug builds, an internal invariant
// checked always, and a precondition on what a user gave, refused with a message they can act on.
#pragma once

#include <stdexcept>
#include <string>

// An assumption of the code's author, checked only in debug builds (no NDEBUG): in a release
// build `condition` is compiled but never evaluated. Fails as DEFORMD_DEMAND does.
#ifdef NDEBUG
#define DEFORMD_ASSERT(condition) \
  do {                            \
    if (false) (void)(condition); \
  } while (false)
#else
#define DEFORMD_ASSERT(condition) DEFORMD_DEMAND(condition, "an assumption of the code failed")
#endif

// An internal invariant, checked in every build. When `condition` is false the process prints
// `why` (an expression convertible to std::string, evaluated only then), the condition and where
// it is in the code on stderr, and aborts: the code is wrong, and going on would make it worse.
#define DEFORMD_DEMAND(condition, why)                                                  \
  do {                                                                                  \
    if (!(condition)) {                                                                 \
      ::deformd::planner::FailDemand(std::string(why), #condition, __FILE__, __LINE__); \
    }                                                                                   \
  } while (false)

// A precondition on user input (arguments, options, requests): when `condition` is false, throws
// std::invalid_argument with `message` (an expression convertible to std::string, evaluated only
// then), which says in the user's words what is wrong.
#define DEFORMD_REQUIRE(condition, message)                 \
  do {                                                      \
    if (!(condition)) throw std::invalid_argument(message); \
  } while (false)

namespace deformd::planner {

// What DEFORMD_DEMAND calls: writes the message and aborts.
[[noreturn]] void FailDemand(const std::string& why, const char* condition, const char* file,
                             int line);

}  // namespace deformd::planner
