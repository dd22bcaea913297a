// SIGKILL at many points of a roadmap save, a map update and a library build, each followed by a
// restart that must load a consistent state: the roadmap with the map it was checked in, never a
// roadmap beside another map. The decisive map is the U-hole with its hole sealed: no path exists
// there, so a restart that answers SOLVED in it planned from checks made in another map.
//
// The process to kill is a fork() of this one, made while it holds no lock and runs no thread,
// so a kill costs no start-up: the child saves (or updates, or builds) and ends.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/planner/library/checksum.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/planners.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "scenario_messages.h"
#include "service_config_text.h"

namespace deformd::service {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kScenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml";

struct Fixture {
  Fixture() {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    scenario = LoadScenario(kScenario);
    library_path = ObtainLibrary(scenario, std::nullopt).path;
    dir = fs::path(::testing::TempDir()) / "crash_safety_test";
    fs::remove_all(dir);
    fs::create_directories(dir);
    roadmap = (dir / "plate.roadmap").string();
    config = ParseServiceConfig(testing::PlateConfigText(library_path, roadmap),
                                DEFORMD_SOURCE_DIR "/deploy/config");
  }

  octomap_msgs::msg::Octomap Map(bool sealed) const {
    perception::Scene wall;
    if (sealed) {  // the dividing wall without its U-hole
      perception::BoxObstacle box;
      box.size = Eigen::Vector3d(0.70, 0.02, 0.2);
      box.X_WB.translation() = Eigen::Vector3d(0.0, 0.0, 0.1);
      wall.boxes.push_back(box);
    }
    // Free space marked around the workspace, as a sensor marks what it sees.
    return testing::ScenarioMapMessage(scenario, wall);
  }

  ValidatedPlanRequest Request(double deadline_s) const {
    return testing::ScenarioRequest(config.objects[0], scenario, deadline_s);
  }

  static PlanContext Now() { return {"client-1", Clock::now()}; }

  // Grows the roadmap in the map with (`sealed`) or without the wall's U-hole by a plan that finds
  // no path in 0.3 s or one, and saves it. @return false when the map was refused.
  bool SaveGrownRoadmap(bool sealed, std::ostream& log) const {
    Planners p(config, log);
    if (!p.UpdateMap(Map(sealed)).accepted) return false;
    p.Plan(Request(0.3), Now());
    p.SaveRoadmaps(log);
    return true;
  }

  std::vector<std::string> Temporaries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().filename().string().find(".tmp-") != std::string::npos) {
        out.push_back(e.path().string());
      }
    }
    return out;
  }

  Scenario scenario;
  std::string library_path;
  fs::path dir;
  std::string roadmap;
  ServiceConfig config;
};

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Runs `work` in a child and kills it with SIGKILL `delay` after it writes its start mark (a byte
// on a pipe, written just before the work); returns whether the kill came before the end.
template <typename Work>
bool KillDuring(Work&& work, std::chrono::microseconds delay) {
  int ready[2];
  if (pipe(ready) != 0) throw std::runtime_error("pipe failed");
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    close(ready[0]);
    const char mark = 1;
    if (write(ready[1], &mark, 1) != 1) _exit(3);
    work();
    _exit(0);
  }
  close(ready[1]);
  char mark = 0;
  const bool started = read(ready[0], &mark, 1) == 1;
  close(ready[0]);
  if (started) std::this_thread::sleep_for(delay);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  return WIFSIGNALED(status);
}

// How long `work` takes in a child, in microseconds (the kills are spread over it).
template <typename Work>
double ChildMicroseconds(Work&& work) {
  const auto t0 = Clock::now();
  const pid_t child = fork();
  if (child == 0) {
    work();
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Kills `work` `kills` times, at points spread evenly over `stretch` times the `work_us` it takes:
// before each run `restore()` puts back the files it starts from, after each kill `restart(when)`
// starts again from what is on disk (`when`: "<delay> us"). @return how many kills came before
// the work's end.
template <typename Restore, typename Work, typename Restart>
int KillAtSpreadPoints(int kills, double work_us, double stretch, Restore&& restore, Work&& work,
                       Restart&& restart) {
  int killed = 0;
  for (int i = 0; i < kills; ++i) {
    restore();
    const auto delay = std::chrono::microseconds(static_cast<long>(work_us * stretch * i / kills));
    killed += KillDuring(work, delay);
    restart(std::to_string(delay.count()) + " us");
  }
  return killed;
}

// The restart: loads what is on disk, takes in the sealed map, and plans across it. Never
// SOLVED: no path crosses the sealed wall. Returns the start's log.
std::string ExpectConsistentRestart(const Fixture& f, const std::string& what) {
  std::ostringstream log;
  Planners again(f.config, log);
  EXPECT_TRUE(f.Temporaries().empty()) << what << ": temporary files stay after the start";
  EXPECT_EQ(log.str().find("not loaded"), std::string::npos) << what << ": " << log.str();
  EXPECT_TRUE(again.UpdateMap(f.Map(true)).accepted) << what;
  const PlanOutcome out = again.Plan(f.Request(0.15), Fixture::Now());
  EXPECT_NE(out.status, deformd::srv::SOLVED)
      << what
      << ": planned across the sealed wall from checks of another map; start log: " << log.str();
  return log.str();
}

// Saves of a roadmap checked in the open U-hole over the file of one checked in the sealed one.
TEST(CrashSafety, ASaveKilledAtFiftyPointsLeavesOneConsistentRoadmapAndMap) {
  Fixture f;
  std::ostringstream log;
  ASSERT_TRUE(f.SaveGrownRoadmap(true, log));  // grows, finds no path
  const std::string sealed_file = ReadAll(f.roadmap);
  ASSERT_FALSE(sealed_file.empty()) << log.str();
  Planners open(f.config, log);
  ASSERT_TRUE(open.UpdateMap(f.Map(false)).accepted);
  ASSERT_EQ(open.Plan(f.Request(20.0), Fixture::Now()).status, deformd::srv::SOLVED);
  std::ostringstream quiet;
  auto save = [&] { open.SaveRoadmaps(quiet); };
  const double save_us = ChildMicroseconds(save);
  std::cout << "a save takes " << save_us << " us\n";
  constexpr int kKills = 50;
  int old_file = 0, new_file = 0;
  const int killed = KillAtSpreadPoints(
      kKills, save_us, 1.2, [&] { WriteAll(f.roadmap, sealed_file); }, save,
      [&](const std::string& when) {
        (ReadAll(f.roadmap) == sealed_file ? old_file : new_file) += 1;
        ExpectConsistentRestart(f, "save killed after " + when);
      });
  std::cout << killed << " of " << kKills << " saves killed; " << old_file
            << " left the previous file, " << new_file << " the new one\n";
}

// A map update (and the save that follows it) killed at 25 points spread over its run: the file on
// disk is untouched or whole.
TEST(CrashSafety, AMapUpdateKilledAtTwentyFivePointsLeavesTheSavedStateConsistent) {
  Fixture f;
  std::ostringstream log;
  ASSERT_TRUE(f.SaveGrownRoadmap(true, log));
  const std::string sealed_file = ReadAll(f.roadmap);
  Planners p(f.config, log);  // loaded from the sealed file, repaired by the first map below
  const octomap_msgs::msg::Octomap open_map = f.Map(false);
  std::ostringstream quiet;
  auto update = [&] {
    p.UpdateMap(open_map);
    p.Plan(f.Request(20.0), Fixture::Now());
    p.SaveRoadmaps(quiet);
  };
  const double update_us = ChildMicroseconds(update);
  std::cout << "a map update, plan and save take " << update_us << " us\n";
  KillAtSpreadPoints(
      25, update_us, 1.1, [&] { WriteAll(f.roadmap, sealed_file); }, update,
      [&](const std::string& when) {
        ExpectConsistentRestart(f, "map update killed after " + when);
      });
}

// A library build and its save killed at 25 points spread over its run: at the next start no
// temporary file stays and the library file is absent or whole.
TEST(CrashSafety, ALibraryBuildKilledAtTwentyFivePointsKeepsNothingPartial) {
  Fixture f;
  const std::string path = (f.dir / "built.dlib").string();
  const auto model = planner::MakeModel(f.scenario.object);
  planner::LibraryBuildOptions options = f.scenario.library;
  options.samples = 12;
  options.jobs = 1;
  auto build = [&] { planner::BuildLibrary(model, options).Save(path); };
  const double build_us = ChildMicroseconds(build);
  const std::size_t whole = planner::DeformationLibrary::Load(path, model).num_deformations();
  std::cout << "a library build and save take " << build_us << " us\n";
  KillAtSpreadPoints(
      25, build_us, 1.1, [&] { fs::remove(path); }, build,
      [&](const std::string& when) {
        planner::RemoveTemporaryFiles(path);  // what a start does for each library and roadmap
        EXPECT_TRUE(f.Temporaries().empty()) << "build killed after " << when;
        if (fs::exists(path)) {
          EXPECT_EQ(planner::DeformationLibrary::Load(path, model).num_deformations(), whole)
              << "build killed after " << when;
        }
      });
}

// Temporary files of a save killed before its rename go at the next start, whatever their age.
TEST(CrashSafety, TemporaryFilesOfAKilledSaveAreRemovedAtTheNextStart) {
  Fixture f;
  std::ostringstream log;
  ASSERT_TRUE(f.SaveGrownRoadmap(false, log));
  const std::string left = (f.dir / ".plate.roadmap.tmp-AbC123").string();
  WriteAll(left, "half a roadmap");
  std::ostringstream again_log;
  Planners again(f.config, again_log);
  EXPECT_FALSE(fs::exists(left));
  EXPECT_NE(again_log.str().find("removed 1 temporary file(s) of " + f.roadmap), std::string::npos)
      << again_log.str();
}

// A roadmap file whose map does not match the hash saved with it (the body's checksum made to
// match, as a writer that mixed two saves would) is not loaded: the roadmap starts anew.
TEST(CrashSafety, ARoadmapWhoseMapDoesNotMatchItsHashIsNotLoaded) {
  Fixture f;
  std::ostringstream log;
  ASSERT_TRUE(f.SaveGrownRoadmap(false, log));
  std::string bytes = ReadAll(f.roadmap);
  ASSERT_GT(bytes.size(), 64u);
  bytes[bytes.size() - 3] = static_cast<char>(bytes[bytes.size() - 3] ^ 0x10);  // in the map
  const std::uint64_t checksum = planner::HashBytes(std::string_view(bytes).substr(28));
  for (int i = 0; i < 8; ++i) bytes[20 + i] = static_cast<char>(checksum >> (8 * i));
  WriteAll(f.roadmap, bytes);
  std::ostringstream again_log;
  Planners again(f.config, again_log);
  EXPECT_NE(again_log.str().find("not loaded, starting a new one"), std::string::npos)
      << again_log.str();
  EXPECT_NE(again_log.str().find("its map does not match the map's hash"), std::string::npos)
      << again_log.str();
  ASSERT_TRUE(again.UpdateMap(f.Map(true)).accepted);
  EXPECT_EQ(again.object_figures().at(0).roadmap_nodes, 0u);
}

}  // namespace
}  // namespace deformd::service
