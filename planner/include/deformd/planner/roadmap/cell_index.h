// A spatial hash of workspace cells that remembers which roadmap items (nodes, edges) sweep
// through each cell, so a changed region maps to exactly the items to re-check (DESIGN.md §5).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

using CellKey = std::uint64_t;

class CellIndex {
 public:
  // @throws std::invalid_argument when cell_size <= 0.
  explicit CellIndex(double cell_size);

  double cell_size() const { return cell_size_; }

  // Appends to *cells the keys of every cell that overlaps `box` (in W). Not deduplicated.
  // @pre the box spans few cells: its keys are made one by one (see ItemsTouching for any box).
  void CellsOfBox(const Box3& box, std::vector<CellKey>* cells) const;

  // Replaces the cells recorded for `item` by `cells` (sorted and deduplicated here).
  void Set(std::uint32_t item, std::vector<CellKey> cells);
  // Forgets every cell of `item`.
  void Clear(std::uint32_t item);
  // Gives item i's cells to item_to[i], and forgets those of items that map to kNoItem or lie
  // beyond item_to. @pre the targets are distinct.
  static constexpr std::uint32_t kNoItem = 0xffffffffu;
  void Renumber(const std::vector<std::uint32_t>& item_to);
  const std::vector<CellKey>& cells_of(std::uint32_t item) const;

  // Every item with a cell that overlaps one of `boxes`, sorted, each once. The work is bounded by
  // the index's own extent, never by a box's size: a box is clipped to the cells ever recorded,
  // and one spanning more cells than the index holds is answered by a scan of the index.
  std::vector<std::uint32_t> ItemsTouching(const std::vector<Box3>& boxes) const;

  std::size_t num_cells() const;  // cells that hold at least one item. O(entries).
  // Bytes the index holds (per-cell lists and per-item cells, allocator overhead estimated).
  // O(cells + items).
  std::size_t MemoryBytes() const;

 private:
  friend class CellCollector;
  void Compact();  // drops the stale entries of cleared items.

  double cell_size_;
  // Per cell, the items recorded there; may also hold stale entries of items cleared or set to
  // other cells since (Clear is O(1): no list is searched), which readers skip.
  std::unordered_map<CellKey, std::vector<std::uint32_t>> items_;
  std::vector<std::vector<CellKey>> cells_;  // per item, sorted: the truth.
  std::size_t entries_ = 0;                  // in items_, stale ones included.
  std::size_t live_ = 0;                     // sum of cells_[i].size().
  // Bounds of every cell ever recorded, in cell coordinates (empty while lo > hi).
  Eigen::Array3i lo_ = Eigen::Array3i::Constant(1), hi_ = Eigen::Array3i::Constant(0);
};

// Gathers the cells of many boxes (every configuration along one motion) without duplicates, with
// a stamp per cell of a dense grid over `domain` instead of sorting the repeats away: consecutive
// configurations of a motion touch nearly the same cells. Cells outside the grid are kept too (then
// CellIndex::Set removes their repeats). Reusable: Take() starts the next collection.
class CellCollector {
 public:
  // @pre the index outlives the collector.
  CellCollector(const CellIndex& index, const Box3& domain);

  void Add(const Box3& box);  // in W.
  bool empty() const { return keys_.empty(); }
  // The distinct cells added since the last Take (unsorted), and a fresh start.
  std::vector<CellKey> Take();
  void Discard();

 private:
  const CellIndex& index_;
  Eigen::Array3i lo_ = Eigen::Array3i::Zero(), dims_ = Eigen::Array3i::Zero();
  std::vector<std::uint32_t> stamp_;
  std::uint32_t epoch_ = 1;
  std::vector<CellKey> keys_;
};

}  // namespace deformd::planner
