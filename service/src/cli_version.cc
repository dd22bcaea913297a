#include <CLI/CLI.hpp>
#include <iostream>

#include "deformd/service/cli.h"
#include "deformd/service/version.h"

namespace deformd::service {

void AddVersionCommand(CLI::App& app, int& exit_code) {
  CLI::App* cmd = app.add_subcommand("version", "Print the deformd version and exit");
  cmd->callback([&exit_code] {
    std::cout << "deformd " << kVersion << "\n";
    exit_code = 0;
  });
}

}  // namespace deformd::service
