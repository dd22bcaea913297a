// deformd: the planning service daemon. Joins a DDS domain through a deformd Fast DDS profile and
// serves until SIGINT or SIGTERM (exit 0) or for a set time.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "deformd/service/dds_options.h"
#include "deformd/service/serve.h"
#include "deformd/service/version.h"

int main(int argc, char** argv) {
  // Before any thread exists, so Fast DDS's threads inherit the mask and only Serve sees them.
  deformd::service::BlockStopSignals();

  CLI::App app{"deformd: the planning service for elastic objects held by two actuators"};
  app.set_version_flag("--version", std::string("deformd ") + deformd::service::kVersion);
  app.require_subcommand(1);

  deformd::service::DdsOptions dds;
  deformd::service::ServeOptions serve;
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Join a DDS domain and serve: status heartbeat on rt/deformd/status and, with --config, "
      "plan requests on rq/deformd/planRequest");
  cmd->add_option("--config", serve.config,
                  "Service configuration (YAML, e.g. deploy/config/deformd.yaml): DDS domain and "
                  "profile, objects, workspace, workers, limits, security. Replaces --profile, "
                  "--domain, --keystore, --enclave and --status-period, and serves plan requests")
      ->check(CLI::ExistingFile);
  deformd::service::AddDdsOptions(*cmd, dds);
  cmd->add_option("--run-for", serve.run_for_s,
                  "Stop by itself after this many seconds (default 0: run until SIGINT/SIGTERM)");
  cmd->add_option("--status-period", serve.status_period_s,
                  "Seconds between two heartbeats on rt/deformd/status (default 1)");
  int exit_code = 0;
  cmd->callback([&] {
    serve.profile = dds.profile;
    serve.domain_id = dds.domain_id;
    serve.security = dds.security;
    exit_code = deformd::service::Serve(serve);
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "deformd: error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
