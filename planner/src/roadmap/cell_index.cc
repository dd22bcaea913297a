#include "deformd/planner/roadmap/cell_index.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace deformd::planner {
namespace {

constexpr std::int64_t kOffset = 1 << 20;  // 21 bits per axis: ±2^20 cells.

CellKey Pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  auto b = [](std::int64_t i) {
    return static_cast<CellKey>(std::clamp<std::int64_t>(i + kOffset, 0, 2 * kOffset - 1));
  };
  return (b(ix) << 42) | (b(iy) << 21) | b(iz);
}

}  // namespace

CellIndex::CellIndex(double cell_size) : cell_size_(cell_size) {
  if (!(cell_size > 0.0)) throw std::invalid_argument("cell size must be positive");
}

void CellIndex::CellsOfBox(const Box3& box, std::vector<CellKey>* cells) const {
  if (box.isEmpty()) return;
  const Eigen::Vector3d lo = (box.min() / cell_size_).array().floor();
  const Eigen::Vector3d hi = (box.max() / cell_size_).array().floor();
  for (auto ix = static_cast<std::int64_t>(lo.x()); ix <= static_cast<std::int64_t>(hi.x()); ++ix) {
    for (auto iy = static_cast<std::int64_t>(lo.y()); iy <= static_cast<std::int64_t>(hi.y());
         ++iy) {
      for (auto iz = static_cast<std::int64_t>(lo.z()); iz <= static_cast<std::int64_t>(hi.z());
           ++iz) {
        cells->push_back(Pack(ix, iy, iz));
      }
    }
  }
}

void CellIndex::Set(std::uint32_t item, std::vector<CellKey> cells) {
  Clear(item);
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  for (CellKey c : cells) items_[c].push_back(item);
  cells_[item] = std::move(cells);
}

void CellIndex::Clear(std::uint32_t item) {
  if (item >= cells_.size()) cells_.resize(item + 1);
  for (CellKey c : cells_[item]) {
    auto it = items_.find(c);
    if (it == items_.end()) continue;
    auto& list = it->second;
    auto pos = std::find(list.begin(), list.end(), item);
    if (pos != list.end()) {
      *pos = list.back();
      list.pop_back();
    }
    if (list.empty()) items_.erase(it);
  }
  cells_[item].clear();
}

const std::vector<CellKey>& CellIndex::cells_of(std::uint32_t item) const {
  static const std::vector<CellKey> kNone;
  return item < cells_.size() ? cells_[item] : kNone;
}

std::vector<std::uint32_t> CellIndex::ItemsTouching(const std::vector<Box3>& boxes) const {
  std::vector<CellKey> cells;
  for (const Box3& b : boxes) CellsOfBox(b, &cells);
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  std::vector<std::uint32_t> out;
  for (CellKey c : cells) {
    auto it = items_.find(c);
    if (it != items_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

CellCollector::CellCollector(const CellIndex& index, const Box3& domain) : index_(index) {
  if (domain.isEmpty()) return;
  const double c = index.cell_size();
  const Eigen::Array3d lo = (domain.min().array() / c).floor() - 1.0;
  const Eigen::Array3d hi = (domain.max().array() / c).floor() + 1.0;
  const Eigen::Array3d dims = hi - lo + 1.0;
  // A dense grid only while it stays small (16 M cells, 64 MB); beyond, repeats are sorted away.
  if (dims.prod() > static_cast<double>(1u << 24)) return;
  lo_ = lo.cast<int>();
  dims_ = dims.cast<int>();
  stamp_.assign(static_cast<std::size_t>(dims.prod()), 0u);
}

void CellCollector::Add(const Box3& box) {
  if (box.isEmpty()) return;
  const double c = index_.cell_size();
  const Eigen::Array3d lo = (box.min().array() / c).floor();
  const Eigen::Array3d hi = (box.max().array() / c).floor();
  for (auto ix = static_cast<std::int64_t>(lo.x()); ix <= static_cast<std::int64_t>(hi.x()); ++ix) {
    for (auto iy = static_cast<std::int64_t>(lo.y()); iy <= static_cast<std::int64_t>(hi.y());
         ++iy) {
      for (auto iz = static_cast<std::int64_t>(lo.z()); iz <= static_cast<std::int64_t>(hi.z());
           ++iz) {
        const std::int64_t gx = ix - lo_.x(), gy = iy - lo_.y(), gz = iz - lo_.z();
        if (!stamp_.empty() && gx >= 0 && gy >= 0 && gz >= 0 && gx < dims_.x() && gy < dims_.y() &&
            gz < dims_.z()) {
          std::uint32_t& s =
              stamp_[static_cast<std::size_t>((gx * dims_.y() + gy) * dims_.z() + gz)];
          if (s == epoch_) continue;
          s = epoch_;
        }
        keys_.push_back(Pack(ix, iy, iz));
      }
    }
  }
}

void CellCollector::Discard() {
  keys_.clear();
  if (++epoch_ == 0) {  // wrapped: forget every stamp.
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    epoch_ = 1;
  }
}

std::vector<CellKey> CellCollector::Take() {
  std::vector<CellKey> out;
  out.swap(keys_);
  keys_.reserve(out.size());
  Discard();
  return out;
}

}  // namespace deformd::planner
