// The envelope Cholesky of the equilibrium solver against Eigen's dense LLT: factor and solve on
// random symmetric positive definite band and envelope matrices, every band width from diagonal to
// full, several block sizes, one row; and refusal of matrices that are not positive definite.
#include "mechanics/banded_cholesky.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace deformd::planner::internal {
namespace {

// A random symmetric matrix whose column j has its nonzeros in rows j..reach[j] (below the
// diagonal), made positive definite by a dominant diagonal.
Eigen::MatrixXd RandomEnvelopeMatrix(const std::vector<int>& reach, std::mt19937* rng) {
  const int n = static_cast<int>(reach.size());
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int c = 0; c < n; ++c) {
    for (int r = c + 1; r <= reach[static_cast<std::size_t>(c)]; ++r) {
      a(r, c) = a(c, r) = value(*rng);
    }
  }
  for (int i = 0; i < n; ++i) a(i, i) = a.row(i).cwiseAbs().sum() + 0.5 + std::abs(value(*rng));
  return a;
}

std::vector<int> BandReach(int n, int bandwidth) {
  std::vector<int> reach(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) reach[static_cast<std::size_t>(j)] = std::min(n - 1, j + bandwidth);
  return reach;
}

// Writes the lower triangle of `a` within the envelope into `chol`.
void Fill(const Eigen::MatrixXd& a, BandedCholesky* chol) {
  chol->ClearEnvelope();
  for (int c = 0; c < chol->rows(); ++c) {
    for (int r = c; r <= chol->reach()[static_cast<std::size_t>(c)]; ++r) {
      chol->data()[chol->Slot(r, c)] = a(r, c);
    }
  }
}

// Factors `a` both ways and compares L (inside the envelope; the dense L is zero outside it) and
// the solution of a random right-hand side.
void ExpectMatchesDenseLlt(const Eigen::MatrixXd& a, const std::vector<int>& reach, int block,
                           std::mt19937* rng) {
  const int n = static_cast<int>(reach.size());
  SCOPED_TRACE("n " + std::to_string(n) + ", block " + std::to_string(block));
  BandedCholesky chol;
  chol.Analyse(reach, block);
  Fill(a, &chol);
  ASSERT_TRUE(chol.Factorise());
  EXPECT_TRUE(chol.factorised());
  const Eigen::LLT<Eigen::MatrixXd> dense(a);
  ASSERT_EQ(dense.info(), Eigen::Success);
  const Eigen::MatrixXd L = dense.matrixL();
  const double scale = L.cwiseAbs().maxCoeff();
  for (int c = 0; c < n; ++c) {
    for (int r = c; r < n; ++r) {
      if (r <= reach[static_cast<std::size_t>(c)]) {
        EXPECT_NEAR(chol.data()[chol.Slot(r, c)], L(r, c), 1e-12 * scale)
            << "L(" << r << ", " << c << ")";
      } else {
        EXPECT_NEAR(L(r, c), 0.0, 1e-12 * scale)
            << "fill outside the envelope at (" << r << ", " << c << ")";
      }
    }
    EXPECT_EQ(chol.diagonal(c), chol.data()[chol.Slot(c, c)]);
  }
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = normal(*rng);
  Eigen::VectorXd x = b;
  chol.SolveInPlace(&x);
  const Eigen::VectorXd expected = dense.solve(b);
  EXPECT_LE((x - expected).lpNorm<Eigen::Infinity>(),
            1e-11 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()));
  EXPECT_LE((a * x - b).lpNorm<Eigen::Infinity>(),
            1e-11 * std::max(1.0, b.lpNorm<Eigen::Infinity>()));
  const Eigen::VectorXd d = L.diagonal().array().square();
  EXPECT_NEAR(chol.PivotRatio(), d.minCoeff() / d.maxCoeff(), 1e-12);
}

TEST(BandedCholesky, MatchesDenseLltOnRandomBandMatricesOfEveryWidth) {
  std::mt19937 rng(7);
  for (int n : {2, 5, 17, 40, 90}) {
    for (int bandwidth = 0; bandwidth < n; bandwidth += std::max(1, n / 6)) {
      SCOPED_TRACE("band width " + std::to_string(bandwidth));
      const std::vector<int> reach = BandReach(n, bandwidth);
      const Eigen::MatrixXd a = RandomEnvelopeMatrix(reach, &rng);
      for (int block : {0, 1, 3, 12, n}) ExpectMatchesDenseLlt(a, reach, block, &rng);
    }
    const std::vector<int> full = BandReach(n, n - 1);
    ExpectMatchesDenseLlt(RandomEnvelopeMatrix(full, &rng), full, 0, &rng);
  }
}

TEST(BandedCholesky, MatchesDenseLltOnAVariableEnvelope) {
  // A profile whose width changes from column to column, as a lattice's does slice by slice.
  std::mt19937 rng(11);
  for (int n : {33, 120, 300}) {
    std::vector<int> reach(static_cast<std::size_t>(n));
    std::uniform_int_distribution<int> width(0, 30);
    for (int j = 0; j < n; ++j) {
      const int before = j > 0 ? reach[static_cast<std::size_t>(j - 1)] : 0;
      reach[static_cast<std::size_t>(j)] = std::min(n - 1, std::max(before, j + width(rng)));
    }
    const Eigen::MatrixXd a = RandomEnvelopeMatrix(reach, &rng);
    for (int block : {0, 1, 7, 16, 64}) ExpectMatchesDenseLlt(a, reach, block, &rng);
  }
}

TEST(BandedCholesky, ChoosesAThirdOfTheBandPerBlockAndOneBlockForSmallMatrices) {
  BandedCholesky chol;
  chol.Analyse(BandReach(810, 38));
  EXPECT_EQ(chol.bandwidth(), 38);
  EXPECT_EQ(chol.block_size(), 13);
  chol.Analyse(BandReach(20, 3));
  EXPECT_EQ(chol.block_size(), 20);
  chol.Analyse(BandReach(500, 4));
  EXPECT_EQ(chol.block_size(), 12);
  chol.Analyse(BandReach(500, 400));
  EXPECT_EQ(chol.block_size(), 64);
}

TEST(BandedCholesky, FactorsAndSolvesOneRow) {
  BandedCholesky chol;
  chol.Analyse({0});
  EXPECT_EQ(chol.rows(), 1);
  EXPECT_EQ(chol.block_size(), 1);
  chol.ClearEnvelope();
  chol.data()[chol.Slot(0, 0)] = 4.0;
  ASSERT_TRUE(chol.Factorise());
  EXPECT_EQ(chol.diagonal(0), 2.0);
  EXPECT_EQ(chol.PivotRatio(), 1.0);
  Eigen::VectorXd b = Eigen::VectorXd::Constant(1, 2.0);
  chol.SolveInPlace(&b);
  EXPECT_EQ(b[0], 0.5);
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    chol.ClearEnvelope();
    chol.data()[chol.Slot(0, 0)] = bad;
    EXPECT_FALSE(chol.Factorise()) << bad;
    EXPECT_FALSE(chol.factorised());
  }
}

TEST(BandedCholesky, RefusesAMatrixThatIsNotPositiveDefinite) {
  std::mt19937 rng(3);
  for (int block : {0, 1, 5, 40}) {
    for (int where : {0, 17, 39}) {
      SCOPED_TRACE("block " + std::to_string(block) + ", indefinite at " + std::to_string(where));
      const std::vector<int> reach = BandReach(40, 6);
      Eigen::MatrixXd a = RandomEnvelopeMatrix(reach, &rng);
      // A negative diagonal entry: e_whereᵀ·A·e_where < 0.
      a(where, where) = -0.1;
      BandedCholesky chol;
      chol.Analyse(reach, block);
      Fill(a, &chol);
      EXPECT_FALSE(chol.Factorise());
      EXPECT_FALSE(chol.factorised());
      // Every diagonal entry positive, yet indefinite: [[1, 2], [2, 1]] in the middle of I.
      a = Eigen::MatrixXd::Identity(40, 40);
      a(where == 39 ? 38 : where + 1, where == 39 ? 39 : where) = 2.0;
      a(where == 39 ? 39 : where, where == 39 ? 38 : where + 1) = 2.0;
      Fill(a, &chol);
      EXPECT_FALSE(chol.Factorise());
      // A singular one: a zero row and column.
      a = RandomEnvelopeMatrix(reach, &rng);
      a.row(where).setZero();
      a.col(where).setZero();
      Fill(a, &chol);
      EXPECT_FALSE(chol.Factorise());
    }
  }
}

TEST(BandedCholesky, RefactorsAfterARefusal) {
  std::mt19937 rng(5);
  const std::vector<int> reach = BandReach(60, 9);
  const Eigen::MatrixXd good = RandomEnvelopeMatrix(reach, &rng);
  Eigen::MatrixXd bad = good;
  bad(30, 30) = -1.0;
  BandedCholesky chol;
  chol.Analyse(reach);
  Fill(bad, &chol);
  ASSERT_FALSE(chol.Factorise());
  ExpectMatchesDenseLlt(good, reach, 0, &rng);
  Fill(good, &chol);
  ASSERT_TRUE(chol.Factorise());
  const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(good).matrixL();
  EXPECT_NEAR(chol.diagonal(59), L(59, 59), 1e-12 * L.cwiseAbs().maxCoeff());
}

TEST(BandedCholesky, RejectsAReachThatIsNotAnEnvelope) {
  BandedCholesky chol;
  auto message = [&chol](std::vector<int> reach, int block) {
    try {
      chol.Analyse(std::move(reach), block);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message({1, 0, 2}, 0), "reach[1] = 0 is not an envelope row: it must lie in [1, 3)");
  EXPECT_EQ(message({2, 1, 2}, 0), "reach[1] = 1 is not an envelope row: it must lie in [2, 3)");
  EXPECT_EQ(message({0, 3, 2}, 0), "reach[1] = 3 is not an envelope row: it must lie in [1, 3)");
  EXPECT_EQ(message({0, 1}, -1), "block must be at least 0 columns, got -1");
  EXPECT_EQ(message({}, 0), "accepted");
  EXPECT_EQ(chol.rows(), 0);
}

}  // namespace
}  // namespace deformd::planner::internal
