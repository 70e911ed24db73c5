// The collision scene (FCL): obstacle boxes in the client frame (modules on the grid, payload
// keep-out boxes, anything else) against the arm's link capsules placed by forward kinematics
// and the servicer body box.
#pragma once

#include <Eigen/Geometry>
#include <fcl/fcl.h>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "kin_core/arm_model.hpp"

namespace kin_core {

/// Every tag at or above zero names one thing in the scene (a module); -1 tags nothing.
constexpr int kNoTag = -1;
/// Boxes are shrunk by this much (metres) on every side: modules that touch a neighbour, the
/// servicer body or the arm do not collide; only overlap does. It also keeps contact on a
/// face from flipping with rounding (a turned frame's sin(pi) is 1e-16, not 0).
constexpr double kContactTolerance = 1e-3;

/// The size at which a box of size `size` is checked: kContactTolerance less on every side
/// (never below the tolerance itself). Scene boxes and a grasped module alike.
inline Eigen::Vector3d shrunk_box_size(const Eigen::Vector3d& size) {
  return (size.array() - 2 * kContactTolerance).max(kContactTolerance).matrix();
}

/// A module held by the gripper: a box fixed to the gripper (tool tip) frame. Like the
/// scene's boxes it is shrunk by kContactTolerance on every side, so it may lie flush
/// against its neighbours (where it is taken from, where it is put) without colliding.
struct GraspedModule {
  Eigen::Isometry3d pose_in_tool = Eigen::Isometry3d::Identity();  ///< box centre and axes, gripper frame
  Eigen::Vector3d size{0, 0, 0};  ///< metres
  int tag = kNoTag;               ///< the module it is, for reports

  /// The module whose box (client frame: axis-aligned, centre `center`, size `size`) the
  /// gripper of the arm at `q` mounted at `base` holds: its pose in the gripper frame stays
  /// what it is at that configuration for as long as the module is held.
  static GraspedModule held_at(const ArmModel& arm, const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                               const Eigen::Vector3d& center, const Eigen::Vector3d& size, int tag);
  /// Throws InputError unless the size is positive and the pose finite and rigid.
  void check() const;
};

/// What the arm holds and touches during a motion: the contact rules of a path.
struct MotionContacts {
  /// The module in the gripper, if any. It is checked against every box, the servicer body
  /// and every link but the tool, which holds it (and whose tip lies inside it).
  std::optional<GraspedModule> grasped;
  /// Tags of the modules whose face the tool touches at an end of the motion (the module
  /// picked, the module just released). The tool's tip may enter their boxes, no deeper
  /// than the tool's radius: against them the tool counts as its capsule shortened by its
  /// radius at the tip, whose end is the gripper point itself. Every other link keeps clear.
  std::vector<int> touched;
};

/// What collided with what in one configuration.
struct Collision {
  static constexpr int kGraspedPart = -1;  ///< `part` of the grasped module
  enum class Obstacle { kBox, kServicerBody, kLink };
  int part = 0;       ///< index into ArmModel::capsules, or kGraspedPart
  Obstacle obstacle = Obstacle::kBox;
  int box_id = -1;    ///< kBox: the box (the lowest id of those the part overlaps)
  int tag = kNoTag;   ///< kBox: that box's tag (the module)
  int link = -1;      ///< kLink: the capsule the grasped module overlaps
  int grasped_tag = kNoTag;  ///< kGraspedPart: the grasped module's tag
};

/// The arm's FCL objects (its link capsules, the tool's stub, a grasped module, the servicer
/// body) for CollisionScene::first_collision, made once and moved to each configuration
/// (setTransform, then computeAABB): a path check allocates no FCL object per sample. Its
/// geometry is its own, so probes on different threads share nothing; one probe is for one
/// thread at a time.
class ArmCollisionProbe {
 public:
  /// Throws InputError on a bad grasped module.
  ArmCollisionProbe(const ArmModel& arm, MotionContacts contacts);
  const MotionContacts& contacts() const { return contacts_; }

 private:
  friend class CollisionScene;
  MotionContacts contacts_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> links_;  // one per capsule, capsule order
  int tool_capsule_ = -1;                                      // index of the tool's capsule, if any
  std::unique_ptr<fcl::CollisionObjectd> tool_stub_;           // tool capsule shortened at the tip
  double tool_stub_length_ = 0.0;
  std::unique_ptr<fcl::CollisionObjectd> grasped_;
  std::unique_ptr<fcl::CollisionObjectd> body_;
};

class CollisionScene {
 public:
  /// How the scene finds the boxes near a link before the exact test.
  enum class BroadPhase {
    kTree,  ///< FCL's dynamic AABB tree: for large scenes that change a few boxes at a time
    kList,  ///< every box's bounds in turn: for scenes of a few hundred boxes refilled
            ///< for every query (GraspConfirmer's), where keeping the tree costs more than
            ///< it saves
  };
  explicit CollisionScene(std::shared_ptr<const ArmModel> arm, BroadPhase broad_phase = BroadPhase::kTree);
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

  /// The first collision of the arm at `q` mounted at `base` under the rules of `contacts`,
  /// or nothing: the links in capsule order (base to tool), each against the boxes and then
  /// (past the first link) the servicer body; then the grasped module against the boxes, the
  /// body and the links. What is reported does not depend on the order of FCL's tree: for
  /// the first part that collides, the box of lowest id.
  std::optional<Collision> first_collision(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                           ArmCollisionProbe& probe) const;
  /// The same with a probe made for this one call.
  std::optional<Collision> first_collision(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                           const MotionContacts& contacts) const;
  /// The tag of box `id`.
  int tag(int id) const;

  /// A box as it is checked (client frame, already shrunk), with its tag.
  struct Bounds {
    Eigen::AlignedBox3d box;
    int tag;
  };
  /// Every box as it is checked, in id order: for tests of its own that FCL would do slower.
  std::vector<Bounds> bounds() const;

  const ArmModel& arm() const { return *arm_; }

  /// What a box's FCL object carries as user data.
  struct BoxLabel {
    int id;
    int tag;
  };

 private:
  struct Box {
    std::unique_ptr<fcl::CollisionObjectd> object;
    BoxLabel label;
    Eigen::Vector3d half;  // shrunk half size
  };
  // The lowest id of the boxes `object` overlaps (-1 if none) among those whose tag is in
  // `tags` (`only`) or is not (!`only`).
  int lowest_overlapping_box(fcl::CollisionObjectd& object, const std::vector<int>& tags, bool only) const;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> link_objects(const Eigen::Isometry3d& base,
                                                                   const Eigen::VectorXd& q) const;
  Box& box(int id);
  // FCL's broad-phase queries, over the tree or the list: `callback` for `object` (its AABB
  // computed) with each box whose AABB overlaps it (collide) or with each box (distance,
  // which the tree prunes by distance), until it returns true.
  void collide_boxes(fcl::CollisionObjectd& object, void* data, fcl::CollisionCallBack<double> callback) const;
  void distance_boxes(fcl::CollisionObjectd& object, void* data, fcl::DistanceCallBack<double> callback) const;

  std::shared_ptr<const ArmModel> arm_;
  std::vector<std::shared_ptr<fcl::Capsuled>> link_geometries_;  // one per link capsule, fixed
  std::shared_ptr<fcl::Boxd> body_geometry_;
  std::map<int, Box> boxes_;
  int next_id_ = 0;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager_;  // BroadPhase::kTree only
};

}  // namespace kin_core
