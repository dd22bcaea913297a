// Cholesky factorisation L·Lᵀ of a symmetric positive definite matrix whose nonzeros lie in an
// envelope about the diagonal (a lattice's or a plate's Hessian on its free coordinates), by
// dense blocks of columns, with the factor stored compactly. Planner-internal: the equilibrium
// solver's Newton steps and stability test (Definition 3).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace deformd::planner::internal {

// The lower triangle of an n×n matrix whose column j has its nonzeros in rows j..reach[j] (the
// envelope; reach non-decreasing, so every fill of the factorisation stays inside it), factorised
// in place as L·Lᵀ. Blocks of block_size() columns: a dense Cholesky of the diagonal block, a
// triangular solve for the panel below it down to the envelope's last row, a rank update of the
// trailing block the panel reaches. Storage is column by column from the diagonal down, each
// column as long as the widest panel (bandwidth + block + 1), so every block the factorisation
// touches is a dense strided view (LAPACK's band storage trick, dpbtrf), and memory is
// n·(bandwidth + block + 1) doubles, not n². Not thread-safe; one instance per solver.
class BandedCholesky {
 public:
  // Takes the envelope and sets every stored value to zero. `block` columns per block, 0 to
  // choose from the band (a third of it, 12 to 64 columns; a matrix of at most 32 rows is one
  // block). @throws std::invalid_argument when reach is not an envelope of its size (reach[j] in
  // [j, n), non-decreasing) or block is negative.
  void Analyse(std::vector<int> reach, int block = 0);

  int rows() const { return n_; }
  // Largest reach[j] - j: the half band width.
  int bandwidth() const { return bandwidth_; }
  int block_size() const { return block_; }
  const std::vector<int>& reach() const { return reach_; }

  // Where the entry (r, c) of the lower triangle lives in data(). @pre c <= r <= reach()[c].
  Eigen::Index Slot(int r, int c) const { return static_cast<Eigen::Index>(c) * stride_ + (r - c); }
  double* data() { return storage_.data(); }

  // Zeroes the envelope: then write the matrix's lower triangle through Slot() and Factorise().
  void ClearEnvelope();

  // Factorises in place. Returns false when the matrix is not positive definite (a pivot not
  // positive or not finite); the stored values are then neither the matrix nor its factor.
  bool Factorise();
  // The last Factorise() succeeded and nothing was written since (ClearEnvelope resets it).
  bool factorised() const { return factorised_; }

  // b := (L·Lᵀ)⁻¹ b, by the factorisation's blocks (forward L·y = b, then backward Lᵀ·x = y).
  // @pre factorised() and b->size() == rows().
  void SolveInPlace(Eigen::VectorXd* b) const;

  // L's diagonal entry j. @pre factorised().
  double diagonal(int j) const { return storage_[static_cast<std::size_t>(Slot(j, j))]; }
  // Smallest over largest squared diagonal entry of L (the pivots of L·D·Lᵀ). @pre factorised().
  double PivotRatio() const;

 private:
  using Strided = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  using ConstStrided = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  // The rows×cols block whose top-left entry is (r, c); every entry of it that a kernel reads or
  // writes must lie in the stored columns (r + rows - 1 - c < stride_).
  Strided View(int r, int c, int rows, int cols) {
    return Strided(storage_.data() + Slot(r, c), rows, cols, Eigen::OuterStride<>(stride_ - 1));
  }
  ConstStrided View(int r, int c, int rows, int cols) const {
    return ConstStrided(storage_.data() + Slot(r, c), rows, cols,
                        Eigen::OuterStride<>(stride_ - 1));
  }
  // Rows of the panel below block [k, k + kb): down to the envelope's last row of its last column.
  int PanelRows(int k, int kb) const {
    return reach_[static_cast<std::size_t>(k + kb - 1)] - (k + kb) + 1;
  }

  int n_ = 0;
  int bandwidth_ = 0;
  int block_ = 1;
  Eigen::Index stride_ = 1;  // stored entries per column.
  std::vector<int> reach_;
  std::vector<double> storage_;
  bool factorised_ = false;
};

}  // namespace deformd::planner::internal
