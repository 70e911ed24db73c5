#include "kin_core/arm_model.hpp"

#include <cmath>
#include <limits>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

#include "kin_core/errors.hpp"
#include "kin_core/kdl_eigen.hpp"

namespace kin_core {
namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void fail(const std::string& field, const std::string& why) {
  throw InputError(field + ": " + why);
}

void validate(const ArmDescription& d) {
  if (d.segments.empty()) fail("segments", "at least one revolute segment is required");
  for (std::size_t i = 0; i < d.segments.size(); ++i) {
    const SegmentDescription& s = d.segments[i];
    const std::string at = "segments[" + std::to_string(i) + "]";
    // A unit vector with a component of magnitude 1 has all others zero.
    if (!finite(s.axis) || std::abs(s.axis.norm() - 1.0) > 1e-9 ||
        std::abs(s.axis.cwiseAbs().maxCoeff() - 1.0) > 1e-9) {
      fail(at + ".axis", "must be one of +-x, +-y, +-z ([1,0,0], [0,-1,0], ...)");
    }
    if (!std::isfinite(s.lower) || !std::isfinite(s.upper) || s.lower >= s.upper) {
      fail(at + ".lower/upper", "limits must be finite with lower < upper");
    }
    if (s.lower < -2 * M_PI || s.upper > 2 * M_PI) fail(at + ".lower/upper", "limits beyond +-360 deg");
    if (!finite(s.translation)) fail(at + ".translation", "must be finite");
    if (!std::isfinite(s.radius) || s.radius < 0) fail(at + ".radius", "must be >= 0");
  }
  if (!finite(d.tool.translation)) fail("tool.translation", "must be finite");
  if (!std::isfinite(d.tool.radius) || d.tool.radius < 0) fail("tool.radius", "must be >= 0");
  if (!finite(d.servicer_body.size) || (d.servicer_body.size.array() <= 0).any()) {
    fail("servicer_body.size", "must be three positive lengths");
  }
  if (!finite(d.servicer_body.center)) fail("servicer_body.center", "must be finite");
}

KDL::Vector kdl_vector(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

// A joint about a coordinate axis. KDL's RotX/RotY/RotZ joints compute their pose without the
// mutable cache that RotAxis joints keep, so one chain can be read from many threads.
KDL::Joint axis_joint(const std::string& name, const Eigen::Vector3d& axis) {
  Eigen::Index i = 0;
  axis.cwiseAbs().maxCoeff(&i);
  const KDL::Joint::JointType types[3] = {KDL::Joint::RotX, KDL::Joint::RotY, KDL::Joint::RotZ};
  return KDL::Joint(name, types[i], axis(i) > 0 ? 1.0 : -1.0);
}

}  // namespace

ArmModel::ArmModel(ArmDescription description) : description_(std::move(description)) {
  validate(description_);
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  for (int i = 0; i < n; ++i) {
    const SegmentDescription& s = description_.segments[i];
    chain_.addSegment(KDL::Segment(s.name, axis_joint(s.name, s.axis), KDL::Frame(kdl_vector(s.translation))));
    lower_(i) = s.lower;
    upper_(i) = s.upper;
    reach_ += s.translation.norm();
  }
  chain_.addSegment(KDL::Segment(description_.tool.name, KDL::Joint(KDL::Joint::None),
                                 KDL::Frame(kdl_vector(description_.tool.translation))));
  reach_ += description_.tool.translation.norm();
  for (int i = 0; i <= n; ++i) {
    const bool tool = i == n;
    const double radius = tool ? description_.tool.radius : description_.segments[i].radius;
    const Eigen::Vector3d& t = tool ? description_.tool.translation : description_.segments[i].translation;
    if (radius > 0.0 && t.norm() > 1e-9) capsule_segments_.push_back(i);
  }
  prepare_wrist_test();
}

const std::string& ArmModel::segment_name(int i) const {
  if (i < 0 || i > dof()) throw InputError("segment index: expected 0.." + std::to_string(dof()) + ", got " + std::to_string(i));
  return i == dof() ? description_.tool.name : description_.segments[static_cast<std::size_t>(i)].name;
}

namespace {

// Joint origins and axes (base frame) at configuration q: joint i sits at the start of segment i.
void joint_lines(const KDL::Chain& chain, int dof, const Eigen::VectorXd& q, std::vector<Eigen::Vector3d>& origin,
                 std::vector<Eigen::Vector3d>& axis) {
  KDL::Frame f = KDL::Frame::Identity();
  origin.clear();
  axis.clear();
  for (int i = 0; i < dof; ++i) {
    const KDL::Segment& seg = chain.getSegment(static_cast<unsigned int>(i));
    const KDL::Vector a = f.M * seg.getJoint().JointAxis();
    origin.emplace_back(f.p.x(), f.p.y(), f.p.z());
    axis.emplace_back(a.x(), a.y(), a.z());
    f = f * seg.pose(q(i));
  }
}

bool line_passes_through(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis, const Eigen::Vector3d& p) {
  return ((p - origin).cross(axis.normalized())).norm() < 1e-9;
}

}  // namespace

void ArmModel::prepare_wrist_test() {
  const int n = dof();
  if (n < 6) return;
  std::vector<Eigen::Vector3d> origin;
  std::vector<Eigen::Vector3d> axis;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  joint_lines(chain_, n, zero, origin, axis);
  const Eigen::Vector3d shoulder = origin[1];
  const Eigen::Vector3d wrist = origin[static_cast<std::size_t>(n - 2)];
  for (int i : {0, 1, 2}) {
    if (!line_passes_through(origin[static_cast<std::size_t>(i)], axis[static_cast<std::size_t>(i)], shoulder)) return;
  }
  for (int i : {n - 3, n - 2, n - 1}) {
    if (!line_passes_through(origin[static_cast<std::size_t>(i)], axis[static_cast<std::size_t>(i)], wrist)) return;
  }
  // Only the joints between shoulder and wrist (3 .. n-4) change their distance: sample them.
  if (n != 7) return;  // one elbow joint: the distance is a function of q(3) alone
  const Eigen::Isometry3d tool0 = forward(zero);
  wrist_in_tool_ = tool0.inverse() * wrist;
  shoulder_ = shoulder;
  wrist_min_ = std::numeric_limits<double>::infinity();
  wrist_max_ = 0.0;
  const int samples = 4000;
  for (int k = 0; k <= samples; ++k) {
    Eigen::VectorXd q = zero;
    q(3) = lower_(3) + (upper_(3) - lower_(3)) * k / samples;
    joint_lines(chain_, n, q, origin, axis);
    const double d = (origin[static_cast<std::size_t>(n - 2)] - origin[1]).norm();
    wrist_min_ = std::min(wrist_min_, d);
    wrist_max_ = std::max(wrist_max_, d);
  }
  // Sampling can miss the extremes by a hair: widen by the largest step the sampling allows.
  const double slack = 1e-6 + (upper_(3) - lower_(3)) / samples * reach_;
  wrist_min_ = std::max(0.0, wrist_min_ - slack);
  wrist_max_ += slack;
  has_wrist_test_ = true;
}

bool ArmModel::may_reach(const Eigen::Isometry3d& target) const {
  if (!has_wrist_test_) return true;
  const double d = (target * wrist_in_tool_ - shoulder_).norm();
  return d >= wrist_min_ && d <= wrist_max_;
}

void ArmModel::check_joints(const Eigen::VectorXd& q) const {
  require_size("joint vector length", dof(), q.size());
  if (!q.allFinite()) throw InputError("joint vector: every entry must be finite (got NaN or inf)");
}

bool ArmModel::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  return ((q.array() >= lower_.array() - tolerance) && (q.array() <= upper_.array() + tolerance)).all();
}

Eigen::Isometry3d ArmModel::forward(const Eigen::VectorXd& q) const {
  check_joints(q);
  KDL::Frame f = KDL::Frame::Identity();
  const unsigned int n = chain_.getNrOfSegments();
  for (unsigned int i = 0; i < n; ++i) {
    const double qi = i < static_cast<unsigned int>(dof()) ? q(i) : 0.0;
    f = f * chain_.getSegment(i).pose(qi);
  }
  return to_eigen(f);
}

std::vector<LinkCapsule> ArmModel::capsules(const Eigen::VectorXd& q) const {
  Eigen::Isometry3d unused;
  return capsules(q, unused);
}

std::vector<LinkCapsule> ArmModel::capsules(const Eigen::VectorXd& q, Eigen::Isometry3d& gripper) const {
  check_joints(q);
  std::vector<LinkCapsule> out;
  out.reserve(capsule_segments_.size());
  KDL::Frame f = KDL::Frame::Identity();
  const unsigned int n = chain_.getNrOfSegments();
  auto next = capsule_segments_.begin();
  for (unsigned int i = 0; i < n; ++i) {
    const double qi = i < static_cast<unsigned int>(dof()) ? q(i) : 0.0;
    const KDL::Vector a = f.p;
    f = f * chain_.getSegment(i).pose(qi);
    if (next == capsule_segments_.end() || static_cast<int>(i) != *next) continue;
    const double radius = i < static_cast<unsigned int>(dof()) ? description_.segments[i].radius
                                                               : description_.tool.radius;
    out.push_back({Eigen::Vector3d(a.x(), a.y(), a.z()), Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z()), radius});
    ++next;
  }
  gripper = to_eigen(f);
  return out;
}

}  // namespace kin_core
