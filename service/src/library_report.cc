#include "deformd/service/library_report.h"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

namespace deformd::service {
namespace {

std::string Bytes(std::uint64_t n) {
  char text[64];
  if (n >= (1u << 20)) {
    std::snprintf(text, sizeof text, "%.2f MiB (%llu bytes)", n / 1048576.0,
                  static_cast<unsigned long long>(n));
  } else {
    std::snprintf(text, sizeof text, "%.1f KiB (%llu bytes)", n / 1024.0,
                  static_cast<unsigned long long>(n));
  }
  return text;
}

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char text[32];
  if (seconds < 60) {
    std::snprintf(text, sizeof text, "%.0fs", std::ceil(seconds));
  } else if (seconds < 3600) {
    std::snprintf(text, sizeof text, "%dm%02ds", static_cast<int>(seconds) / 60,
                  static_cast<int>(seconds) % 60);
  } else {
    std::snprintf(text, sizeof text, "%dh%02dm", static_cast<int>(seconds) / 3600,
                  (static_cast<int>(seconds) / 60) % 60);
  }
  return text;
}

std::string Hex(std::uint64_t v) {
  char text[19];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(v));
  return text;
}

std::string ObjectName(const std::string& parameter_text) {
  const std::string key = "name=";
  const std::size_t at = parameter_text.rfind(key, 0) == 0 ? 0 : parameter_text.find("\n" + key);
  if (at == std::string::npos) return "";
  const std::size_t begin = at == 0 ? key.size() : at + 1 + key.size();
  return parameter_text.substr(begin, parameter_text.find('\n', begin) - begin);
}

}  // namespace

int DefaultLibrarySamples(planner::ModelType type) {
  switch (type) {
    case planner::ModelType::kBezierPlate:
      return 1100;
    case planner::ModelType::kSplinePlate:
      return 1000;
    case planner::ModelType::kSpringPipe:
      return 510;  // ~98 % are kept in paper-pipe.yaml's ranges: 500 deformations (§5.3).
    case planner::ModelType::kElasticRod:
      return 500;
  }
  return 500;
}

void PrintLibraryReport(const LibraryReport& report, std::ostream& out) {
  const planner::LibraryFileInfo& i = report.info;
  const planner::LibraryBuildSummary& s = i.summary;
  const std::string name = ObjectName(i.parameter_text);
  out << "library      " << report.path << " (format " << i.format_version << ")\n";
  out << "object       " << (name.empty() ? "?" : name) << ", " << i.model_type << ", parameters "
      << Hex(i.parameter_hash) << (report.object_checked ? " (matches the object file)" : "")
      << "\n";
  out << "samples      " << s.samples << " constraint samples, seed " << i.options.seed
      << ", neighbors " << i.options.neighbors << ", max step "
      << i.options.max_step_displacement * 1e3 << " mm\n";
  out << "deformations " << i.num_deformations << " kept; rejected: " << s.rejected_unstable
      << " unstable, " << s.rejected_inadmissible << " beyond elastic limits, "
      << s.rejected_not_converged << " not converged, " << s.rejected_duplicate
      << " duplicate branch\n";
  out << "edges        " << i.num_edges << " made; refused: " << s.edges_refused_jump
      << " branch jump, " << s.edges_refused_unstable << " unstable, "
      << s.edges_refused_inadmissible << " beyond elastic limits, " << s.edges_refused_not_converged
      << " not converged\n";
  out << "file         " << Bytes(i.file_bytes) << "\n";
  if (report.build_seconds >= 0) {
    out << std::fixed << std::setprecision(2) << "time         " << report.build_seconds << " s ("
        << report.jobs << (report.jobs == 1 ? " job" : " jobs") << ")\n";
    out.unsetf(std::ios::floatfield);
  }
}

std::string LibraryReportJson(const LibraryReport& report) {
  const planner::LibraryFileInfo& i = report.info;
  const planner::LibraryBuildSummary& s = i.summary;
  nlohmann::json j;
  j["path"] = report.path;
  j["format_version"] = i.format_version;
  j["object"] = ObjectName(i.parameter_text);
  j["model_type"] = i.model_type;
  j["parameter_hash"] = Hex(i.parameter_hash);
  j["object_checked"] = report.object_checked;
  j["seed"] = i.options.seed;
  j["samples"] = s.samples;
  j["neighbors"] = i.options.neighbors;
  j["max_step_displacement_m"] = i.options.max_step_displacement;
  j["deformations"] = {{"kept", i.num_deformations},
                       {"rejected_unstable", s.rejected_unstable},
                       {"rejected_beyond_limits", s.rejected_inadmissible},
                       {"rejected_not_converged", s.rejected_not_converged},
                       {"rejected_duplicate", s.rejected_duplicate}};
  j["edges"] = {{"made", i.num_edges},
                {"refused_branch_jump", s.edges_refused_jump},
                {"refused_unstable", s.edges_refused_unstable},
                {"refused_beyond_limits", s.edges_refused_inadmissible},
                {"refused_not_converged", s.edges_refused_not_converged}};
  j["file_bytes"] = i.file_bytes;
  if (report.build_seconds >= 0) {
    j["build_seconds"] = report.build_seconds;
    j["jobs"] = report.jobs;
  }
  return j.dump(2) + "\n";
}

BuildProgressPrinter::BuildProgressPrinter(std::ostream& out, bool terminal)
    : out_(out), terminal_(terminal) {}

void BuildProgressPrinter::operator()(const planner::LibraryBuildProgress& p) {
  if (p.phase != phase_) {
    Finish();
    phase_ = p.phase;
    last_print_ = -1e9;
  }
  const bool last = p.done == p.total;
  if (!last && p.seconds - last_print_ < (terminal_ ? 0.25 : 5.0)) return;
  last_print_ = p.seconds;
  const double rate = p.seconds > 0 ? p.done / p.seconds : 0.0;
  const double left = rate > 0 ? (p.total - p.done) / rate : -1.0;
  std::ostringstream line;
  line << std::left << std::setw(13) << p.phase << std::right << p.done << "/" << p.total << "  "
       << std::fixed << std::setprecision(1) << rate << "/s  "
       << (last ? "done in " + Duration(p.seconds) : "about " + Duration(left) + " left");
  if (terminal_) {
    out_ << "\r" << line.str() << "\033[K" << std::flush;
    open_line_ = true;
    if (last) Finish();
  } else {
    out_ << line.str() << "\n" << std::flush;
  }
}

void BuildProgressPrinter::Finish() {
  if (open_line_) out_ << "\n" << std::flush;
  open_line_ = false;
}

}  // namespace deformd::service
