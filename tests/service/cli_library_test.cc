// deformctl precompute and library-info, run in-process as a user would type them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "deformctl_run.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/service/cli.h"

namespace deformd::service {
namespace {

const std::string kPlate =
    std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/paper-steel-plate.yaml";
const std::string kSpline =
    std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/paper-spline-plate.yaml";

CommandRun Deformctl(std::vector<std::string> words) {
  return RunDeformctl(
      [](CLI::App& app, int& exit_code) {
        AddPrecomputeCommand(app, exit_code);
        AddLibraryInfoCommand(app, exit_code);
      },
      std::move(words));
}

std::string TempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/deformd-cli-library-test-" +
         std::to_string(::getpid()) + "-" + name;
}

TEST(CliLibraryTest, PrecomputeWritesTheLibraryAndPrintsItsSummary) {
  const std::string path = TempPath("plate.dlib");
  const CommandRun run = Deformctl({"precompute", "--object", kPlate, "--out", path, "--samples",
                                    "5", "--neighbors", "3", "--jobs", "2", "--seed", "7"});
  ASSERT_EQ(run.exit_code, 0) << run.error;
  EXPECT_NE(run.out.find("object       paper-steel-plate, bezier_plate"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("samples      5 constraint samples, seed 7"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find(" kept; rejected: "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(" made; refused: "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("time         "), std::string::npos) << run.out;
  EXPECT_NE(run.err.find("deformations "), std::string::npos) << "progress on stderr";
  EXPECT_NE(run.err.find("/s"), std::string::npos) << "progress shows a rate: " << run.err;

  const CommandRun info = Deformctl({"library-info", path, "--object", kPlate, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.error;
  const nlohmann::json j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["model_type"], "bezier_plate");
  EXPECT_EQ(j["object"], "paper-steel-plate");
  EXPECT_EQ(j["samples"], 5);
  EXPECT_EQ(j["object_checked"], true);
  EXPECT_GT(j["deformations"]["kept"].get<int>(), 0);
  EXPECT_GT(j["file_bytes"].get<long>(), 0);

  const CommandRun grow = Deformctl({"precompute", "--object", kPlate, "--out", path, "--samples",
                                     "3", "--neighbors", "3", "--grow", "--json"});
  ASSERT_EQ(grow.exit_code, 0) << grow.error;
  EXPECT_EQ(nlohmann::json::parse(grow.out)["samples"], 8);
  ::unlink(path.c_str());
}

TEST(CliLibraryTest, PrecomputeDropsTheStoredWalksOverTheirLimitAndSaysSo) {
  const std::string with = TempPath("with-walks.dlib");
  const std::string without = TempPath("without-walks.dlib");
  const CommandRun full = Deformctl({"precompute", "--object", kPlate, "--out", with, "--samples",
                                     "5", "--neighbors", "3", "--json"});
  ASSERT_EQ(full.exit_code, 0) << full.error;
  EXPECT_EQ(full.err.find("stored walks would take"), std::string::npos) << full.err;
  const CommandRun lean =
      Deformctl({"precompute", "--object", kPlate, "--out", without, "--samples", "5",
                 "--neighbors", "3", "--json", "--edge-states-limit-mb", "0"});
  ASSERT_EQ(lean.exit_code, 0) << lean.error;
  EXPECT_NE(lean.err.find("the edges' stored walks would take "), std::string::npos) << lean.err;
  EXPECT_NE(lean.err.find(" MiB, over --edge-states-limit-mb 0.0: the library keeps none"),
            std::string::npos)
      << lean.err;
  const nlohmann::json a = nlohmann::json::parse(full.out);
  const nlohmann::json b = nlohmann::json::parse(lean.out);
  EXPECT_EQ(a["edges"], b["edges"]) << "the same edges, without their walks";
  EXPECT_LT(b["file_bytes"].get<long>(), a["file_bytes"].get<long>());
  const CommandRun info = Deformctl({"library-info", without, "--object", kPlate});
  EXPECT_EQ(info.exit_code, 0) << info.error;
  const CommandRun bad = Deformctl({"precompute", "--object", kPlate, "--out", without, "--samples",
                                    "1", "--edge-states-limit-mb", "-1"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.error.find("--edge-states-limit-mb: Value -1 not in range 0"), std::string::npos)
      << bad.error;
  ::unlink(with.c_str());
  ::unlink(without.c_str());
}

TEST(CliLibraryTest, LibraryInfoRefusesALibraryOfAnotherObject) {
  const std::string path = TempPath("other.dlib");
  ASSERT_EQ(Deformctl({"precompute", "--object", kPlate, "--out", path, "--samples", "1",
                       "--neighbors", "0"})
                .exit_code,
            0);
  const CommandRun run = Deformctl({"library-info", path, "--object", kSpline});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.error.find("was built for another object's parameters: the library is for a "
                           "bezier_plate, the object is a spline_plate"),
            std::string::npos)
      << run.error;
  ::unlink(path.c_str());
}

TEST(CliLibraryTest, PrecomputeRefusesAFolderThatDoesNotExistBeforeBuilding) {
  const CommandRun run = Deformctl({"precompute", "--object", kPlate, "--out",
                                    "/nonexistent-deformd-folder/x.dlib", "--samples", "1"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.error.find("folder '/nonexistent-deformd-folder' does not exist"),
            std::string::npos)
      << run.error;
  EXPECT_EQ(run.err.find("deformations "), std::string::npos) << "nothing was built";
}

const std::string kShipBox = std::string(DEFORMD_SOURCE_DIR) + "/deploy/scenarios/ship-box.yaml";

TEST(CliLibraryTest, PrecomputeScenarioWritesAWorkspaceRoadmapAndPrintsItsSize) {
  setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
  const std::string path = TempPath("ship-box.workspace.roadmap");
  const CommandRun run =
      Deformctl({"precompute", "--scenario", kShipBox, "--out", path, "--nodes", "60"});
  ASSERT_EQ(run.exit_code, 0) << run.error;
  EXPECT_NE(run.out.find("workspace roadmap " + path + " (grown with no map)"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("nodes        "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("file         "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("build        "), std::string::npos) << run.out;
  EXPECT_NE(run.err.find("precompute: round "), std::string::npos) << "progress: " << run.err;
  EXPECT_NE(run.err.find("within 112 MiB"), std::string::npos)
      << "serve's default bound less the validation cache's share: " << run.err;
}

TEST(CliLibraryTest, PrecomputeTakesAnObjectOrAScenario) {
  const CommandRun both = Deformctl(
      {"precompute", "--scenario", kShipBox, "--object", kPlate, "--out", TempPath("both")});
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.error.find("--scenario grows a workspace roadmap; --object and --grow are for a "
                            "library"),
            std::string::npos)
      << both.error;
  const CommandRun neither = Deformctl({"precompute", "--out", TempPath("neither")});
  EXPECT_EQ(neither.exit_code, 1);
  EXPECT_NE(neither.error.find("give --object (a library) or --scenario (a workspace roadmap)"),
            std::string::npos)
      << neither.error;
  const CommandRun no_out = Deformctl({"precompute", "--object", kPlate});
  EXPECT_EQ(no_out.exit_code, 1);
  EXPECT_NE(no_out.error.find("--out is required with --object"), std::string::npos)
      << no_out.error;
}

TEST(CliLibraryTest, PrecomputeRefusesZeroSamples) {
  const CommandRun run = Deformctl(
      {"precompute", "--object", kPlate, "--out", TempPath("zero.dlib"), "--samples", "0"});
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.error.find("--samples: Value 0 not in range 1 to"), std::string::npos) << run.error;
}

TEST(CliLibraryTest, GrowNeedsAnExistingLibrary) {
  const CommandRun run =
      Deformctl({"precompute", "--object", kPlate, "--out", TempPath("none.dlib"), "--grow"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.error.find("--grow needs an existing library at"), std::string::npos) << run.error;
}

TEST(CliLibraryTest, LibraryInfoNamesATruncatedFile) {
  const std::string path = TempPath("cut.dlib");
  ASSERT_EQ(Deformctl({"precompute", "--object", kPlate, "--out", path, "--samples", "1",
                       "--neighbors", "0"})
                .exit_code,
            0);
  const std::string bytes = planner::ReadWholeFile(path);
  planner::WriteFileAtomically(path, bytes.substr(0, bytes.size() - 10));
  const CommandRun run = Deformctl({"library-info", path});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.error.find("is truncated: its body has"), std::string::npos) << run.error;
  ::unlink(path.c_str());
}

}  // namespace
}  // namespace deformd::service
