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
  void CellsOfBox(const Box3& box, std::vector<CellKey>* cells) const;

  // Replaces the cells recorded for `item` by `cells` (sorted and deduplicated here).
  void Set(std::uint32_t item, std::vector<CellKey> cells);
  // Forgets every cell of `item`.
  void Clear(std::uint32_t item);
  const std::vector<CellKey>& cells_of(std::uint32_t item) const;

  // Every item with a cell that overlaps one of `boxes`, sorted, each once.
  std::vector<std::uint32_t> ItemsTouching(const std::vector<Box3>& boxes) const;

  std::size_t num_cells() const { return items_.size(); }

 private:
  double cell_size_;
  std::unordered_map<CellKey, std::vector<std::uint32_t>> items_;
  std::vector<std::vector<CellKey>> cells_;  // per item.
};

}  // namespace deformd::planner
