// The workspace description (paper section 5): the forward model (which module faces the arm
// reaches from a servicer pose) and the inverse model (which servicer poses reach a face).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "kin_core/servicer_pose.hpp"

namespace kin_core {

/// Where (cell offset d, face) sits in one pose kind's table of a model of `radius`: d in
/// [-radius, radius]^3, x fastest, then y, then z, six faces per cell. The one layout the
/// model, its builder and its storage share.
inline long cell_face_index(const Eigen::Vector3i& d, int face, int radius) {
  const long side = 2L * radius + 1;
  return ((static_cast<long>(d.z() + radius) * side + (d.y() + radius)) * side + (d.x() + radius)) * kFaces + face;
}

/// A servicer pose with the quality of the grasp it allows (joint-limit margin, 0..1).
struct PoseCandidate {
  ServicerPose pose;
  float quality;
};

/// A module face: the module's cell and the face index 0..5.
struct FaceTarget {
  Eigen::Vector3i cell{0, 0, 0};
  int face = 0;
};

/// A face reachable from a pose, with its quality.
struct ReachableFace {
  FaceTarget target;
  float quality;
};

/// The forward model of all 64 pose kinds over cell offsets d in [-radius, radius]^3 and six
/// faces, with the inverse model derived from it. Immutable; safe to share between threads.
class WorkspaceModel {
 public:
  /// `classes` holds the 32 computed classes (n < 4): quality per (class, d, face), laid out
  /// as class-major, then d (x fastest), then face; a negative value means unreachable. The
  /// other 32 kinds are derived by the Rx(180 deg) symmetry. `joints` holds, for each
  /// reachable entry of `classes` in that order, the `dof` joint angles found for it (the
  /// planner's IK starts there); it may be empty (dof 0) when not kept.
  WorkspaceModel(double edge, int radius, std::vector<float> classes, std::vector<float> joints = {},
                 int dof = 0);

  double edge() const { return edge_; }
  int radius() const { return radius_; }
  /// The 32 computed classes, as given to the constructor (for storage).
  const std::vector<float>& classes() const { return classes_; }
  /// The joints of the reachable computed entries, as given to the constructor (for storage).
  const std::vector<float>& joints() const { return joints_; }
  int dof() const { return dof_; }
  /// The joint angles the build found for (kind, d, face) (arm base frame; the same for a
  /// turned kind, whose base-frame target is identical); empty when unreachable or not kept.
  Eigen::VectorXd seed_joints(int kind, const Eigen::Vector3i& d, int face) const;

  /// Quality (>= 0) of grasping face `face` of the module at offset d = module cell - base
  /// cell from pose kind `kind`; -1 when unreachable or out of range.
  float quality(int kind, const Eigen::Vector3i& d, int face) const;
  /// Forward lookup for one pose and one target.
  bool reaches(const ServicerPose& pose, const FaceTarget& target) const;
  /// Inverse model: every pose that reaches `target`, best quality first (ties: kind, cell).
  std::vector<PoseCandidate> poses_reaching(const FaceTarget& target) const;
  /// Poses that reach every target (an AND of pose grids), ranked by their worst quality.
  std::vector<PoseCandidate> poses_reaching_all(const std::vector<FaceTarget>& targets) const;
  /// Whether poses_reaching_all(targets) is not empty, found without listing or ranking.
  bool any_pose_reaches_all(const std::vector<FaceTarget>& targets) const;
  /// Forward model: every face reachable from `pose`, in cell then face order.
  std::vector<ReachableFace> faces_reachable(const ServicerPose& pose) const;
  /// Number of reachable (kind, d, face) entries over all 64 kinds.
  long reachable_entries() const;

 private:
  struct InverseEntry {
    Eigen::Vector3i base_minus_module;  // base cell - module cell
    int kind;
    float quality;
  };
  long index(int kind, const Eigen::Vector3i& d, int face) const;

  double edge_;
  int radius_;
  int side_;
  std::vector<float> classes_;
  std::vector<float> joints_;
  int dof_;
  std::vector<float> table_;                          // all 64 kinds
  std::vector<int> joint_row_;                        // all 64 kinds: row in joints_, or -1
  std::vector<std::vector<InverseEntry>> inverse_;    // per face, sorted best first
};

}  // namespace kin_core
