#include "deformd/planner/roadmap/cell_index.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

constexpr std::int64_t kOffset = 1 << 20;  // 21 bits per axis: ±2^20 cells.

CellKey Pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  auto b = [](std::int64_t i) {
    return static_cast<CellKey>(std::clamp<std::int64_t>(i + kOffset, 0, 2 * kOffset - 1));
  };
  return (b(ix) << 42) | (b(iy) << 21) | b(iz);
}

Eigen::Array3i Unpack(CellKey key) {
  constexpr CellKey kMask = (CellKey{1} << 21) - 1;
  return Eigen::Array3i(static_cast<int>(static_cast<std::int64_t>((key >> 42) & kMask) - kOffset),
                        static_cast<int>(static_cast<std::int64_t>((key >> 21) & kMask) - kOffset),
                        static_cast<int>(static_cast<std::int64_t>(key & kMask) - kOffset));
}

// The cell coordinates a box spans, clamped to the key range (NaN-safe: an empty range then).
bool CellRange(const Box3& box, double cell_size, Eigen::Array3i* lo, Eigen::Array3i* hi) {
  if (box.isEmpty()) return false;
  const Eigen::Array3d a = (box.min().array() / cell_size).floor();
  const Eigen::Array3d b = (box.max().array() / cell_size).floor();
  constexpr double kLo = -static_cast<double>(kOffset), kHi = static_cast<double>(kOffset - 1);
  for (int i = 0; i < 3; ++i) {
    if (std::isnan(a[i]) || std::isnan(b[i])) return false;
    (*lo)[i] = static_cast<int>(std::clamp(a[i], kLo, kHi));
    (*hi)[i] = static_cast<int>(std::clamp(b[i], kLo, kHi));
  }
  return ((*lo) <= (*hi)).all();
}

}  // namespace

CellIndex::CellIndex(double cell_size) : cell_size_(cell_size) {
  DEFORMD_REQUIRE(cell_size > 0.0, "cell size must be positive");
}

void CellIndex::CellsOfBox(const Box3& box, std::vector<CellKey>* cells) const {
  Eigen::Array3i lo, hi;
  if (!CellRange(box, cell_size_, &lo, &hi)) return;
  for (std::int64_t ix = lo.x(); ix <= hi.x(); ++ix) {
    for (std::int64_t iy = lo.y(); iy <= hi.y(); ++iy) {
      for (std::int64_t iz = lo.z(); iz <= hi.z(); ++iz) cells->push_back(Pack(ix, iy, iz));
    }
  }
}

void CellIndex::Set(std::uint32_t item, std::vector<CellKey> cells) {
  Clear(item);
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  for (CellKey c : cells) {
    items_[c].push_back(item);
    const Eigen::Array3i p = Unpack(c);
    if ((lo_ > hi_).any()) {
      lo_ = hi_ = p;
    } else {
      lo_ = lo_.min(p);
      hi_ = hi_.max(p);
    }
  }
  entries_ += cells.size();
  live_ += cells.size();
  cells_[item] = std::move(cells);
}

// Lazily: the item's entries stay in the cells' lists (ItemsTouching skips them) until stale
// entries outnumber live ones, then every list is rebuilt from the items' cells.
void CellIndex::Clear(std::uint32_t item) {
  if (item >= cells_.size()) cells_.resize(item + 1);
  live_ -= cells_[item].size();
  cells_[item].clear();
  if (entries_ - live_ > std::max<std::size_t>(live_, 1u << 16)) Compact();
}

void CellIndex::Renumber(const std::vector<std::uint32_t>& item_to) {
  std::vector<std::vector<CellKey>> cells;
  live_ = 0;
  for (std::uint32_t item = 0; item < cells_.size() && item < item_to.size(); ++item) {
    const std::uint32_t to = item_to[item];
    if (to == kNoItem || cells_[item].empty()) continue;
    if (to >= cells.size()) cells.resize(to + 1);
    live_ += cells_[item].size();
    cells[to] = std::move(cells_[item]);
  }
  cells_ = std::move(cells);
  Compact();
}

void CellIndex::Compact() {
  items_.clear();
  for (std::uint32_t item = 0; item < cells_.size(); ++item) {
    for (CellKey c : cells_[item]) items_[c].push_back(item);
  }
  entries_ = live_;
}

std::size_t CellIndex::num_cells() const {
  std::size_t n = 0;
  for (const auto& entry : items_) {
    const CellKey c = entry.first;
    const auto& list = entry.second;
    n += std::any_of(list.begin(), list.end(), [&](std::uint32_t item) {
      return std::binary_search(cells_[item].begin(), cells_[item].end(), c);
    });
  }
  return n;
}

std::size_t CellIndex::MemoryBytes() const {
  // A hash node holds the key, the list and the next pointer; each heap block costs ~16 bytes.
  constexpr std::size_t kBlock = 16;
  std::size_t bytes = items_.bucket_count() * sizeof(void*);
  for (const auto& [c, list] : items_) {
    (void)c;
    bytes += sizeof(std::pair<const CellKey, std::vector<std::uint32_t>>) + sizeof(void*) + kBlock;
    bytes += list.capacity() * sizeof(std::uint32_t) + (list.capacity() > 0 ? kBlock : 0);
  }
  bytes += cells_.capacity() * sizeof(std::vector<CellKey>);
  for (const auto& cells : cells_) {
    bytes += cells.capacity() * sizeof(CellKey) + (cells.capacity() > 0 ? kBlock : 0);
  }
  return bytes;
}

const std::vector<CellKey>& CellIndex::cells_of(std::uint32_t item) const {
  static const std::vector<CellKey> kNone;
  return item < cells_.size() ? cells_[item] : kNone;
}

std::vector<std::uint32_t> CellIndex::ItemsTouching(const std::vector<Box3>& boxes) const {
  std::vector<CellKey> cells;
  if ((lo_ > hi_).any()) return {};
  // Boxes spanning more cells than the index holds: each recorded cell is tested against them.
  std::vector<std::pair<Eigen::Array3i, Eigen::Array3i>> large, small;
  Eigen::Array3i small_lo = hi_, small_hi = lo_;  // bounds of the small ranges.
  for (const Box3& b : boxes) {
    Eigen::Array3i lo, hi;
    if (!CellRange(b, cell_size_, &lo, &hi)) continue;
    lo = lo.max(lo_);
    hi = hi.min(hi_);
    if ((lo > hi).any()) continue;
    const double span = (hi - lo + 1).cast<double>().prod();
    if (span > static_cast<double>(items_.size())) {
      large.emplace_back(lo, hi);
      continue;
    }
    small.emplace_back(lo, hi);
    small_lo = small_lo.min(lo);
    small_hi = small_hi.max(hi);
  }
  // Many small boxes overlap (a change dilated voxel by voxel): their cells are listed once, by
  // a bit per cell over their bounds while that stays small, else sorted below.
  const Eigen::Array3i small_dims = (small_hi - small_lo + 1).max(0);
  const bool dense = !small.empty() && small_dims.cast<double>().prod() <= double{1 << 22};
  std::vector<std::uint64_t> seen;
  if (dense) seen.assign((static_cast<std::size_t>(small_dims.prod()) + 63) / 64, 0u);
  for (const auto& [lo, hi] : small) {
    for (std::int64_t ix = lo.x(); ix <= hi.x(); ++ix) {
      for (std::int64_t iy = lo.y(); iy <= hi.y(); ++iy) {
        for (std::int64_t iz = lo.z(); iz <= hi.z(); ++iz) {
          if (dense) {
            const std::size_t n = static_cast<std::size_t>(
                ((ix - small_lo.x()) * small_dims.y() + (iy - small_lo.y())) * small_dims.z() +
                (iz - small_lo.z()));
            if ((seen[n >> 6] >> (n & 63)) & 1u) continue;
            seen[n >> 6] |= std::uint64_t{1} << (n & 63);
          }
          cells.push_back(Pack(ix, iy, iz));
        }
      }
    }
  }
  if (!large.empty()) {
    for (const auto& [c, list] : items_) {
      const Eigen::Array3i p = Unpack(c);
      for (const auto& [lo, hi] : large) {
        if ((p >= lo).all() && (p <= hi).all()) {
          cells.push_back(c);
          break;
        }
      }
    }
  }
  if (!dense || !large.empty()) {
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  }
  std::vector<std::uint32_t> out;
  for (CellKey c : cells) {
    auto it = items_.find(c);
    if (it == items_.end()) continue;
    for (std::uint32_t item : it->second) {
      // A stale entry: the item was cleared or set to other cells since.
      if (std::binary_search(cells_[item].begin(), cells_[item].end(), c)) out.push_back(item);
    }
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
