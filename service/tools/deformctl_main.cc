// deformctl: the command line of deformd (solve, map-info, precompute, plan-offline, plan, ...).
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "deformd/service/cli.h"

int main(int argc, char** argv) {
  CLI::App app{"deformctl: plan, inspect and drive deformd, the planner for elastic objects"};
  app.require_subcommand(1);
  int exit_code = 0;
  deformd::service::AddVersionCommand(app, exit_code);
  deformd::service::AddPlanOfflineCommand(app, exit_code);
  deformd::service::AddStatusCommand(app, exit_code);
  deformd::service::AddPlanCommand(app, exit_code);
  deformd::service::AddPublishMapCommand(app, exit_code);
  deformd::service::AddSolveCommand(app, exit_code);
  deformd::service::AddMapInfoCommand(app, exit_code);
  deformd::service::AddPrecomputeCommand(app, exit_code);
  deformd::service::AddLibraryInfoCommand(app, exit_code);
  deformd::service::AddWatchCommand(app, exit_code);
  deformd::service::AddRenderCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "deformctl: error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
