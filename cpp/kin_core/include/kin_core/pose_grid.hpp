// A grid of servicer pose sets: per base cell, a 64-bit set of pose kinds (bit k = 8 o + n).
// Intersecting the pose sets of several coming actions is a bitwise AND, O(n) in cells.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "kin_core/workspace_model.hpp"

namespace kin_core {

class PoseGrid {
 public:
  /// An empty grid over the base cells lo..hi (inclusive, each axis).
  PoseGrid(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi);
  /// The grid just covering the poses that reach `target`, filled with them.
  static PoseGrid reaching(const WorkspaceModel& model, const FaceTarget& target);

  const Eigen::Vector3i& lo() const { return lo_; }
  const Eigen::Vector3i& hi() const { return hi_; }
  long cells() const { return static_cast<long>(bits_.size()); }
  bool contains(const Eigen::Vector3i& cell) const;
  /// The pose set of `cell` (0 outside the grid).
  std::uint64_t bits(const Eigen::Vector3i& cell) const;
  void set(const Eigen::Vector3i& cell, int kind);
  /// Adds every pose (inside the grid) that reaches `target`.
  void add_reaching(const WorkspaceModel& model, const FaceTarget& target);
  /// Keeps only the poses also in `other` (cells outside `other` become empty).
  void intersect(const PoseGrid& other);
  /// Number of poses in the grid.
  long count() const;
  /// Every pose in the grid, in cell order (x fastest) then kind.
  std::vector<ServicerPose> poses() const;
  /// The pose sets, one word per cell, x fastest (the Python binding's writable view).
  std::vector<std::uint64_t>& words() { return bits_; }

 private:
  long index(const Eigen::Vector3i& cell) const;

  Eigen::Vector3i lo_;
  Eigen::Vector3i hi_;
  Eigen::Vector3i dims_;
  std::vector<std::uint64_t> bits_;
};

}  // namespace kin_core
