// Which grid cells hold a module, and which way each module's payloads face: the part of the
// planner's world that the kinematics builds its scenes from (paper section 4: modules are
// boxes, a payload keeps the cell in front of it clear).
//
// Why here: the planner's world state (Python) keeps one of these in step with every move and
// every undo, so a confirmation reads its neighbourhood in C++ instead of the planner
// collecting it and passing it over for each query.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "kin_core/servicer_pose.hpp"

namespace kin_core {

class CellOccupancy {
 public:
  /// Cells are kept within this many cells of the origin on each axis, so that a box around
  /// any of them (a reach, a body) stays far from integer overflow.
  static constexpr int kMaxCoordinate = 1 << 28;

  struct Module {
    int id = -1;                // the planner's number for the module (0 or more)
    std::uint8_t payloads = 0;  // bit w: a payload faces world direction w (face order, kFaces bits)
  };
  using Cell = std::array<int, 3>;
  /// One module where it stands, for `occupy_all`.
  struct Placement {
    Eigen::Vector3i cell{0, 0, 0};
    int id = -1;
    int payloads = 0;
  };

  /// Puts module `id` in `cell` (replacing what was there); throws InputError on a cell
  /// beyond kMaxCoordinate, a negative id or payload bits beyond kFaces, changing nothing.
  void occupy(const Eigen::Vector3i& cell, int id, int payloads);
  /// `occupy` for each placement, all or none: every one is checked first, and an InputError
  /// names the first bad one (`placements[i]: ...`).
  void occupy_all(const std::vector<Placement>& placements);
  /// The checks of `occupy`, without changing anything.
  static void check(const Eigen::Vector3i& cell, int id, int payloads);
  /// Throws InputError naming `what` if `cell` lies beyond kMaxCoordinate on some axis
  /// (also for the cells a query is about, such as a base cell).
  static void check_cell(const Eigen::Vector3i& cell, const char* what);
  /// Empties `cell` (nothing happens if it is empty).
  void vacate(const Eigen::Vector3i& cell);
  /// The module in `cell`, or nullptr (valid until the next change).
  const Module* at(const Eigen::Vector3i& cell) const;
  std::size_t size() const { return size_; }

  /// Every occupied cell with lo <= cell <= hi on each axis, in cell order (x, then y, then
  /// z); the cost grows with the box, not with the whole client.
  std::vector<std::pair<Cell, Module>> in_box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;
  /// `visit(cell, module)` for each entry of `in_box(lo, hi)`, in the same order, without
  /// the list (a confirmation's scene is read from a box a thousand times per plan).
  template <typename Visit>
  void for_each_in_box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, Visit&& visit) const;

  /// What `in_box(lo, hi)` holds, as bytes: per occupied cell (in cell order) its offset from
  /// `origin` (three int32), its payload bits and whether its module is `marked` (one byte
  /// each). Two boxes have equal signatures exactly when the same offsets hold modules with
  /// the same payloads and the same one marked: a key for answers that depend on nothing
  /// else (the planner's no-pose memo), worked out here because a box can hold hundreds of
  /// modules.
  std::string box_signature(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, const Eigen::Vector3i& origin,
                            int marked) const;

 private:
  // One column per (x, y) that holds a module: its modules in z order, the columns in (x, y)
  // order. A box query searches once per x of the box and then walks the columns of that
  // row; a map of single cells cost a search per (x, y) and a pointer chase per cell (on a
  // 1000-module client, the largest part of making a confirmation's scene).
  using Column = std::vector<std::pair<int, Module>>;  // (z, module), z ascending
  void put(const Eigen::Vector3i& cell, const Module& module);
  // The first entry of `column` at or above height z.
  template <typename C>
  static auto first_at_or_above(C& column, int z) {
    return std::lower_bound(column.begin(), column.end(), z, [](const auto& e, int v) { return e.first < v; });
  }

  std::map<std::array<int, 2>, Column> columns_;
  std::size_t size_ = 0;
};

template <typename Visit>
void CellOccupancy::for_each_in_box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, Visit&& visit) const {
  // Only occupied cells can be found: clamp the box to where they may be (no overflow below).
  const Eigen::Vector3i a = lo.cwiseMax(-kMaxCoordinate);
  const Eigen::Vector3i b = hi.cwiseMin(kMaxCoordinate);
  if ((a.array() > b.array()).any()) return;
  // One search per x row of the box; rows without a column in the box are jumped over.
  for (int x = a.x(); x <= b.x();) {
    auto col = columns_.lower_bound({x, a.y()});
    if (col == columns_.end()) return;
    if (col->first[0] != x) {  // nothing at x from a.y on: go to the next column's row
      if (col->first[0] > b.x()) return;
      x = col->first[0];
      continue;
    }
    for (; col != columns_.end() && col->first[0] == x && col->first[1] <= b.y(); ++col) {
      const Column& c = col->second;
      for (auto it = first_at_or_above(c, a.z()); it != c.end() && it->first <= b.z(); ++it) {
        visit(Cell{x, col->first[1], it->first}, it->second);
      }
    }
    ++x;
  }
}

}  // namespace kin_core
