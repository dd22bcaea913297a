// deformctl solve, run in-process as a user would type it: the figures it prints, its JSON
// fields, and the message and exit code for each kind of bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "deformctl_run.h"
#include "deformd/service/cli.h"

namespace deformd::service {
namespace {

const std::string kObjects = std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/";

CommandRun Solve(std::vector<std::string> words) {
  words.insert(words.begin(), "solve");
  return RunDeformctl(AddSolveCommand, std::move(words));
}

TEST(CliSolveTest, PrintsEnergyStabilityStrainsIterationsAndTime) {
  const CommandRun run =
      Solve({"--object", kObjects + "paper-steel-plate.yaml", "--constraint", "0.45"});
  ASSERT_EQ(run.exit_code, 0) << run.error;
  for (const char* line : {"object      paper-steel-plate (bezier_plate)", "status      converged",
                           "energy      ", "stable      yes", "admissible  yes", "stretch     ",
                           "curvature   ", "iterations  ", "time        "}) {
    EXPECT_NE(run.out.find(line), std::string::npos) << line << " in\n" << run.out;
  }
}

TEST(CliSolveTest, JsonHoldsTheResultAndThePlateParametersAsRead) {
  const CommandRun run = Solve({"--object", kObjects + "paper-steel-plate.yaml", "--constraint",
                                "0.45", "--solver", "newton", "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.error;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["solver"], "newton");
  EXPECT_EQ(j["stable"], true);
  EXPECT_EQ(j["admissible"], true);
  EXPECT_GT(j["energy"].get<double>(), 0.0);
  EXPECT_GT(j["iterations"].get<int>(), 0);
  EXPECT_GE(j["time_s"].get<double>(), 0.0);
  EXPECT_LT(j["max_curvature"].get<double>(), j["curvature_limit"].get<double>());
  EXPECT_LT(j["max_stretch"].get<double>(), j["stretch_limit"].get<double>());
  EXPECT_EQ(j["constraint"], nlohmann::json::array({0.45}));
  const nlohmann::json& object = j["object"];
  EXPECT_EQ(object["name"], "paper-steel-plate");
  EXPECT_EQ(object["model"], "bezier_plate");
  EXPECT_DOUBLE_EQ(object["length"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(object["width"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(object["thickness"].get<double>(), 0.0005);
  EXPECT_DOUBLE_EQ(object["youngs_modulus"].get<double>(), 210.0e9);
  EXPECT_DOUBLE_EQ(object["poisson_ratio"].get<double>(), 0.3);
}

TEST(CliSolveTest, JsonHoldsTheRodParametersForTheCable) {
  const CommandRun run =
      Solve({"--object", kObjects + "cable.yaml", "--constraint", "0.9,0.1,0,0,0,0.5", "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.error;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["object"]["model"], "elastic_rod");
  EXPECT_DOUBLE_EQ(j["object"]["radius"].get<double>(), 0.005);
  EXPECT_EQ(j["object"]["segments"], 50);
  EXPECT_EQ(j["status"], "converged");
}

TEST(CliSolveTest, RefusesAConstraintOutsideTheObjectsRange) {
  const CommandRun run =
      Solve({"--object", kObjects + "paper-steel-plate.yaml", "--constraint", "0.6"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.error, "--constraint: d = 0.6 m is outside the object's range [0.35, 0.5]");
  EXPECT_TRUE(run.out.empty());
}

TEST(CliSolveTest, RefusesAConstraintThatIsNotANumber) {
  const CommandRun run =
      Solve({"--object", kObjects + "paper-steel-plate.yaml", "--constraint", "0.4x"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.error, "--constraint: \"0.4x\" is not a number");
}

TEST(CliSolveTest, RefusesTheWrongNumberOfConstraintValues) {
  const CommandRun run =
      Solve({"--object", kObjects + "paper-spline-plate.yaml", "--constraint", "0.48,0.01"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.error, "--constraint: spline_plate needs 3 values (xi1,xi3,theta), got 2");
}

TEST(CliSolveTest, RefusesAnUnknownSolver) {
  const CommandRun run = Solve({"--object", kObjects + "paper-steel-plate.yaml", "--constraint",
                                "0.45", "--solver", "bfgs"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.error, "--solver must be newton or cg, got \"bfgs\"");
}

TEST(CliSolveTest, RefusesAnObjectFileThatDoesNotExist) {
  const std::string path = kObjects + "no-such-object.yaml";
  const CommandRun run = Solve({"--object", path, "--constraint", "0.45"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.error, path + ": cannot open the object file");
}

TEST(CliSolveTest, RefusesAMissingConstraint) {
  const CommandRun run = Solve({"--object", kObjects + "paper-steel-plate.yaml"});
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.error.find("--constraint is required"), std::string::npos) << run.error;
}

}  // namespace
}  // namespace deformd::service
