// deformctl library-info: what a deformation library file holds, checked whole.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/cli.h"
#include "deformd/service/library_report.h"
#include "deformd/service/object_file.h"

namespace deformd::service {
namespace {

struct LibraryInfoArgs {
  std::string file;
  std::string object;
  bool json = false;
};

void RunLibraryInfo(const LibraryInfoArgs& args) {
  LibraryReport report;
  report.path = args.file;
  if (!args.object.empty()) {
    // Loading against the object refuses a library built for other parameters.
    const auto model = planner::MakeModel(LoadObjectFile(args.object));
    planner::DeformationLibrary::Load(args.file, model);
    report.object_checked = true;
  }
  report.info = planner::ReadLibraryInfo(args.file);
  if (args.json) {
    std::cout << LibraryReportJson(report);
  } else {
    PrintLibraryReport(report, std::cout);
  }
}

}  // namespace

void AddLibraryInfoCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<LibraryInfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "library-info",
      "Print what a deformation library holds (object, deformations, edges and refusals, size), "
      "after checking its version and checksum");
  cmd->add_option("file", args->file, "Library file (.dlib)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--object", args->object,
                  "Object file: also check that the library was built for this object")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "Print the figures as JSON");
  cmd->callback([args, &exit_code] {
    RunLibraryInfo(*args);
    exit_code = 0;
  });
}

}  // namespace deformd::service
