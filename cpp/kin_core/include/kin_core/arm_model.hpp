// The worker arm: a serial chain of revolute joints (Orocos KDL) with joint limits, a tool
// segment (the module interface adapter) and a capsule per link for collision checking.
#pragma once

#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <string>
#include <vector>

namespace kin_core {

/// One revolute segment: rotate about `axis` (unit, segment frame), then translate.
struct SegmentDescription {
  std::string name;
  Eigen::Vector3d axis{0, 0, 1};
  double lower = 0.0;  ///< joint limit, radians
  double upper = 0.0;  ///< joint limit, radians
  Eigen::Vector3d translation{0, 0, 0};  ///< metres
  double radius = 0.0;  ///< capsule radius, metres (0: no capsule)
};

/// The fixed tool segment from the flange to the gripper frame.
struct ToolDescription {
  std::string name = "tool";
  Eigen::Vector3d translation{0, 0, 0};
  double radius = 0.0;
};

/// An axis-aligned box in a given frame.
struct BoxDescription {
  Eigen::Vector3d size{0, 0, 0};
  Eigen::Vector3d center{0, 0, 0};
};

/// Everything an arm file says, in SI units. Validated by ArmModel's constructor.
struct ArmDescription {
  std::string name;
  std::vector<SegmentDescription> segments;
  ToolDescription tool;
  BoxDescription servicer_body;
};

/// A capsule between two points (metres), with its radius.
struct LinkCapsule {
  Eigen::Vector3d a;
  Eigen::Vector3d b;
  double radius;
};

/// The arm's kinematic model. Immutable after construction, so safe to share between threads.
class ArmModel {
 public:
  /// Validates the description (throws InputError naming the field) and builds the chain.
  explicit ArmModel(ArmDescription description);

  const ArmDescription& description() const { return description_; }
  const KDL::Chain& chain() const { return chain_; }
  int dof() const { return static_cast<int>(description_.segments.size()); }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  /// Sum of the segment and tool lengths: no target farther than this from the base is reachable.
  double reach() const { return reach_; }

  /// Throws InputError unless q has dof() finite entries.
  void check_joints(const Eigen::VectorXd& q) const;
  /// True when every joint lies within its limits (plus `tolerance`, radians).
  bool within_limits(const Eigen::VectorXd& q, double tolerance = 1e-9) const;
  /// Forward kinematics: the gripper (tool tip) frame in the arm's base frame.
  Eigen::Isometry3d forward(const Eigen::VectorXd& q) const;
  /// The capsules of all links with a radius, in the base frame, base to tool.
  std::vector<LinkCapsule> capsules(const Eigen::VectorXd& q) const;
  /// capsules(q), and the gripper frame (forward(q)) from the same pass along the chain.
  std::vector<LinkCapsule> capsules(const Eigen::VectorXd& q, Eigen::Isometry3d& gripper) const;
  /// For each capsule of capsules(), the segment it belongs to (0 .. dof() - 1, or dof() for
  /// the tool): a segment has a capsule when its radius is positive and its translation is
  /// not zero, in every configuration.
  const std::vector<int>& capsule_segments() const { return capsule_segments_; }
  /// The name of segment `i` (0 .. dof() - 1), or of the tool for i == dof().
  const std::string& segment_name(int i) const;
  /// A necessary condition for reaching `target` (gripper frame, base frame): for an arm whose
  /// first three and last three joint axes meet in a shoulder and a wrist point (the LWR and
  /// the iiwa), the shoulder-wrist distance must lie in what the elbow joint can make. Always
  /// true for other arms. Lets IK give up at once on most unreachable targets.
  bool may_reach(const Eigen::Isometry3d& target) const;
  /// True for an arm whose first three and last three joint axes meet in a shoulder and a
  /// wrist point with one elbow joint between them (7 joints: the LWR, the iiwa); then
  /// shoulder() and wrist_in_tool() are meaningful.
  bool has_spherical_shoulder_and_wrist() const { return has_wrist_test_; }
  /// The shoulder point, base frame.
  const Eigen::Vector3d& shoulder() const { return shoulder_; }
  /// The wrist point in the gripper (tool tip) frame: fixed, whatever the joints.
  const Eigen::Vector3d& wrist_in_tool() const { return wrist_in_tool_; }
  /// Index (into capsules()) of the first capsule that may touch the servicer body.
  int first_capsule_checked_against_body() const { return 1; }

 private:
  ArmDescription description_;
  KDL::Chain chain_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  double reach_ = 0.0;
  std::vector<int> capsule_segments_;
  // The shoulder-wrist reach test of may_reach(); active only when has_wrist_test_.
  void prepare_wrist_test();
  bool has_wrist_test_ = false;
  Eigen::Vector3d shoulder_ = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector3d wrist_in_tool_ = Eigen::Vector3d::Zero();  // tool frame
  double wrist_min_ = 0.0;
  double wrist_max_ = 0.0;
};

}  // namespace kin_core
