// A quick proof that no joint configuration reaches a target without a collision, for arms
// with a spherical shoulder, one elbow joint and a spherical wrist (the LWR 4+, the iiwa).
//
// Why: a target in the client that a neighbour walls in costs IK all its random restarts
// (about 0.4 ms) before it is called blocked, and the planner asks about such targets often.
// For these arms the target fixes the wrist point, the shoulder point is fixed on the base,
// and the elbow can only lie on one circle about the shoulder-wrist line (the swivel circle;
// the redundant seventh joint moves it round). The links past the wrist are fixed by the
// target too. So "blocked" can be decided by looking at the links along that circle, which
// takes microseconds, before any restart.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/collision_scene.hpp"

namespace kin_core {

/// Squared distance between the segment a-b and `box` (0 where they meet), exact: how the
/// check measures a link's capsule against a module's box.
double segment_box_distance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::AlignedBox3d& box);

class ElbowSwivelCheck {
 public:
  /// Works out where each link capsule sits (fixed on the base, along the upper arm or the
  /// forearm, or fixed to the gripper). `samples` elbow positions are looked at round the
  /// circle; the capsules are thinned by the most a link can move between two samples, so
  /// the check stays a proof.
  explicit ElbowSwivelCheck(std::shared_ptr<const ArmModel> arm, int samples = 128);

  /// False for an arm of another shape: then always_collides() always says false.
  bool applies() const { return applies_; }

  /// True only if every configuration of the arm mounted at `base` (client frame) that puts
  /// the gripper at `target` (base frame) overlaps a box of `scene`; the tool may touch boxes
  /// tagged `grasped_tag`, as in CollisionScene::is_collision_free. Joint limits and the
  /// servicer body are not looked at, which only makes the answer more cautious. False means
  /// "not proven": IK must decide.
  bool always_collides(const CollisionScene& scene, const Eigen::Isometry3d& base,
                       const Eigen::Isometry3d& target, int grasped_tag = kNoTag) const;
  /// The same over `boxes` as the scene checks them (CollisionScene::bounds): for a caller
  /// that has the boxes before it has a scene, and may need no scene when this says true.
  bool always_collides(const std::vector<CollisionScene::Bounds>& boxes, const Eigen::Isometry3d& base,
                       const Eigen::Isometry3d& target, int grasped_tag = kNoTag) const;

 private:
  // A capsule's axis runs from `from + t0 * (to - from)` to `from + t1 * (to - from)` of the
  // line it lies on (upper arm: shoulder to elbow; forearm: elbow to wrist).
  struct LineCapsule {
    double t0;
    double t1;
    double radius;
  };
  struct FixedCapsule {  // in the frame it is fixed to (base or gripper)
    Eigen::Vector3d a;
    Eigen::Vector3d b;
    double radius;
    bool is_tool;  // the last capsule: it may touch the grasped module
  };
  void classify();
  static bool inside(const LineCapsule& c);

  std::shared_ptr<const ArmModel> arm_;
  int samples_;
  bool applies_ = false;
  double upper_length_ = 0.0;  // shoulder to elbow
  double fore_length_ = 0.0;   // elbow to wrist
  double widest_ = 0.0;        // the largest radius of upper_ and fore_
  std::vector<FixedCapsule> on_base_;
  std::vector<FixedCapsule> on_gripper_;
  std::vector<LineCapsule> upper_;
  std::vector<LineCapsule> fore_;
};

}  // namespace kin_core
