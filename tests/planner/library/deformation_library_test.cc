#include "deformd/planner/library/deformation_library.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "deformd/planner/library/branch_guess.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::planner {
namespace {

// The §5.1 steel plate with fewer shape samples (the mechanics are the paper's: 10 control points).
ObjectSpec SmallPlate() {
  ObjectSpec spec = PaperSteelPlate();
  spec.samples_along = 17;
  spec.samples_across = 2;
  return spec;
}

LibraryBuildOptions SmallOptions(int jobs) {
  LibraryBuildOptions o;
  o.samples = 12;
  o.neighbors = 4;
  o.jobs = jobs;
  o.seed = 3;
  o.max_step_displacement = 0.01;
  return o;
}

// Height of the profile's middle sample: > 0 bent up, < 0 bent down.
double MiddleHeight(const Deformation& d) {
  const auto& s = d.shape.samples;
  double z = 0.0, best = 1e9;
  const double mid_x = d.m[0] / 2;
  for (const auto& p : s) {
    if (std::abs(p.x() - mid_x) < best) {
      best = std::abs(p.x() - mid_x);
      z = p.z();
    }
  }
  return z;
}

std::string TempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/deformd-library-test-" + std::to_string(::getpid()) +
         "-" + name;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

class DeformationLibraryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = MakeModel(SmallPlate());
    library_ = std::make_unique<DeformationLibrary>(BuildLibrary(model_, SmallOptions(1)));
  }
  static void TearDownTestSuite() {
    library_.reset();
    model_.reset();
  }
  static std::shared_ptr<const ElasticModel> model_;
  static std::unique_ptr<DeformationLibrary> library_;
};
std::shared_ptr<const ElasticModel> DeformationLibraryTest::model_;
std::unique_ptr<DeformationLibrary> DeformationLibraryTest::library_;

TEST_F(DeformationLibraryTest, SameSeedSameFileWhateverTheJobs) {
  const DeformationLibrary two = BuildLibrary(model_, SmallOptions(2));
  ASSERT_GT(library_->num_deformations(), 0u);
  ASSERT_GT(library_->num_edges(), 0u);
  EXPECT_EQ(two.num_deformations(), library_->num_deformations());
  EXPECT_EQ(two.num_edges(), library_->num_edges());
  EXPECT_TRUE(two.Serialize() == library_->Serialize()) << "files differ between 1 and 2 jobs";
}

TEST_F(DeformationLibraryTest, OtherSeedOtherSamples) {
  LibraryBuildOptions o = SmallOptions(1);
  o.seed = 4;
  o.samples = 2;
  o.neighbors = 0;
  const DeformationLibrary other = BuildLibrary(model_, o);
  ASSERT_GT(other.num_deformations(), 0u);
  EXPECT_NE(other.deformations()[0].m[0], library_->deformations()[0].m[0]);
}

TEST_F(DeformationLibraryTest, KeepsBothBuckledShapesAtOneDistance) {
  int pairs = 0;
  const auto& ds = library_->deformations();
  for (std::size_t i = 0; i + 1 < ds.size(); ++i) {
    if (ds[i].sample != ds[i + 1].sample) continue;
    ASSERT_EQ(ds[i].m, ds[i + 1].m);
    EXPECT_GT(MiddleHeight(ds[i]), 0.0) << "branch 0 bends up";
    EXPECT_LT(MiddleHeight(ds[i + 1]), 0.0) << "branch 1 bends down";
    EXPECT_GT(DeformationDistance(ds[i].shape, ds[i + 1].shape), 0.01);
    ++pairs;
  }
  EXPECT_EQ(pairs, static_cast<int>(ds.size() / 2)) << "every sample is kept on both branches";
  EXPECT_GE(pairs, 10);
}

TEST_F(DeformationLibraryTest, NeverJoinsTheTwoBranchesDirectly) {
  const auto& ds = library_->deformations();
  for (const DeformationEdge& e : library_->edges()) {
    EXPECT_GT(MiddleHeight(ds[e.a]) * MiddleHeight(ds[e.b]), 0.0)
        << "edge " << e.a << "-" << e.b << " joins a plate bent up to one bent down";
  }
  // Asked directly, the walk between the two shapes of one sample is refused as a branch jump.
  EquilibriumSolver solver(*model_, library_->build_options().solver);
  int checked = 0;
  for (std::size_t i = 0; i + 1 < ds.size() && checked < 3; ++i) {
    if (ds[i].sample != ds[i + 1].sample) continue;
    const EdgeCheck check = library_->ConnectDeformations(ds[i].id, ds[i + 1].id, solver);
    EXPECT_FALSE(check.made);
    EXPECT_EQ(check.reason, EdgeRefusal::kBranchJump);
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST_F(DeformationLibraryTest, JoinsTwoShapesASmallStepApartOnOneBranch) {
  // The two bent-up deformations with the closest d.
  const auto& ds = library_->deformations();
  DeformationId a = 0, b = 0;
  double best = 1e9;
  for (const Deformation& p : ds) {
    for (const Deformation& q : ds) {
      if (p.id < q.id && p.branch == 0 && q.branch == 0 && std::abs(p.m[0] - q.m[0]) < best) {
        best = std::abs(p.m[0] - q.m[0]);
        a = p.id;
        b = q.id;
      }
    }
  }
  ASSERT_LT(best, 0.02);
  EquilibriumSolver solver(*model_, library_->build_options().solver);
  const EdgeCheck check = library_->ConnectDeformations(a, b, solver);
  ASSERT_TRUE(check.made) << EdgeRefusalName(check.reason);
  EXPECT_GE(check.edge.steps, 1);
  EXPECT_LE(check.edge.max_step_displacement, library_->build_options().max_step_displacement);
  // And the library itself holds that edge.
  bool found = false;
  for (const DeformationEdge& e : library_->edges()) found |= (e.a == a && e.b == b);
  EXPECT_TRUE(found);
}

TEST_F(DeformationLibraryTest, EdgeStatesReproduceTheWalkInBothDirections) {
  ASSERT_GT(library_->num_edges(), 0u);
  EquilibriumSolver solver(*model_, library_->build_options().solver);
  const DeformationEdge& e = library_->edges()[0];
  std::vector<Eigen::VectorXd> forward, again, backward;
  ASSERT_TRUE(library_->EdgeStates(0, e.a, solver, &forward));
  ASSERT_TRUE(library_->EdgeStates(0, e.a, solver, &again));
  ASSERT_TRUE(library_->EdgeStates(0, e.b, solver, &backward));
  ASSERT_EQ(forward.size(), static_cast<std::size_t>(e.steps) + 1);
  EXPECT_EQ(forward.front(), library_->deformations()[e.a].x);
  EXPECT_EQ(forward.back(), library_->deformations()[e.b].x);
  for (std::size_t i = 0; i < forward.size(); ++i) {
    EXPECT_EQ(forward[i], again[i]) << "state " << i << " is not reproduced bit for bit";
    EXPECT_EQ(forward[i], backward[backward.size() - 1 - i]);
  }
  for (std::size_t i = 0; i + 1 < forward.size(); ++i) {
    EXPECT_LE(
        DeformationDistance(model_->ComputeShape(forward[i]), model_->ComputeShape(forward[i + 1])),
        e.max_step_displacement + 1e-12);
  }
  EXPECT_THROW(library_->EdgeStates(0, 9999, solver, &forward), std::invalid_argument);
}

TEST_F(DeformationLibraryTest, StoresEveryEdgesWalkAndHandsItOutWithoutSolving) {
  ASSERT_GT(library_->num_edges(), 0u);
  // A version 1 file has no states: its edges are walked again, which must give the stored ones.
  const DeformationLibrary old =
      DeformationLibrary::Parse(library_->Serialize(1), "old.dlib", model_);
  EquilibriumSolver solver(*model_, library_->build_options().solver);
  for (std::size_t e = 0; e < library_->num_edges(); ++e) {
    const DeformationEdge& edge = library_->edges()[e];
    ASSERT_EQ(edge.states.size() + 1, static_cast<std::size_t>(edge.steps)) << "edge " << e;
    EXPECT_TRUE(old.edges()[e].states.empty()) << "edge " << e;
    std::vector<Eigen::VectorXd> stored, walked;
    ASSERT_TRUE(library_->EdgeStates(static_cast<std::uint32_t>(e), edge.b, solver, &stored));
    ASSERT_TRUE(old.EdgeStates(static_cast<std::uint32_t>(e), edge.b, solver, &walked));
    ASSERT_EQ(stored.size(), walked.size()) << "edge " << e;
    for (std::size_t i = 0; i < stored.size(); ++i) {
      EXPECT_EQ(stored[i], walked[i]) << "edge " << e << " state " << i;
    }
  }
  // The states survive a save and load; the old library writes its file without them.
  const DeformationLibrary loaded =
      DeformationLibrary::Parse(library_->Serialize(), "new.dlib", model_);
  for (std::size_t e = 0; e < library_->num_edges(); ++e) {
    EXPECT_EQ(loaded.edges()[e].states, library_->edges()[e].states) << "edge " << e;
  }
  EXPECT_EQ(old.Serialize(1), library_->Serialize(1));
  EXPECT_LT(old.Serialize().size(), library_->Serialize().size());
  EXPECT_NE(ErrorOf([&] { library_->Serialize(3); }).find("not 3"), std::string::npos);
}

// `lean` keeps no edge states: each of its edges, walked on demand from its end a (or b), must
// give exactly the states `full` stored for the same edge.
void ExpectWalksOnDemandEqualStored(const DeformationLibrary& lean, const DeformationLibrary& full,
                                    bool from_a) {
  ASSERT_EQ(lean.num_edges(), full.num_edges());
  EquilibriumSolver solver(lean.model(), lean.build_options().solver);
  for (std::size_t e = 0; e < lean.num_edges(); ++e) {
    EXPECT_TRUE(lean.edges()[e].states.empty()) << "edge " << e;
    std::vector<Eigen::VectorXd> walked, stored;
    const DeformationId from = from_a ? lean.edges()[e].a : lean.edges()[e].b;
    ASSERT_TRUE(lean.EdgeStates(static_cast<std::uint32_t>(e), from, solver, &walked));
    ASSERT_TRUE(full.EdgeStates(static_cast<std::uint32_t>(e), from, solver, &stored));
    EXPECT_EQ(walked, stored) << "edge " << e;
  }
}

TEST_F(DeformationLibraryTest, BuildsWithoutEdgeStatesWhenAskedAndWalksThemOnDemand) {
  LibraryBuildOptions o = SmallOptions(1);
  o.keep_edge_states = false;
  const DeformationLibrary lean = BuildLibrary(model_, o);
  ExpectWalksOnDemandEqualStored(lean, *library_, /*from_a=*/true);
  EXPECT_LT(lean.Serialize().size(), library_->Serialize().size());
}

TEST_F(DeformationLibraryTest, DropEdgeStatesForgetsTheStoredWalksButNotTheEdges) {
  DeformationLibrary copy = *library_;
  std::size_t expected = 0;
  for (const DeformationEdge& e : copy.edges()) {
    for (const Eigen::VectorXd& x : e.states) expected += sizeof(double) * x.size();
  }
  ASSERT_GT(expected, 0u);
  EXPECT_EQ(copy.edge_state_bytes(), expected);
  copy.DropEdgeStates();
  EXPECT_EQ(copy.edge_state_bytes(), 0u);
  ExpectWalksOnDemandEqualStored(copy, *library_, /*from_a=*/false);
}

TEST_F(DeformationLibraryTest, LoadsAVersion1FileWithoutEdgeStates) {
  const std::string path = TempPath("v1.dlib");
  WriteFileAtomically(path, library_->Serialize(1));
  const LibraryFileInfo info = ReadLibraryInfo(path);
  EXPECT_EQ(info.format_version, 1u);
  EXPECT_EQ(info.num_edges, library_->num_edges());
  const DeformationLibrary loaded = DeformationLibrary::Load(path, model_);
  EXPECT_EQ(loaded.num_deformations(), library_->num_deformations());
  for (const DeformationEdge& e : loaded.edges()) EXPECT_TRUE(e.states.empty());
  ::unlink(path.c_str());
}

TEST_F(DeformationLibraryTest, EveryLoadedDeformationIsStableAndAdmissibleWhenResolved) {
  const std::string path = TempPath("resolve.dlib");
  library_->Save(path);
  const DeformationLibrary loaded = DeformationLibrary::Load(path, model_);
  ::unlink(path.c_str());
  ASSERT_EQ(loaded.num_deformations(), library_->num_deformations());
  EquilibriumSolver solver(*model_, loaded.build_options().solver);
  for (const Deformation& d : loaded.deformations()) {
    const EquilibriumResult r = solver.Solve(d.m, d.x);
    EXPECT_TRUE(r.converged()) << d.id;
    EXPECT_TRUE(r.stable) << d.id;
    EXPECT_TRUE(r.admissible()) << d.id;
    EXPECT_LT(DeformationDistance(model_->ComputeShape(r.x), d.shape), 1e-6) << d.id;
    EXPECT_TRUE(d.strains.admissible()) << d.id;
  }
  EXPECT_EQ(loaded.Serialize(), library_->Serialize()) << "a loaded library writes the same file";
}

// The bad-file table: each damage is refused with its own message.
// Files written by an earlier deformd (at commit 431b813: SmallPlate(), 4 samples, 2 neighbours,
// seed 3, max step 0.01 m, by Serialize() and Serialize(1)) load, and the library they hold writes
// the same bytes back: the format, its framing and checksums are unchanged.
TEST_F(DeformationLibraryTest, LoadsFilesWrittenBeforeAndWritesThemBackByteForByte) {
  const std::string folder = DEFORMD_SOURCE_DIR "/tests/planner/library/data/";
  for (const std::uint32_t version : {2u, 1u}) {
    const std::string path = folder + "small_plate_v" + std::to_string(version) + ".dlib";
    const std::string before = ReadWholeFile(path);
    const DeformationLibrary loaded = DeformationLibrary::Load(path, model_);
    EXPECT_EQ(loaded.num_deformations(), 8u) << path;
    EXPECT_EQ(loaded.num_edges(), 10u) << path;
    EXPECT_EQ(loaded.build_options().seed, 3u) << path;
    EXPECT_TRUE(loaded.Serialize(version) == before) << path << " is written back otherwise";
  }
}

TEST_F(DeformationLibraryTest, RefusesEachKindOfBadFileWithItsOwnMessage) {
  const std::string good = library_->Serialize();
  const std::string path = TempPath("bad.dlib");
  struct Case {
    const char* what;
    std::string bytes;
    std::shared_ptr<const ElasticModel> model;
    const char* message;
  };
  std::string flipped = good;
  flipped[good.size() - 100] = static_cast<char>(flipped[good.size() - 100] ^ 0x10);
  std::string other_version = good;
  other_version[8] = 3;  // the version follows the 8-byte mark, little-endian.
  // The parameter text follows the mark, the version, the model type and the text's length.
  std::string header_flipped = good;
  const std::size_t text_start = 8 + 4 + 8 + std::string(model_->type()).size() + 8;
  header_flipped[text_start] = static_cast<char>(header_flipped[text_start] ^ 0x10);
  ObjectSpec thicker = SmallPlate();
  thicker.thickness *= 2;
  const std::vector<Case> cases = {
      {"part of the mark", "DEFOR", model_, "is truncated: it has only 5 bytes, not even a header"},
      {"flipped byte in the header", header_flipped, model_,
       "has a corrupt header (its checksum does not match)"},
      {"bytes after the body", good + "xy", model_,
       "is corrupt: 2 unexpected bytes after its body"},
      {"cut short", good.substr(0, good.size() / 2), model_, "is truncated: its body has"},
      {"cut inside the header", good.substr(0, 20), model_,
       "is truncated: it ends inside its header"},
      {"flipped byte in the body", flipped, model_, "has a corrupt body: checksum"},
      {"another object", good, MakeModel(thicker),
       "was built for another object's parameters: parameter hash"},
      {"another format version", other_version, model_,
       "has format version 3; this deformd reads versions 1 to 2"},
      {"not a library", "hello, world", model_, "is not a deformd deformation library"},
  };
  for (const Case& c : cases) {
    WriteFileAtomically(path, c.bytes);
    const std::string error = ErrorOf([&] { DeformationLibrary::Load(path, c.model); });
    EXPECT_NE(error.find(c.message), std::string::npos) << c.what << ": " << error;
    EXPECT_NE(error.find(path), std::string::npos) << c.what << " names the file: " << error;
  }
  // The other object's message says which parameter differs.
  WriteFileAtomically(path, good);
  EXPECT_NE(ErrorOf([&] {
              DeformationLibrary::Load(path, MakeModel(thicker));
            }).find("first difference: library has 'thickness="),
            std::string::npos);
  ::unlink(path.c_str());
}

TEST_F(DeformationLibraryTest, InterruptedWriteLeavesThePreviousFileLoadable) {
  const std::string path = TempPath("interrupted.dlib");
  LibraryBuildOptions o = SmallOptions(1);
  o.samples = 2;
  o.neighbors = 2;
  const DeformationLibrary small = BuildLibrary(model_, o);
  small.Save(path);
  library_->Save(path, WriteFault::kStopBeforeRename);  // dies before the rename.
  const DeformationLibrary loaded = DeformationLibrary::Load(path, model_);
  EXPECT_EQ(loaded.Serialize(), small.Serialize());
  ::unlink(path.c_str());
}

TEST_F(DeformationLibraryTest, GrowsAndRewritesSafelyKeepingIdsAndEdges) {
  const std::string path = TempPath("grow.dlib");
  LibraryBuildOptions o = SmallOptions(2);
  o.samples = 4;
  o.neighbors = 3;
  DeformationLibrary grown = BuildLibrary(model_, o);
  grown.Save(path);
  DeformationLibrary loaded = DeformationLibrary::Load(path, model_);
  const std::size_t before = loaded.num_deformations(), edges_before = loaded.num_edges();
  const std::vector<DeformationEdge> old_edges = loaded.edges();
  const LibraryBuildSummary added = loaded.Grow(o);
  EXPECT_EQ(added.samples, 4u);
  EXPECT_GT(loaded.num_deformations(), before);
  EXPECT_GE(loaded.num_edges(), edges_before);
  for (std::size_t i = 0; i < before; ++i) {
    EXPECT_EQ(loaded.deformations()[i].x, grown.deformations()[i].x) << "deformation " << i;
  }
  for (std::size_t e = 0; e < old_edges.size(); ++e) {
    EXPECT_EQ(loaded.edges()[e].a, old_edges[e].a);
    EXPECT_EQ(loaded.edges()[e].b, old_edges[e].b);
  }
  for (std::size_t i = before; i < loaded.num_deformations(); ++i) {
    EXPECT_GE(loaded.deformations()[i].sample, 4u) << "the sequence continued where it stopped";
    EXPECT_LT(loaded.deformations()[i].sample, 8u);
    EXPECT_EQ(loaded.deformations()[i].id, i);
  }
  loaded.Save(path);
  const DeformationLibrary reread = DeformationLibrary::Load(path, model_);
  EXPECT_EQ(reread.num_deformations(), loaded.num_deformations());
  EXPECT_EQ(reread.summary().samples, 8u);
  const LibraryFileInfo info = ReadLibraryInfo(path);
  EXPECT_EQ(info.num_deformations, loaded.num_deformations());
  EXPECT_EQ(info.summary.samples, 8u);
  EXPECT_EQ(info.model_type, "bezier_plate");
  ::unlink(path.c_str());
  // Growing with another seed would break the sequence.
  LibraryBuildOptions other = o;
  other.seed = 99;
  EXPECT_NE(ErrorOf([&] { loaded.Grow(other); }).find("growing a library needs the seed"),
            std::string::npos);
}

TEST_F(DeformationLibraryTest, NearestByConstraintFindsTheClosestSample) {
  const Deformation& d = library_->deformations()[3];
  EXPECT_EQ(library_->deformations()[library_->NearestByConstraint(d.m)].m, d.m);
  EXPECT_THROW(library_->NearestByConstraint(Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

TEST(BranchGuessTest, PlateGuessesAreMirrorImagesWithTheSameConstraint) {
  const auto model = MakeModel(SmallPlate());
  ASSERT_EQ(NumBranches(*model), 2);
  Eigen::VectorXd m(1);
  m << 0.4;
  const Eigen::VectorXd up = BranchGuess(*model, m, 0), down = BranchGuess(*model, m, 1);
  EXPECT_EQ(up, model->InitialGuess(m));
  const Shape su = model->ComputeShape(up), sd = model->ComputeShape(down);
  for (std::size_t i = 0; i < su.samples.size(); ++i) {
    EXPECT_NEAR(su.samples[i].z(), -sd.samples[i].z(), 1e-12);
  }
  EXPECT_THROW(BranchGuess(*model, m, 2), std::invalid_argument);
}

}  // namespace
}  // namespace deformd::planner
