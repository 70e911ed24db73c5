#include "kin_core/ik_solver_pos_lma_jl.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "kin_core/errors.hpp"
#include "kin_core/kdl_eigen.hpp"
#include "kin_core/split_mix64.hpp"

namespace kin_core {
namespace {

// LMA weights: metres and radians on an equal footing (the arm is about a metre long).
Eigen::Matrix<double, 6, 1> lma_weights() {
  Eigen::Matrix<double, 6, 1> w;
  w << 1, 1, 1, 1, 1, 1;
  return w;
}

// Moves each joint by multiples of 2 pi into its limits when that is possible, choosing the
// representative nearest to `reference`. Returns false when some joint cannot be placed.
bool wrap_into_limits(const ArmModel& arm, const Eigen::VectorXd& reference, Eigen::VectorXd& q) {
  for (int i = 0; i < q.size(); ++i) {
    double best = std::numeric_limits<double>::quiet_NaN();
    const double base = std::remainder(q(i), 2 * M_PI);  // in [-pi, pi]
    for (int k = -1; k <= 1; ++k) {
      const double v = base + 2 * M_PI * k;
      if (v < arm.lower()(i) || v > arm.upper()(i)) continue;
      if (std::isnan(best) || std::abs(v - reference(i)) < std::abs(best - reference(i))) best = v;
    }
    if (std::isnan(best)) return false;
    q(i) = best;
  }
  return true;
}

}  // namespace

Eigen::Isometry3d checked_pose(const Eigen::Matrix4d& m, const char* what) {
  if (!m.allFinite()) throw InputError(std::string(what) + ": every entry must be finite (got NaN or inf)");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0) {
    throw InputError(std::string(what) + ": the upper-left 3x3 block must be a rotation matrix");
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw InputError(std::string(what) + ": the last row must be [0, 0, 0, 1]");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

IkSolverPosLmaJl::IkSolverPosLmaJl(std::shared_ptr<const ArmModel> arm, IkOptions options)
    : arm_(std::move(arm)),
      options_(options),
      lma_(arm_->chain(), lma_weights(), 1e-7, options.max_iterations, 1e-12) {
  if (options_.max_restarts < 0) throw InputError("max_restarts: must be >= 0");
  if (options_.max_iterations < 1) throw InputError("max_iterations: must be >= 1");
  if (options_.candidates < 1) throw InputError("candidates: must be >= 1");
  if (!(options_.eps_position > 0) || !(options_.eps_rotation > 0)) {
    throw InputError("eps_position/eps_rotation: must be > 0");
  }
}

bool IkSolverPosLmaJl::attempt(const KDL::Frame& target, const Eigen::VectorXd& start,
                               Eigen::VectorXd& q, double& pos_err, double& rot_err) {
  // A start that already meets the tolerances is the answer (a configuration the workspace
  // model found for this very target): LMA would polish it to its own far tighter eps in
  // several SVD iterations, which cost most of a confirmation and change nothing that counts.
  q = start;
  if (arm_->within_limits(q) && meets_tolerances(target, q, pos_err, rot_err)) return true;
  KDL::JntArray out(static_cast<unsigned int>(arm_->dof()));
  lma_.CartToJnt(to_kdl(start), target, out);
  q = out.data;
  if (!q.allFinite() || !wrap_into_limits(*arm_, start, q)) {
    pos_err = rot_err = std::numeric_limits<double>::infinity();
    return false;
  }
  return meets_tolerances(target, q, pos_err, rot_err);
}

bool IkSolverPosLmaJl::meets_tolerances(const KDL::Frame& target, const Eigen::VectorXd& q, double& pos_err,
                                        double& rot_err) const {
  const Eigen::Isometry3d reached = arm_->forward(q);
  const Eigen::Isometry3d goal = to_eigen(target);
  pos_err = (reached.translation() - goal.translation()).norm();
  rot_err = Eigen::AngleAxisd(goal.linear().transpose() * reached.linear()).angle();
  return pos_err <= options_.eps_position && rot_err <= options_.eps_rotation;
}

bool IkSolverPosLmaJl::reaches(const Eigen::Isometry3d& target, const Eigen::VectorXd& q) const {
  double pos_err = 0.0;
  double rot_err = 0.0;
  return arm_->within_limits(q) && meets_tolerances(to_kdl(target), q, pos_err, rot_err);
}

IkResult IkSolverPosLmaJl::solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed) {
  return solve(target, seed, nullptr);
}

IkResult IkSolverPosLmaJl::solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                                 const std::function<bool(const Eigen::VectorXd&)>& accept,
                                 const std::function<bool()>& worth_restarting) {
  arm_->check_joints(seed);
  if (!target.matrix().allFinite()) throw InputError("target pose: every entry must be finite");
  const KDL::Frame goal = to_kdl(target);
  SplitMix64 rng(options_.random_seed);

  IkResult result;
  result.position_error = result.rotation_error = std::numeric_limits<double>::infinity();
  double best_distance = std::numeric_limits<double>::infinity();
  int found = 0;
  Eigen::VectorXd start = seed;
  Eigen::VectorXd q;
  if (!arm_->may_reach(target)) return result;  // attempts = 0: no IK needed to say no
  for (int run = 0; run <= options_.max_restarts; ++run) {
    if (run > 0) {
      if (run == 1 && !result.success && worth_restarting && !worth_restarting()) break;
      for (int i = 0; i < arm_->dof(); ++i) start(i) = rng.uniform(arm_->lower()(i), arm_->upper()(i));
    }
    double pos_err = 0.0;
    double rot_err = 0.0;
    const bool ok = attempt(goal, start, q, pos_err, rot_err) && (!accept || accept(q));
    result.attempts = run + 1;
    if (ok) {
      const double distance = (q - seed).norm();
      if (!result.success || distance < best_distance) {
        result.q = q;
        result.position_error = pos_err;
        result.rotation_error = rot_err;
        best_distance = distance;
      }
      result.success = true;
      if (++found >= options_.candidates) break;
    } else if (!result.success && pos_err + rot_err < result.position_error + result.rotation_error) {
      result.position_error = pos_err;
      result.rotation_error = rot_err;
    }
  }
  return result;
}

}  // namespace kin_core
