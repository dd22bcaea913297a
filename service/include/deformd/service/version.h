// The version of deformd, from the top-level project() call.
#pragma once

namespace deformd::service {
inline constexpr const char* kVersion = DEFORMD_VERSION;
}  // namespace deformd::service
