// The verbs of deformctl. Each verb lives in its own service/src/cli_*.cc and registers itself on
// the application here; the callback stores the process exit code in `exit_code`.
#pragma once

namespace CLI {
class App;
}

namespace deformd::planner {
enum class PathQuality;
}

namespace deformd::service {

// --quality best|first on a verb that plans, into `quality` (which keeps its default when absent).
void AddQualityOption(CLI::App& cmd, planner::PathQuality* quality);

// A user-facing failure: main prints "deformctl: <what>" and exits with `code`.

void AddVersionCommand(CLI::App& app, int& exit_code);
// plan-offline: solve a scenario file end to end; exit 2 when no path, 3 when validation fails.
void AddPlanOfflineCommand(CLI::App& app, int& exit_code);
void AddStatusCommand(CLI::App& app, int& exit_code);
void AddPlanCommand(CLI::App& app, int& exit_code);
// deformctl publish-map FILE|--scenario FILE: an OctoMap on rt/octomap_binary.
void AddPublishMapCommand(CLI::App& app, int& exit_code);
// deformctl solve --object FILE --constraint v1,v2,... [--solver newton|cg] [--json]
void AddSolveCommand(CLI::App& app, int& exit_code);
void AddMapInfoCommand(CLI::App& app, int& exit_code);
// deformctl precompute --object FILE --out FILE.dlib [--samples N] [--neighbors K] [--jobs J] ...
// deformctl precompute --scenario FILE [--out FILE] [--library FILE] [--nodes N]: a workspace
// roadmap grown with no map.
void AddPrecomputeCommand(CLI::App& app, int& exit_code);
// deformctl library-info FILE.dlib [--object FILE] [--json]
void AddLibraryInfoCommand(CLI::App& app, int& exit_code);
// deformctl watch [--domain D] [--profile FILE] [--count N|--seconds S] [--out FILE] [--json]
void AddWatchCommand(CLI::App& app, int& exit_code);
// deformctl render --path FILE [--scenario FILE] --out FILE.png [--width W] [--height H]
void AddRenderCommand(CLI::App& app, int& exit_code);

}  // namespace deformd::service
