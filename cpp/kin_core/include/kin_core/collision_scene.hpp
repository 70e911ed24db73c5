// The collision scene (FCL): obstacle boxes in the client frame (modules on the grid, payload
// keep-out boxes, anything else) against the arm's link capsules placed by forward kinematics
// and the servicer body box.
#pragma once

#include <Eigen/Geometry>
#include <fcl/fcl.h>
#include <map>
#include <memory>
#include <vector>

#include "kin_core/arm_model.hpp"

namespace kin_core {

/// Every tag at or above zero names one thing in the scene (a module); -1 tags nothing.
constexpr int kNoTag = -1;
/// Boxes are shrunk by this much (metres) on every side: modules that touch a neighbour, the
/// servicer body or the arm do not collide; only overlap does. It also keeps contact on a
/// face from flipping with rounding (a turned frame's sin(pi) is 1e-16, not 0).
constexpr double kContactTolerance = 1e-3;

class CollisionScene {
 public:
  explicit CollisionScene(std::shared_ptr<const ArmModel> arm);
  CollisionScene(const CollisionScene&) = delete;
  CollisionScene& operator=(const CollisionScene&) = delete;

  /// Adds an axis-aligned box (client frame, metres; shrunk by kContactTolerance on every
  /// side) and returns its id. `tag` groups boxes
  /// that belong to one module (its cube and its payload keep-out boxes).
  int add_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, int tag);
  /// Moves the box `id` so that its centre is `center`.
  void move_box(int id, const Eigen::Vector3d& center);
  /// Moves and retags several boxes at once: one rebalance of FCL's tree for all of them
  /// (moving them one by one rebalances it after each).
  struct BoxMove {
    int id;
    Eigen::Vector3d center;
    int tag;
  };
  void move_boxes(const std::vector<BoxMove>& moves);
  /// Removes the box `id`.
  void remove_box(int id);
  /// Number of boxes in the scene.
  std::size_t size() const { return boxes_.size(); }

  /// True when no link capsule of the arm at `q`, mounted at `base` (client frame), overlaps a
  /// box, and no capsule past the first overlaps the servicer body. The tool capsule may touch
  /// boxes tagged `ignore_tag` (the grasped module, whose face the gripper touches); every
  /// other link must stay clear of them.
  bool is_collision_free(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                         int ignore_tag = kNoTag) const;
  /// Smallest distance (metres) from a link capsule to a box (the tool's to boxes tagged
  /// `ignore_tag` not counted); 0 when they touch or overlap, +inf in an empty scene.
  double distance(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                  int ignore_tag = kNoTag) const;
  /// True when the servicer body mounted at `base` overlaps a box.
  bool body_collides(const Eigen::Isometry3d& base) const;

  /// A box as it is checked (client frame, already shrunk), with its tag.
  struct Bounds {
    Eigen::AlignedBox3d box;
    int tag;
  };
  /// Every box as it is checked, in id order: for tests of its own that FCL would do slower.
  std::vector<Bounds> bounds() const;

  const ArmModel& arm() const { return *arm_; }

 private:
  struct Box {
    std::unique_ptr<fcl::CollisionObjectd> object;
    int tag;
    Eigen::Vector3d half;  // shrunk half size
  };
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> link_objects(const Eigen::Isometry3d& base,
                                                                   const Eigen::VectorXd& q) const;
  Box& box(int id);

  std::shared_ptr<const ArmModel> arm_;
  std::vector<std::shared_ptr<fcl::Capsuled>> link_geometries_;  // one per link capsule, fixed
  std::shared_ptr<fcl::Boxd> body_geometry_;
  std::map<int, Box> boxes_;
  int next_id_ = 0;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager_;
};

}  // namespace kin_core
