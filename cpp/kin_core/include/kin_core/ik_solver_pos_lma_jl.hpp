// Inverse kinematics with joint limits: KDL's Levenberg-Marquardt solver
// (ChainIkSolverPos_LMA, which knows no limits) wrapped with limit handling and
// deterministic seeded random restarts.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <kdl/chainiksolverpos_lma.hpp>
#include <functional>
#include <memory>

#include "kin_core/arm_model.hpp"

namespace kin_core {

/// Tunables of IkSolverPosLmaJl.
struct IkOptions {
  int max_restarts = 100;         ///< random restarts after the attempt from the seed
  int max_iterations = 100;       ///< LMA iterations per attempt
  double eps_position = 1e-5;     ///< accepted position error, metres
  double eps_rotation = 1e-4;     ///< accepted rotation error, radians
  int candidates = 1;             ///< solutions to collect before returning the nearest to the seed
  std::uint64_t random_seed = 1;  ///< restarts are drawn from this seed anew for every solve
};

/// Outcome of one solve. `q` is meaningful only when `success`.
struct IkResult {
  bool success = false;
  Eigen::VectorXd q;
  int attempts = 0;               ///< attempts made (1 + restarts); one whose start already met the tolerances ran no LMA
  double position_error = 0.0;    ///< metres, of the returned q (or the best failed try)
  double rotation_error = 0.0;    ///< radians
};

/// One solver per thread: KDL solvers keep scratch state and are not thread-safe.
class IkSolverPosLmaJl {
 public:
  explicit IkSolverPosLmaJl(std::shared_ptr<const ArmModel> arm, IkOptions options = {});

  /// Solves for the gripper frame `target` (base frame, metres) starting at `seed`
  /// (dof() radians). Tries the seed first, then restarts from uniform in-limit seeds drawn
  /// from options.random_seed; returns the in-limit solution nearest to `seed` among the first
  /// options.candidates found. Throws InputError on NaN or wrong sizes.
  IkResult solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed);

  /// As solve(), but a solution counts only when `accept(q)` holds (e.g. collision-free);
  /// rejected solutions make the solver go on with its restarts. `worth_restarting`, if
  /// given, is asked once when the attempt from the seed found nothing accepted: false
  /// stops there (a proof that no restart can succeed, such as ElbowSwivelCheck).
  IkResult solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                 const std::function<bool(const Eigen::VectorXd&)>& accept,
                 const std::function<bool()>& worth_restarting = nullptr);

  /// True when `q` (within the joint limits) puts the gripper at `target` within
  /// options.eps_position and options.eps_rotation: what solve() accepts as a solution.
  bool reaches(const Eigen::Isometry3d& target, const Eigen::VectorXd& q) const;

 private:
  bool attempt(const KDL::Frame& target, const Eigen::VectorXd& start, Eigen::VectorXd& q,
               double& pos_err, double& rot_err);
  bool meets_tolerances(const KDL::Frame& target, const Eigen::VectorXd& q, double& pos_err,
                        double& rot_err) const;

  std::shared_ptr<const ArmModel> arm_;
  IkOptions options_;
  KDL::ChainIkSolverPos_LMA lma_;
};

/// Checks a 4x4 matrix is a finite rigid transform; throws InputError naming `what`.
Eigen::Isometry3d checked_pose(const Eigen::Matrix4d& m, const char* what);

}  // namespace kin_core
