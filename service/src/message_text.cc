#include "deformd/service/message_text.h"

#include <iomanip>
#include <sstream>

namespace deformd::service {

const char* PlanStatusName(deformd::srv::PlanStatus status) {
  switch (status) {
    case deformd::srv::SOLVED:
      return "SOLVED";
    case deformd::srv::NO_PATH:
      return "NO_PATH";
    case deformd::srv::DEADLINE:
      return "DEADLINE";
    case deformd::srv::INVALID_REQUEST:
      return "INVALID_REQUEST";
    case deformd::srv::NO_MAP:
      return "NO_MAP";
    case deformd::srv::UNKNOWN_OBJECT:
      return "UNKNOWN_OBJECT";
    case deformd::srv::BUSY:
      return "BUSY";
    case deformd::srv::INTERNAL:
      return "INTERNAL";
    case deformd::srv::VALIDATION_FAILED:
      return "VALIDATION_FAILED";
  }
  return "UNKNOWN_STATUS";
}

const char* PathQualityName(deformd::srv::PathQuality quality) {
  switch (quality) {
    case deformd::srv::BEST:
      return "BEST";
    case deformd::srv::FIRST:
      return "FIRST";
    case deformd::srv::BEST_BY_DEADLINE:
      return "BEST_BY_DEADLINE";
  }
  return "UNKNOWN_QUALITY";
}

std::string FormatStatus(const deformd::msg::ServiceStatus& s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "deformd " << s.version() << ": " << s.state() << "\n";
  out << "  uptime          " << s.uptime_s() << " s\n";
  if (s.has_map()) {
    out << "  map             version " << s.map_version() << ", " << s.map_age_s() << " s old\n";
  } else {
    out << "  map             none yet\n";
  }
  if (!s.last_map_error().empty()) {
    out << "  last map error  " << s.last_map_error() << "\n";
  }
  out << "  objects         " << s.objects().size() << "\n";
  for (const auto& o : s.objects()) {
    out << "    " << o.object_id() << ": ";
    if (o.library_deformations() == 0) {
      out << "no library loaded\n";
    } else {
      out << "library " << o.library_deformations() << " deformations / " << o.library_edges()
          << " edges, roadmap " << o.roadmap_nodes() << " nodes / " << o.roadmap_edges()
          << " edges, " << (o.memory_bytes() >> 20) << " of " << (o.max_memory_bytes() >> 20)
          << " MB\n";
    }
  }
  out << "  queue           " << s.queue_depth() << " of " << s.queue_capacity() << "\n";
  out << "  requests        " << s.requests_received() << " received, " << s.replies_sent()
      << " answered\n";
  out << "  reply latency   p50 " << s.latency_p50_ms() << " ms, p99 " << s.latency_p99_ms()
      << " ms\n";
  if (s.requests_undecodable() + s.requests_bad_header() > 0) {
    out << "  refused         " << s.requests_undecodable() << " undecodable (answered), "
        << s.requests_bad_header() << " with a malformed rmw_cyclonedds_cpp header (unanswered)\n";
  }
  if (s.streams_refused() > 0) {
    out << "  streams refused " << s.streams_refused()
        << " (all limits.max_streams places taken)\n";
  }
  if (!s.ha_role().empty()) {
    out << "  ha              " << s.ha_role() << ", ownership strength " << s.ownership_strength()
        << "\n";
  }
  if (s.incompatible_qos() > 0) {
    out << "  incompatible    " << s.incompatible_qos()
        << " remote endpoints' QoS (deformd's log names the policy)\n";
  }
  return out.str();
}

}  // namespace deformd::service
