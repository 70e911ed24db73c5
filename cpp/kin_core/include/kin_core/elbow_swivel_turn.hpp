// The arm's self-motion in closed form: a configuration with its elbow turned about the
// shoulder-wrist line, the gripper frame where it was.
//
// Why: when the workspace model's configuration for a target collides in the scene (and
// ElbowSwivelCheck cannot prove that every configuration does), the configurations that
// reach the same target differ mostly in where the elbow lies on its swivel circle. Turning
// the elbow gives such configurations directly, in microseconds, where an IK restart from a
// random start costs about a million instructions and often converges into a collision.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <optional>

#include "kin_core/arm_model.hpp"

namespace kin_core {

class ElbowSwivelTurn {
 public:
  /// Applies to arms with a spherical shoulder and wrist (ArmModel::
  /// has_spherical_shoulder_and_wrist) whose shoulder and wrist joints turn about z, y, z in
  /// turn (either sign each, as the LWR 4+'s and the iiwa's); for others turned() gives
  /// nothing.
  explicit ElbowSwivelTurn(std::shared_ptr<const ArmModel> arm);

  bool applies() const { return applies_; }

  /// `q` with the elbow turned by `angle` (radians, right-handed about the direction from the
  /// shoulder to the wrist): the shoulder's and the wrist's joints solved anew so that the
  /// gripper frame stays, the elbow joint kept. Of the two solutions of each, the one nearer
  /// to `q` within the joint limits. Nothing if neither is within them, or near a
  /// singularity (the middle joint of the shoulder or the wrist near 0 or pi).
  std::optional<Eigen::VectorXd> turned(const Eigen::VectorXd& q, double angle) const;

 private:
  // Joint i turns about z (or y) times signs_[i].
  std::array<double, 7> signs_{};
  std::shared_ptr<const ArmModel> arm_;
  bool applies_ = false;

  // The joints (first, first + 1, first + 2) that make the rotation `r`, nearest to `q`'s.
  bool solve_triple(const Eigen::Matrix3d& r, int first, Eigen::VectorXd& q) const;
  Eigen::Matrix3d rotation(int joint, double value) const;
};

}  // namespace kin_core
