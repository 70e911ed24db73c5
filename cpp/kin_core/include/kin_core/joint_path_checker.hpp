// The collision check of an arm motion: a joint-space path (waypoints joined by straight
// joint interpolation), sampled densely enough that no point of any link or of the grasped
// module travels more than `max_step` between two samples, and every sample checked with
// FCL against the scene, the grasped module included (CollisionScene::first_collision).
//
// The sampling bound. A point p that joint i moves has speed |sum_i w_i x (p - o_i) dq_i/dt|
// <= sum_i d_i(p) |dq_i/dt|, with w_i the axis of joint i, o_i a point of it and d_i(p) the
// distance of p from that axis; so on a straight joint segment the length of p's path is at
// most sum_i D_i |dq_i| with D_i the largest d_i of any point beyond joint i along the way.
//
//  - Everywhere: with L(i, j) the sum of the translation lengths of segments i .. j (the tool
//    is segment dof), the capsule of segment j lies within L(i, j) + radius_j of o_i, and the
//    grasped module within L(i, dof) + the distance from the gripper point to its farthest
//    corner: R_i, the largest of these, bounds D_i in every configuration (joint_reach).
//  - Near a configuration: d_i(p) depends only on the joints after i (the joints up to i move
//    p and the axis together, or turn p about the axis), so over a chunk of the segment it
//    grows by at most the path of p relative to link i, sum_{j > i} R_j |dq_j| over the
//    chunk. At the chunk's start it is read from the capsules' ends (plus radius: distance to
//    a line is convex) and the grasped module's corners.
//
// So the segment is cut into chunks over which sum_j R_j |dq_j| is at most 10 max_step; on
// each, D_i <= min(R_i, d_i at its start + sum_{j > i} R_j |dq_j|), and the chunk is cut into
// ceil(sum_i D_i |dq_i| / max_step) equal intervals. Every point of every link and of the
// grasped module then travels at most max_step between two samples: an overlap that slips
// between two samples is at most max_step / 2 deep. The last sample of a segment is its end.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/batch_ik.hpp"
#include "kin_core/collision_scene.hpp"

namespace kin_core {

/// What JointPathChecker::check found.
struct JointPathCheck {
  enum class Outcome { kFree, kCollision, kJointLimit };
  Outcome outcome = Outcome::kFree;
  bool ok() const { return outcome == Outcome::kFree; }
  long samples = 0;       ///< configurations checked (all of them when free)
  int segment = -1;       ///< kCollision: segment (waypoint `segment` to `segment` + 1; 0 for a single
                          ///< waypoint) holding the first colliding sample; kJointLimit: the waypoint
  double fraction = 0.0;  ///< kCollision: where on that segment, 0..1
  Eigen::VectorXd q;      ///< the colliding sample, or the waypoint beyond its limits
  Collision collision;    ///< kCollision: what hit what
  int joint = -1;         ///< kJointLimit: the joint beyond its limits
};

/// Immutable after construction, so one checker may serve many threads (each check makes
/// its own ArmCollisionProbe).
class JointPathChecker {
 public:
  /// `max_step` (metres, > 0): the most any point may travel between two samples.
  explicit JointPathChecker(std::shared_ptr<const ArmModel> arm, double max_step = 0.01);

  const ArmModel& arm() const { return *arm_; }
  double max_step() const { return max_step_; }

  /// R_i of the sampling bound (see above), per joint, metres; `grasped` adds its box.
  Eigen::VectorXd joint_reach(const std::optional<GraspedModule>& grasped) const;
  /// Where on the segment q0 -> q1 its samples after q0 lie (0 < t <= 1, ascending, the last
  /// 1), for the arm holding `grasped`; `reach` is joint_reach(grasped).
  std::vector<double> sample_times(const Eigen::VectorXd& reach, const std::optional<GraspedModule>& grasped,
                                   const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const;
  /// Every configuration check() looks at, in order: the first waypoint, then each segment's
  /// samples after its start. Throws InputError on a bad path.
  RowMatrixXd samples(const RowMatrixXd& path, const std::optional<GraspedModule>& grasped) const;

  /// Checks `path` (M >= 1 waypoints, M x dof, radians) for the arm mounted at `base` in
  /// `scene` under `contacts`: every waypoint within the joint limits, then every sample in
  /// order; the answer names the first colliding sample. Throws InputError on bad input.
  JointPathCheck check(const CollisionScene& scene, const Eigen::Isometry3d& base, const RowMatrixXd& path,
                       const MotionContacts& contacts) const;
  /// check() of each path, on `threads` threads (0: all hardware threads); equals single calls.
  std::vector<JointPathCheck> check_batch(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                          const std::vector<RowMatrixXd>& paths, const MotionContacts& contacts,
                                          int threads = 0) const;

  /// The samples of segment q0 -> q1 after q0 (q0 itself is not checked) for the arm holding
  /// the probe's grasped module: true when none collides. Looks at the far end first, then
  /// coarse to fine, so that a colliding segment is usually given up early (what a sampling
  /// planner asks most). `reach` is joint_reach of the probe's grasped module.
  bool segment_is_free(const CollisionScene& scene, const Eigen::Isometry3d& base, ArmCollisionProbe& probe,
                       const Eigen::VectorXd& reach, const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const;
  /// The fraction (0..1) of segment q0 -> q1 up to its last free sample before the first
  /// colliding one (1 when none collides; q0 is not checked).
  double free_fraction(const CollisionScene& scene, const Eigen::Isometry3d& base, ArmCollisionProbe& probe,
                       const Eigen::VectorXd& reach, const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const;

  /// The name of a collision's part: a link (its segment's name, or the tool's), or
  /// "grasped module <tag>".
  std::string part_name(const Collision& c) const;
  /// What it hit: "module <tag>" (a box), "servicer body", or "link <name>".
  std::string obstacle_name(const Collision& c) const;
  /// One line: "link e1 hits module 7 on segment 0 at 42%", "joint a2 beyond its limits at
  /// waypoint 3", "free (512 samples)".
  std::string describe(const JointPathCheck& r) const;

 private:
  void check_path(const RowMatrixXd& path) const;
  // D_i of the bound at q (the largest distance from axis i of a point beyond joint i).
  Eigen::VectorXd axis_distances(const Eigen::VectorXd& q, const std::optional<GraspedModule>& grasped) const;

  std::shared_ptr<const ArmModel> arm_;
  double max_step_;
  Eigen::VectorXd link_reach_;        // R_i of the links alone
  Eigen::VectorXd reach_to_gripper_;  // L(i, dof): from o_i to the gripper point
};

}  // namespace kin_core
