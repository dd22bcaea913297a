#include "banded_cholesky.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace deformd::planner::internal {

void BandedCholesky::Analyse(std::vector<int> reach, int block) {
  const int n = static_cast<int>(reach.size());
  if (block < 0) {
    throw std::invalid_argument("block must be at least 0 columns, got " + std::to_string(block));
  }
  int bandwidth = 0;
  for (int j = 0; j < n; ++j) {
    const int r = reach[static_cast<std::size_t>(j)];
    const int before = j > 0 ? reach[static_cast<std::size_t>(j - 1)] : 0;
    if (r < j || r >= n || r < before) {
      throw std::invalid_argument("reach[" + std::to_string(j) + "] = " + std::to_string(r) +
                                  " is not an envelope row: it must lie in [" +
                                  std::to_string(std::max(j, before)) + ", " + std::to_string(n) +
                                  ")");
    }
    bandwidth = std::max(bandwidth, r - j);
  }
  n_ = n;
  bandwidth_ = bandwidth;
  reach_ = std::move(reach);
  // A third of the band per block: below that the blocks' kernels are too small to pay, above it
  // the trailing updates cover more of the envelope's zeros (measured on the 32×3×3 lattice). A
  // plate's few coordinates are one dense block.
  if (block > 0) {
    block_ = std::min(block, std::max(n, 1));
  } else {
    block_ = n <= 32 ? std::max(n, 1) : std::clamp((bandwidth + 1) / 3, 12, 64);
  }
  // A panel's entry (r, c) lies at most bandwidth + block - 1 below the diagonal; one spare row
  // keeps the strided views' upper triangles (which no kernel here reads or writes) off every
  // entry that is used.
  stride_ = static_cast<Eigen::Index>(bandwidth_) + block_ + 1;
  storage_.assign(static_cast<std::size_t>(stride_ * n_), 0.0);
  factorised_ = false;
}

void BandedCholesky::ClearEnvelope() {
  factorised_ = false;
  for (int c = 0; c < n_; ++c) {
    double* column = storage_.data() + Slot(c, c);
    std::fill(column, column + (reach_[static_cast<std::size_t>(c)] - c + 1), 0.0);
  }
}

bool BandedCholesky::Factorise() {
  factorised_ = false;
  for (int k = 0; k < n_; k += block_) {
    const int kb = std::min(block_, n_ - k);
    Strided a11 = View(k, k, kb, kb);
    for (int i = 0; i < kb; ++i) {
      if (!(a11(i, i) > 0.0)) return false;
    }
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(a11);
    if (llt.info() != Eigen::Success || !a11.diagonal().allFinite()) return false;
    const int rows = PanelRows(k, kb);
    if (rows <= 0) continue;
    Strided a21 = View(k + kb, k, rows, kb);
    a11.triangularView<Eigen::Lower>().adjoint().solveInPlace<Eigen::OnTheRight>(a21);
    View(k + kb, k + kb, rows, rows).selfadjointView<Eigen::Lower>().rankUpdate(a21, -1.0);
  }
  factorised_ = true;
  return true;
}

void BandedCholesky::SolveInPlace(Eigen::VectorXd* b) const {
  if (n_ == 0) return;
  Eigen::VectorXd& x = *b;
  // L·y = b: a triangular solve per diagonal block, then the panel below it times the block.
  for (int k = 0; k < n_; k += block_) {
    const int kb = std::min(block_, n_ - k);
    View(k, k, kb, kb).triangularView<Eigen::Lower>().solveInPlace(x.segment(k, kb));
    const int rows = PanelRows(k, kb);
    if (rows > 0) x.segment(k + kb, rows).noalias() -= View(k + kb, k, rows, kb) * x.segment(k, kb);
  }
  // Lᵀ·x = y, the same blocks backwards.
  for (int k = ((n_ - 1) / block_) * block_; k >= 0; k -= block_) {
    const int kb = std::min(block_, n_ - k);
    const int rows = PanelRows(k, kb);
    if (rows > 0) {
      x.segment(k, kb).noalias() -= View(k + kb, k, rows, kb).transpose() * x.segment(k + kb, rows);
    }
    View(k, k, kb, kb).triangularView<Eigen::Lower>().adjoint().solveInPlace(x.segment(k, kb));
  }
}

double BandedCholesky::PivotRatio() const {
  double smallest = 0.0, largest = 0.0;
  for (int j = 0; j < n_; ++j) {
    const double d = diagonal(j) * diagonal(j);
    smallest = j == 0 ? d : std::min(smallest, d);
    largest = j == 0 ? d : std::max(largest, d);
  }
  return smallest / largest;
}

}  // namespace deformd::planner::internal
