#include "kin_core/joint_path_checker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "kin_core/errors.hpp"
#include "kin_core/parallel.hpp"

namespace kin_core {
namespace {

// The farthest corner of the grasped module's box from the gripper point.
double farthest_corner(const GraspedModule& g) {
  double best = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d sign((corner & 4) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 1) ? 1 : -1);
    best = std::max(best, (g.pose_in_tool * (0.5 * sign.cwiseProduct(g.size))).norm());
  }
  return best;
}

// Sample k of n on the segment q0 -> q1 (the last is q1 itself, not q0 + (q1 - q0)).
Eigen::VectorXd at(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, long k, long n) {
  if (k == n) return q1;
  const double t = static_cast<double>(k) / static_cast<double>(n);
  return q0 + t * (q1 - q0);
}

}  // namespace

JointPathChecker::JointPathChecker(std::shared_ptr<const ArmModel> arm, double max_step)
    : arm_(std::move(arm)), max_step_(max_step) {
  if (!std::isfinite(max_step_) || max_step_ <= 0) throw InputError("max_step: expected a positive length (metres)");
  const int n = arm_->dof();
  const ArmDescription& d = arm_->description();
  // length[j]: the translation of segment j (the tool is segment n).
  std::vector<double> length(static_cast<std::size_t>(n + 1));
  for (int j = 0; j < n; ++j) length[static_cast<std::size_t>(j)] = d.segments[static_cast<std::size_t>(j)].translation.norm();
  length[static_cast<std::size_t>(n)] = d.tool.translation.norm();
  link_reach_ = Eigen::VectorXd::Zero(n);
  reach_to_gripper_ = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    double sum = 0.0;  // L(i, j)
    for (int j = i; j <= n; ++j) {
      sum += length[static_cast<std::size_t>(j)];
      const double radius = j == n ? d.tool.radius : d.segments[static_cast<std::size_t>(j)].radius;
      if (radius > 0.0 && length[static_cast<std::size_t>(j)] > 1e-9) link_reach_(i) = std::max(link_reach_(i), sum + radius);
    }
    reach_to_gripper_(i) = sum;
  }
}

Eigen::VectorXd JointPathChecker::joint_reach(const std::optional<GraspedModule>& grasped) const {
  if (!grasped) return link_reach_;
  grasped->check();
  const double corner = farthest_corner(*grasped);
  return link_reach_.cwiseMax((reach_to_gripper_.array() + corner).matrix());
}

long JointPathChecker::intervals(const Eigen::VectorXd& reach, const Eigen::VectorXd& q0,
                                 const Eigen::VectorXd& q1) const {
  const double travel = reach.dot((q1 - q0).cwiseAbs());
  return std::max(1L, static_cast<long>(std::ceil(travel / max_step_)));
}

void JointPathChecker::check_path(const RowMatrixXd& path) const {
  if (path.rows() < 1) throw InputError("path: expected at least one waypoint, got none");
  require_size("path columns (joints)", arm_->dof(), path.cols());
  if (!path.allFinite()) throw InputError("path: every entry must be finite (got NaN or inf)");
}

RowMatrixXd JointPathChecker::samples(const RowMatrixXd& path, const std::optional<GraspedModule>& grasped) const {
  check_path(path);
  const Eigen::VectorXd reach = joint_reach(grasped);
  std::vector<long> n(static_cast<std::size_t>(path.rows() - 1));
  long total = 1;
  for (Eigen::Index s = 0; s + 1 < path.rows(); ++s) {
    n[static_cast<std::size_t>(s)] = intervals(reach, path.row(s).transpose(), path.row(s + 1).transpose());
    total += n[static_cast<std::size_t>(s)];
  }
  RowMatrixXd out(total, path.cols());
  out.row(0) = path.row(0);
  long row = 1;
  for (Eigen::Index s = 0; s + 1 < path.rows(); ++s) {
    const Eigen::VectorXd q0 = path.row(s).transpose();
    const Eigen::VectorXd q1 = path.row(s + 1).transpose();
    for (long k = 1; k <= n[static_cast<std::size_t>(s)]; ++k) out.row(row++) = at(q0, q1, k, n[static_cast<std::size_t>(s)]).transpose();
  }
  return out;
}

JointPathCheck JointPathChecker::check(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                       const RowMatrixXd& path, const MotionContacts& contacts) const {
  check_path(path);
  require_size("scene's arm joints", arm_->dof(), scene.arm().dof());
  JointPathCheck r;
  for (Eigen::Index w = 0; w < path.rows(); ++w) {
    const Eigen::VectorXd q = path.row(w).transpose();
    if (arm_->within_limits(q)) continue;
    r.outcome = JointPathCheck::Outcome::kJointLimit;
    r.segment = static_cast<int>(w);
    r.q = q;
    for (int i = 0; i < arm_->dof(); ++i) {
      if (q(i) < arm_->lower()(i) - 1e-9 || q(i) > arm_->upper()(i) + 1e-9) {
        r.joint = i;
        break;
      }
    }
    return r;
  }
  ArmCollisionProbe probe(*arm_, contacts);
  const Eigen::VectorXd reach = joint_reach(contacts.grasped);
  const auto collides = [&](const Eigen::VectorXd& q, int segment, double fraction) {
    ++r.samples;
    const std::optional<Collision> c = scene.first_collision(base, q, probe);
    if (!c) return false;
    r.outcome = JointPathCheck::Outcome::kCollision;
    r.segment = segment;
    r.fraction = fraction;
    r.q = q;
    r.collision = *c;
    return true;
  };
  if (collides(path.row(0).transpose(), 0, 0.0)) return r;
  for (Eigen::Index s = 0; s + 1 < path.rows(); ++s) {
    const Eigen::VectorXd q0 = path.row(s).transpose();
    const Eigen::VectorXd q1 = path.row(s + 1).transpose();
    const long n = intervals(reach, q0, q1);
    for (long k = 1; k <= n; ++k) {
      if (collides(at(q0, q1, k, n), static_cast<int>(s), static_cast<double>(k) / static_cast<double>(n))) return r;
    }
  }
  return r;
}

std::vector<JointPathCheck> JointPathChecker::check_batch(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                                          const std::vector<RowMatrixXd>& paths,
                                                          const MotionContacts& contacts, int threads) const {
  for (const RowMatrixXd& p : paths) check_path(p);  // bad input throws here, not on a worker
  if (contacts.grasped) contacts.grasped->check();
  std::vector<JointPathCheck> out(paths.size());
  const long n = static_cast<long>(paths.size());
  parallel_chunks(n, worker_count(n, threads), [&](int, long begin, long end) {
    for (long i = begin; i < end; ++i) {
      out[static_cast<std::size_t>(i)] = check(scene, base, paths[static_cast<std::size_t>(i)], contacts);
    }
  });
  return out;
}

bool JointPathChecker::segment_is_free(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                       ArmCollisionProbe& probe, const Eigen::VectorXd& reach,
                                       const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const {
  const long n = intervals(reach, q0, q1);
  if (scene.first_collision(base, q1, probe)) return false;
  // Every k in 1 .. n-1 is odd * 2^j for one j: strides from coarse to fine visit each once.
  long stride = 1;
  while (stride * 2 < n) stride *= 2;
  for (; stride >= 1; stride /= 2) {
    for (long k = stride; k < n; k += 2 * stride) {
      if (scene.first_collision(base, at(q0, q1, k, n), probe)) return false;
    }
  }
  return true;
}

double JointPathChecker::free_fraction(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                       ArmCollisionProbe& probe, const Eigen::VectorXd& reach,
                                       const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const {
  const long n = intervals(reach, q0, q1);
  for (long k = 1; k <= n; ++k) {
    if (scene.first_collision(base, at(q0, q1, k, n), probe)) {
      return static_cast<double>(k - 1) / static_cast<double>(n);
    }
  }
  return 1.0;
}

std::string JointPathChecker::part_name(const Collision& c) const {
  if (c.part == Collision::kGraspedPart) return "grasped module " + std::to_string(c.grasped_tag);
  return "link " + arm_->segment_name(arm_->capsule_segments().at(static_cast<std::size_t>(c.part)));
}

std::string JointPathChecker::obstacle_name(const Collision& c) const {
  switch (c.obstacle) {
    case Collision::Obstacle::kBox:
      return c.tag == kNoTag ? "box " + std::to_string(c.box_id) : "module " + std::to_string(c.tag);
    case Collision::Obstacle::kServicerBody:
      return "servicer body";
    case Collision::Obstacle::kLink:
      return "link " + arm_->segment_name(arm_->capsule_segments().at(static_cast<std::size_t>(c.link)));
  }
  return "?";
}

std::string JointPathChecker::describe(const JointPathCheck& r) const {
  switch (r.outcome) {
    case JointPathCheck::Outcome::kFree:
      return "free (" + std::to_string(r.samples) + " samples)";
    case JointPathCheck::Outcome::kJointLimit:
      return "joint " + arm_->segment_name(r.joint) + " beyond its limits at waypoint " + std::to_string(r.segment);
    case JointPathCheck::Outcome::kCollision: {
      char where[64];
      std::snprintf(where, sizeof where, " on segment %d at %.0f%%", r.segment, 100.0 * r.fraction);
      return part_name(r.collision) + " hits " + obstacle_name(r.collision) + where;
    }
  }
  return "?";
}

}  // namespace kin_core
