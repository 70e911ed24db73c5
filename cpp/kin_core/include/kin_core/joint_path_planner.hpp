// A collision-free joint-space path for one arm motion (a pick's or a place's), by a fixed
// sequence of strategies, each answer checked by JointPathChecker:
//
//  1. straight: the joint interpolation from start to goal, when it is free;
//  2. retreat and approach: from the start, straight back along the normal of the face the
//     tool touches there (`retreat` metres, and a held module's thickness along the normal
//     more, to take it out of its slot; as IK waypoints every `line_step`, each from the
//     last: between two, the joint interpolation leaves the line by micrometres, where a
//     module between flush neighbours has a millimetre each side), through a safe
//     configuration (the stow configuration, if given), to the goal's approach line (the
//     same, out of the goal's face) and along it in to the goal;
//  3. sampled: OMPL's RRTConnect in joint space (bounded by the joint limits) with the
//     checker as state validity and motion validator, between the retreat and approach
//     points when their short moves are free (else between start and goal), then simplified
//     with OMPL's PathSimplifier (reduce vertices, shortcut); the simplified path is checked
//     again as a whole, and if it fails the unsimplified one is (and returned if free).
//
// Determinism: a plan depends only on its request and options. OMPL's global RNG::setSeed
// fixes only the seeds handed out after it, in one process, so two plans in a row would
// still draw different numbers. Each plan therefore gives every random generator it uses its
// own seed (the state sampler, RRTConnect's, the simplifier's: RNG::setLocalSeed, from
// options.random_seed), uses exact linear nearest neighbours (GNAT picks pivots at random),
// and stops RRTConnect after a number of iterations. The time limit is a safety net: a plan
// that reaches it fails, and says so.
//
// One planner per thread: it owns an IK solver (KDL solvers are not thread-safe).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kin_core/batch_ik.hpp"
#include "kin_core/collision_scene.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/joint_path_checker.hpp"

namespace kin_core {

/// Tunables of JointPathPlanner.
struct JointPathPlannerOptions {
  double max_step = 0.01;          ///< the checker's: most any point travels between samples, metres
  double retreat = 0.1;            ///< retreat and approach distance along a face normal, metres
  double line_step = 0.01;         ///< spacing of the IK waypoints along a retreat or approach, metres
  long max_iterations = 2000;      ///< RRTConnect iterations (the deterministic limit)
  double max_seconds = 1.0;        ///< RRTConnect wall time (a safety net)
  /// RRTConnect's longest step, radians (0: OMPL's default, a fifth of the joint box's
  /// diagonal, 2.8 rad for the LWR). Shorter steps cost fewer wasted samples on the many
  /// steps that collide: 1 rad planned the test client's motion in about half the time.
  double range = 1.0;
  std::uint32_t random_seed = 1;   ///< seeds every random generator of a plan
  int simplify_rounds = 1;         ///< rounds of reduce vertices + shortcut (0: no simplification)
};

/// One motion to plan. Normals are the outward normals (client frame) of the module faces the
/// tool touches at the start and at the goal (none: the tool touches no face there).
struct JointPathRequest {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  ///< the arm's base, client frame
  Eigen::VectorXd start;
  Eigen::VectorXd goal;
  MotionContacts contacts;
  std::optional<Eigen::Vector3d> start_normal;
  std::optional<Eigen::Vector3d> goal_normal;
  std::optional<Eigen::VectorXd> stow;  ///< the safe configuration of the retreat strategy
};

/// Which strategy found the path.
enum class PathStrategy { kNone, kStraight, kRetreatApproach, kSampled };

struct JointPathPlan {
  bool success = false;
  PathStrategy strategy = PathStrategy::kNone;
  RowMatrixXd path;      ///< waypoints (M x dof), start first, goal last; empty on failure
  JointPathCheck check;  ///< the check of the returned path (on failure: of the last path tried)
  std::string failure;   ///< on failure: why, strategy by strategy ("straight: link e1 hits module 7 ...; ...")
  long iterations = 0;   ///< RRTConnect iterations used (0 if it did not run)
};

class JointPathPlanner {
 public:
  JointPathPlanner(std::shared_ptr<const ArmModel> arm, JointPathPlannerOptions options = {});

  const JointPathPlannerOptions& options() const { return options_; }
  const JointPathChecker& checker() const { return checker_; }

  /// The path of `request` in `scene` (see the strategies above). Throws InputError on bad
  /// input (sizes, NaN, a zero normal); a motion that cannot be found is a failed plan.
  JointPathPlan plan(const CollisionScene& scene, const JointPathRequest& request);

  /// Waypoints (after q) that move the gripper frame of `q` straight along `normal` (client
  /// frame, the arm mounted at `base`) by `distance` metres, one every options().line_step:
  /// IK from the last one, no restarts. Nothing when one cannot be reached.
  std::optional<std::vector<Eigen::VectorXd>> retreat_from(const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                                           const Eigen::Vector3d& normal, double distance);

 private:
  std::optional<RowMatrixXd> sampled(const CollisionScene& scene, const JointPathRequest& request,
                                     const Eigen::VectorXd& from, const Eigen::VectorXd& to, JointPathPlan& plan,
                                     std::vector<std::string>& reasons);

  std::shared_ptr<const ArmModel> arm_;
  JointPathPlannerOptions options_;
  JointPathChecker checker_;
  IkSolverPosLmaJl ik_;
};

/// "straight", "retreat_approach", "sampled" or "none".
const char* strategy_name(PathStrategy s);

}  // namespace kin_core
