#include "kin_core/joint_path_checker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <kdl/segment.hpp>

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

// The point at t of the segment q0 -> q1 (at 1, q1 itself, not q0 + (q1 - q0)).
Eigen::VectorXd at(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, double t) {
  if (t >= 1.0) return q1;
  return q0 + t * (q1 - q0);
}

// Distance of p from the line through o along the unit vector w.
double from_axis(const Eigen::Vector3d& p, const Eigen::Vector3d& o, const Eigen::Vector3d& w) {
  return (p - o).cross(w).norm();
}

// Global travel bound (metres) per chunk of a segment: the local bound is taken afresh at the
// start of each chunk, so its slack (what the joints after i can move a point) stays small.
constexpr double kChunkSteps = 10.0;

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

Eigen::VectorXd JointPathChecker::axis_distances(const Eigen::VectorXd& q,
                                                const std::optional<GraspedModule>& grasped) const {
  const int n = arm_->dof();
  const KDL::Chain& chain = arm_->chain();
  // origin[k]: the frame before segment k (k = 0 .. n, the tool is segment n); origin[n + 1]:
  // the gripper point. Joint i sits at origin[i] about axis[i].
  std::vector<Eigen::Vector3d> origin(static_cast<std::size_t>(n + 2));
  std::vector<Eigen::Vector3d> axis(static_cast<std::size_t>(n));
  KDL::Frame f = KDL::Frame::Identity();
  for (int k = 0; k <= n; ++k) {
    const KDL::Segment& seg = chain.getSegment(static_cast<unsigned int>(k));
    origin[static_cast<std::size_t>(k)] = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
    if (k < n) {
      const KDL::Vector w = f.M * seg.getJoint().JointAxis();
      axis[static_cast<std::size_t>(k)] = Eigen::Vector3d(w.x(), w.y(), w.z()).normalized();
    }
    f = f * seg.pose(k < n ? q(k) : 0.0);
  }
  origin[static_cast<std::size_t>(n + 1)] = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  std::vector<Eigen::Vector3d> corners;
  if (grasped) {
    Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) tip.linear()(r, c) = f.M(r, c);
    }
    tip.translation() = origin[static_cast<std::size_t>(n + 1)];
    const Eigen::Isometry3d box = tip * grasped->pose_in_tool;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d sign((corner & 4) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 1) ? 1 : -1);
      corners.push_back(box * (0.5 * sign.cwiseProduct(grasped->size)));
    }
  }
  const ArmDescription& d = arm_->description();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& o = origin[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& w = axis[static_cast<std::size_t>(i)];
    for (const int s : arm_->capsule_segments()) {
      if (s < i) continue;
      const double radius = s == n ? d.tool.radius : d.segments[static_cast<std::size_t>(s)].radius;
      const double ends = std::max(from_axis(origin[static_cast<std::size_t>(s)], o, w),
                                   from_axis(origin[static_cast<std::size_t>(s + 1)], o, w));
      out(i) = std::max(out(i), ends + radius);
    }
    for (const Eigen::Vector3d& c : corners) out(i) = std::max(out(i), from_axis(c, o, w));
  }
  return out;
}

std::vector<double> JointPathChecker::sample_times(const Eigen::VectorXd& reach,
                                                   const std::optional<GraspedModule>& grasped,
                                                   const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const {
  const Eigen::VectorXd delta = (q1 - q0).cwiseAbs();
  const double global = reach.dot(delta);
  const long chunks = std::max(1L, static_cast<long>(std::ceil(global / (kChunkSteps * max_step_))));
  const Eigen::VectorXd step = delta / static_cast<double>(chunks);  // |dq| over one chunk
  // slack(i): sum_{j > i} R_j |dq_j| over one chunk.
  const int n = arm_->dof();
  Eigen::VectorXd slack = Eigen::VectorXd::Zero(n);
  for (int i = n - 2; i >= 0; --i) slack(i) = slack(i + 1) + reach(i + 1) * step(i + 1);
  std::vector<double> out;
  for (long c = 0; c < chunks; ++c) {
    const double t0 = static_cast<double>(c) / static_cast<double>(chunks);
    const Eigen::VectorXd local = reach.cwiseMin(axis_distances(at(q0, q1, t0), grasped) + slack);
    const long k = std::max(1L, static_cast<long>(std::ceil(local.dot(step) / max_step_)));
    for (long m = 1; m <= k; ++m) {
      out.push_back(m == k && c + 1 == chunks ? 1.0
                                              : (static_cast<double>(c) + static_cast<double>(m) / static_cast<double>(k)) /
                                                    static_cast<double>(chunks));
    }
  }
  return out;
}

void JointPathChecker::check_path(const RowMatrixXd& path) const {
  if (path.rows() < 1) throw InputError("path: expected at least one waypoint, got none");
  require_size("path columns (joints)", arm_->dof(), path.cols());
  if (!path.allFinite()) throw InputError("path: every entry must be finite (got NaN or inf)");
}

RowMatrixXd JointPathChecker::samples(const RowMatrixXd& path, const std::optional<GraspedModule>& grasped) const {
  check_path(path);
  const Eigen::VectorXd reach = joint_reach(grasped);
  std::vector<Eigen::VectorXd> out{path.row(0).transpose()};
  for (Eigen::Index s = 0; s + 1 < path.rows(); ++s) {
    const Eigen::VectorXd q0 = path.row(s).transpose();
    const Eigen::VectorXd q1 = path.row(s + 1).transpose();
    for (const double t : sample_times(reach, grasped, q0, q1)) out.push_back(at(q0, q1, t));
  }
  RowMatrixXd rows(static_cast<Eigen::Index>(out.size()), path.cols());
  for (std::size_t i = 0; i < out.size(); ++i) rows.row(static_cast<Eigen::Index>(i)) = out[i].transpose();
  return rows;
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
    for (const double t : sample_times(reach, contacts.grasped, q0, q1)) {
      if (collides(at(q0, q1, t), static_cast<int>(s), t)) return r;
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
  const std::vector<double> times = sample_times(reach, probe.contacts().grasped, q0, q1);
  const long n = static_cast<long>(times.size());
  if (scene.first_collision(base, q1, probe)) return false;
  // Samples 1 .. n-1 (index k - 1): every k is odd * 2^j for one j, so strides from coarse to
  // fine visit each once.
  long stride = 1;
  while (stride * 2 < n) stride *= 2;
  for (; stride >= 1; stride /= 2) {
    for (long k = stride; k < n; k += 2 * stride) {
      if (scene.first_collision(base, at(q0, q1, times[static_cast<std::size_t>(k - 1)]), probe)) return false;
    }
  }
  return true;
}

double JointPathChecker::free_fraction(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                       ArmCollisionProbe& probe, const Eigen::VectorXd& reach,
                                       const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const {
  double last_free = 0.0;
  for (const double t : sample_times(reach, probe.contacts().grasped, q0, q1)) {
    if (scene.first_collision(base, at(q0, q1, t), probe)) return last_free;
    last_free = t;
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
