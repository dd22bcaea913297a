// deformd's messages in words, for people and logs: the name of a plan status and a heartbeat
// one line per field. What the daemon logs and deformctl prints say it the same way.
#pragma once

#include <string>

#include "deformd/msg/ServiceStatus.h"
#include "deformd/srv/Plan.h"

namespace deformd::service {

/// "SOLVED", "NO_PATH", ... as in the IDL.
const char* PlanStatusName(deformd::srv::PlanStatus status);

/// "BEST", "FIRST", "BEST_BY_DEADLINE" as in the IDL.
const char* PathQualityName(deformd::srv::PathQuality quality);

/// One line per field, for people.
std::string FormatStatus(const deformd::msg::ServiceStatus& status);

}  // namespace deformd::service
