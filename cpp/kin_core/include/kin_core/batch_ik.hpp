// Batch inverse kinematics over many targets, on all cores, one solver per thread.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "kin_core/ik_solver_pos_lma_jl.hpp"

namespace kin_core {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Result of solve_ik_batch: q is N x dof (rows of failed targets are the seed), success N.
struct BatchIkResult {
  RowMatrixXd q;
  std::vector<bool> success;
};

/// Solves every target (base frame) as IkSolverPosLmaJl::solve would, one by one; `seeds` is
/// N x dof or 1 x dof (one seed for all). `threads` = 0 uses every hardware thread.
/// Results equal single calls exactly: each solve reseeds its own restarts.
BatchIkResult solve_ik_batch(const std::shared_ptr<const ArmModel>& arm, const IkOptions& options,
                             const std::vector<Eigen::Isometry3d>& targets, const RowMatrixXd& seeds,
                             int threads = 0);

}  // namespace kin_core
