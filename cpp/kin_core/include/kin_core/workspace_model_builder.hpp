// Builds the WorkspaceModel offline: IK + collision (servicer body and the grasped module) for
// every (class, cell offset, face) whose face centre lies within reach.
//
// Symmetries used (paper section 5): the last joint turns the gripper about its z axis, so
// one roll per face is enough; the first joint turns the arm about the base z axis, so
// targets that differ only by a turn about it share one IK problem (solved once in a
// canonical frame, its solution turned back by adding the angle to joint 1 and re-checked).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "kin_core/arm_model.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/workspace_model.hpp"

namespace kin_core {

/// Build parameters; all of them go into the cache key.
struct WorkspaceBuildParameters {
  double edge = 0.40;          ///< cell edge, metres
  int max_restarts = 30;       ///< IK restarts per problem
  int threads = 0;             ///< 0: all hardware threads
  std::uint64_t random_seed = 1;
};

/// Counts of the work a build did.
struct WorkspaceBuildStats {
  long targets = 0;        ///< (class, d, face) triples within reach
  long ik_problems = 0;    ///< distinct canonical IK problems (after the base-yaw symmetry)
  long ik_calls = 0;       ///< IK solves made, including direct re-solves
  long reachable = 0;      ///< reachable entries among the 32 computed classes
  double seconds = 0.0;
};

class WorkspaceModelBuilder {
 public:
  WorkspaceModelBuilder(std::shared_ptr<const ArmModel> arm, WorkspaceBuildParameters parameters);

  /// Radius (in cells) of the cell offsets the model covers: beyond it nothing is in reach.
  int radius() const;
  /// Builds the model. `progress(done, total)` is called from the calling thread now and then.
  WorkspaceModel build(const std::function<void(long, long)>& progress = nullptr);
  const WorkspaceBuildStats& stats() const { return stats_; }

  /// The IK + collision check the model stands for, for one pose kind and target, done
  /// directly (used by the build's fallback and by `oos workspace check` with more effort).
  /// Returns the joint-limit margin quality (>= 0) or -1 when unreachable; the configuration
  /// found goes to `joints` when given.
  static float check_directly(IkSolverPosLmaJl& solver, const std::shared_ptr<const ArmModel>& arm, double edge,
                              int kind, const Eigen::Vector3i& d, int face, int rolls,
                              Eigen::VectorXd* joints = nullptr);

 private:
  std::shared_ptr<const ArmModel> arm_;
  WorkspaceBuildParameters parameters_;
  WorkspaceBuildStats stats_;
};

/// One target of a direct check: pose kind 0..63, cell offset d = module - base cell, face.
struct ReachQuery {
  int kind;
  Eigen::Vector3i d;
  int face;
};

/// check_directly over many queries on all cores (one IK solver per thread), with progress
/// reported from the calling thread. Returns the quality per query (-1: unreachable).
std::vector<float> check_reach_batch(const std::shared_ptr<const ArmModel>& arm, double edge,
                                     const std::vector<ReachQuery>& queries, int rolls, const IkOptions& options,
                                     int threads, const std::function<void(long, long)>& progress);

/// Joint-limit margin of q: min over joints of the distance to the nearer limit over half the
/// range (1 at mid-range, 0 at a limit).
float joint_limit_margin(const ArmModel& arm, const Eigen::VectorXd& q);

}  // namespace kin_core
