// Which grid cells hold a module, and which way each module's payloads face: the part of the
// planner's world that the kinematics builds its scenes from (paper section 4: modules are
// boxes, a payload keeps the cell in front of it clear).
//
// Why here: the planner's world state (Python) keeps one of these in step with every move and
// every undo, so a confirmation reads its neighbourhood in C++ instead of the planner
// collecting it and passing it over for each query.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <vector>

namespace kin_core {

/// Direction bits of `CellOccupancy::Module::payloads`: bit w is world direction w, in the
/// face order +x -x +y -y +z -z.
constexpr int kFaceDirections = 6;

class CellOccupancy {
 public:
  struct Module {
    int id = -1;                // the planner's number for the module
    std::uint8_t payloads = 0;  // world directions its payload faces point in (bits)
  };
  using Cell = std::array<int, 3>;

  /// Puts module `id` in `cell` (replacing what was there).
  void occupy(const Eigen::Vector3i& cell, int id, unsigned payloads);
  /// Empties `cell` (nothing happens if it is empty).
  void vacate(const Eigen::Vector3i& cell);
  /// The module in `cell`, or nullptr.
  const Module* at(const Eigen::Vector3i& cell) const;
  std::size_t size() const { return cells_.size(); }

  /// Every occupied cell with lo <= cell <= hi on each axis, in cell order (x, then y, then
  /// z); the cost grows with the box, not with the whole client.
  std::vector<std::pair<Cell, Module>> in_box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;

 private:
  std::map<Cell, Module> cells_;  // ordered: scenes come out in the same order every time
};

}  // namespace kin_core
