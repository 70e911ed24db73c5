#include "kin_core/elbow_swivel_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <kdl/frames.hpp>
#include <utility>

#include "kin_core/split_mix64.hpp"

namespace kin_core {
namespace {

constexpr double kExact = 1e-9;   // geometry that must hold exactly (metres)
constexpr double kMargin = 1e-4;  // an overlap must be this deep to count (FCL's GJK tolerance)
// How far the wrist of a configuration IK accepts may lie from the target's wrist: IK takes
// 1e-5 m and 1e-4 rad, and the wrist is 0.2 m from the gripper frame; this is more than both.
constexpr double kWristTolerance = 1e-4;
constexpr double kMinSwivelRadius = 1e-3;  // nearer full stretch the circle moves too much
constexpr int kElbowJoint = 3;    // of the seven: shoulder 0-2, elbow 3, wrist 4-6

// The elbow point: the origin of the elbow joint, base frame.
Eigen::Vector3d elbow_point(const ArmModel& arm, const Eigen::VectorXd& q) {
  KDL::Frame f = KDL::Frame::Identity();
  for (int i = 0; i < kElbowJoint; ++i) f = f * arm.chain().getSegment(static_cast<unsigned int>(i)).pose(q(i));
  return {f.p.x(), f.p.y(), f.p.z()};
}

// Where `p` lies on the line from `from` to `to` (0 at from, 1 at to), or NaN if off it.
double along(const Eigen::Vector3d& p, const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const Eigen::Vector3d d = to - from;
  const double t = (p - from).dot(d) / d.squaredNorm();
  return (p - (from + t * d)).norm() < kExact ? t : std::nan("");
}

bool same(double a, double b) { return std::abs(a - b) < kExact; }

}  // namespace

// A capsule between its link's two ends (0 <= t <= 1): only then does none of its points move
// farther than the elbow does, which is what the slack in always_collides() assumes.
bool ElbowSwivelCheck::inside(const LineCapsule& c) {
  const auto in = [](double t) { return !std::isnan(t) && t >= -kExact && t <= 1 + kExact; };
  return in(c.t0) && in(c.t1);
}

namespace {

// True when the capsule a-b of radius `r` overlaps a box (other than boxes tagged `skip`) by
// more than kMargin: some point of the axis lies within r - kMargin of the box, so the
// sphere of that radius there, which the capsule holds, overlaps it.
bool capsule_hits(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                  const std::vector<CollisionScene::Bounds>& boxes, int skip) {
  const double reach = r - kMargin;
  if (reach <= 0.0) return false;
  Eigen::AlignedBox3d near(a.cwiseMin(b), a.cwiseMax(b));
  near.min().array() -= reach;
  near.max().array() += reach;
  for (const CollisionScene::Bounds& box : boxes) {
    if (skip != kNoTag && box.tag == skip) continue;
    if (!near.intersects(box.box)) continue;
    if (segment_box_distance2(a, b, box.box) < reach * reach) return true;
  }
  return false;
}

}  // namespace

// Along the segment the distance to a box is convex and quadratic between the points where a
// coordinate crosses one of the box's face planes, so the least is at one of those points, an
// end, or the vertex of a piece.
double segment_box_distance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::AlignedBox3d& box) {
  const Eigen::Vector3d d = b - a;
  std::array<double, 8> cuts{0.0, 1.0};
  std::size_t n = 2;
  for (int i = 0; i < 3; ++i) {
    if (d(i) == 0.0) continue;
    for (const double plane : {box.min()(i), box.max()(i)}) {
      const double t = (plane - a(i)) / d(i);
      if (t > 0.0 && t < 1.0) cuts[n++] = t;
    }
  }
  for (std::size_t i = 1; i < n; ++i) {  // at most eight: an insertion sort
    for (std::size_t j = i; j > 0 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  }
  double best = box.squaredExteriorDistance(a);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    // On this piece each coordinate stays below, inside or above the box: the distance is
    // the sum of (c + e t)^2 over the axes outside, least at t = -sum(c e) / sum(e e).
    const Eigen::Vector3d mid = a + d * (0.5 * (cuts[k] + cuts[k + 1]));
    double ce = 0.0;
    double ee = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (mid(i) < box.min()(i)) {
        ce += (a(i) - box.min()(i)) * d(i);
        ee += d(i) * d(i);
      } else if (mid(i) > box.max()(i)) {
        ce += (a(i) - box.max()(i)) * d(i);
        ee += d(i) * d(i);
      }
    }
    const double t = ee > 0.0 ? std::clamp(-ce / ee, cuts[k], cuts[k + 1]) : cuts[k];
    best = std::min({best, box.squaredExteriorDistance(a + d * t), box.squaredExteriorDistance(a + d * cuts[k + 1])});
  }
  return best;
}

ElbowSwivelCheck::ElbowSwivelCheck(std::shared_ptr<const ArmModel> arm, int samples)
    : arm_(std::move(arm)), samples_(std::max(8, samples)) {
  classify();
}

void ElbowSwivelCheck::classify() {
  const ArmModel& arm = *arm_;
  if (!arm.has_spherical_shoulder_and_wrist() || arm.dof() != 7) return;
  // Where each capsule sits is read off a few configurations: a capsule must keep its place
  // (on the base, on the gripper, or at fixed fractions of the upper arm or forearm) in all.
  std::vector<Eigen::VectorXd> qs{Eigen::VectorXd::Zero(7)};
  SplitMix64 rng(5);
  for (int n = 0; n < 6; ++n) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q(i) = rng.uniform(arm.lower()(i), arm.upper()(i));
    qs.push_back(q);
  }
  const Eigen::Vector3d& s = arm.shoulder();
  std::vector<Eigen::Isometry3d> tool;
  std::vector<Eigen::Vector3d> elbow;
  std::vector<Eigen::Vector3d> wrist;
  std::vector<std::vector<LinkCapsule>> caps;
  for (const Eigen::VectorXd& q : qs) {
    tool.push_back(arm.forward(q));
    elbow.push_back(elbow_point(arm, q));
    wrist.push_back(tool.back() * arm.wrist_in_tool());
    caps.push_back(arm.capsules(q));
  }
  upper_length_ = (elbow[0] - s).norm();
  fore_length_ = (wrist[0] - elbow[0]).norm();
  if (upper_length_ < kExact || fore_length_ < kExact) return;
  for (std::size_t k = 1; k < qs.size(); ++k) {
    if (!same((elbow[k] - s).norm(), upper_length_) || !same((wrist[k] - elbow[k]).norm(), fore_length_)) return;
  }
  const std::size_t count = caps[0].size();
  for (std::size_t i = 0; i < count; ++i) {
    const bool is_tool = i + 1 == count;
    bool on_base = true;
    bool on_gripper = true;
    LineCapsule up{along(caps[0][i].a, s, elbow[0]), along(caps[0][i].b, s, elbow[0]), caps[0][i].radius};
    LineCapsule fo{along(caps[0][i].a, elbow[0], wrist[0]), along(caps[0][i].b, elbow[0], wrist[0]),
                   caps[0][i].radius};
    const Eigen::Vector3d ga = tool[0].inverse() * caps[0][i].a;
    const Eigen::Vector3d gb = tool[0].inverse() * caps[0][i].b;
    for (std::size_t k = 1; k < qs.size(); ++k) {
      const LinkCapsule& c = caps[k][i];
      on_base &= (c.a - caps[0][i].a).norm() < kExact && (c.b - caps[0][i].b).norm() < kExact;
      on_gripper &= (tool[k].inverse() * c.a - ga).norm() < kExact && (tool[k].inverse() * c.b - gb).norm() < kExact;
      up.t0 = same(along(c.a, s, elbow[k]), up.t0) ? up.t0 : std::nan("");
      up.t1 = same(along(c.b, s, elbow[k]), up.t1) ? up.t1 : std::nan("");
      fo.t0 = same(along(c.a, elbow[k], wrist[k]), fo.t0) ? fo.t0 : std::nan("");
      fo.t1 = same(along(c.b, elbow[k], wrist[k]), fo.t1) ? fo.t1 : std::nan("");
    }
    if (on_base) {
      on_base_.push_back({caps[0][i].a, caps[0][i].b, caps[0][i].radius, is_tool});
    } else if (on_gripper) {
      on_gripper_.push_back({ga, gb, caps[0][i].radius, is_tool});
    } else if (!is_tool && inside(up)) {
      upper_.push_back(up);
    } else if (!is_tool && inside(fo)) {
      fore_.push_back(fo);
    } else {
      return;  // a link that moves some other way: no proof for this arm
    }
  }
  for (const LineCapsule& c : upper_) widest_ = std::max(widest_, c.radius);
  for (const LineCapsule& c : fore_) widest_ = std::max(widest_, c.radius);
  applies_ = true;
}

bool ElbowSwivelCheck::always_collides(const CollisionScene& scene, const Eigen::Isometry3d& base,
                                       const Eigen::Isometry3d& target, int grasped_tag) const {
  return applies_ && always_collides(scene.bounds(), base, target, grasped_tag);
}

bool ElbowSwivelCheck::always_collides(const std::vector<CollisionScene::Bounds>& boxes,
                                       const Eigen::Isometry3d& base, const Eigen::Isometry3d& target,
                                       int grasped_tag) const {
  if (!applies_ || boxes.empty()) return false;
  const Eigen::Isometry3d gripper = base * target;
  for (const FixedCapsule& c : on_base_) {
    if (capsule_hits(base * c.a, base * c.b, c.radius, boxes, c.is_tool ? grasped_tag : kNoTag)) return true;
  }
  for (const FixedCapsule& c : on_gripper_) {
    if (capsule_hits(gripper * c.a, gripper * c.b, c.radius, boxes, c.is_tool ? grasped_tag : kNoTag)) return true;
  }
  // The swivel circle: the elbow lies upper_length_ from the shoulder and fore_length_ from
  // the wrist, so on the circle where those two spheres meet.
  const Eigen::Vector3d s = base * arm_->shoulder();
  const Eigen::Vector3d w = gripper * arm_->wrist_in_tool();
  const double d = (w - s).norm();
  if (d < kExact) return false;
  const double a = (d * d + upper_length_ * upper_length_ - fore_length_ * fore_length_) / (2 * d);
  const double rho2 = upper_length_ * upper_length_ - a * a;
  if (rho2 < kMinSwivelRadius * kMinSwivelRadius) return false;  // (nearly) stretched: no proof
  const double rho = std::sqrt(rho2);
  const Eigen::Vector3d u = (w - s) / d;
  const Eigen::Vector3d centre = s + a * u;
  const Eigen::Vector3d v = u.unitOrthogonal();
  const Eigen::Vector3d v2 = u.cross(v);
  // Every elbow position is within this of a sample, and so is every point of the two links:
  // the step between samples, plus how far the circle moves for a wrist IK would accept
  // (its centre by about that much, its radius by a / rho times that).
  const double slack = 2 * rho * std::sin(M_PI / (2 * samples_)) + kWristTolerance * (2 + std::abs(a) / rho);
  // Every sampled link lies within its radius of the hull of the shoulder, the wrist and the
  // circle, so only boxes that meet that hull's bounds grown by the largest radius can be hit:
  // the samples look at those alone (on a large client, a fraction of the scene).
  const Eigen::Vector3d spread = rho * (Eigen::Vector3d::Ones() - u.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  Eigen::AlignedBox3d swept(s);
  swept.extend(w).extend(Eigen::Vector3d(centre - spread)).extend(Eigen::Vector3d(centre + spread));
  swept.min().array() -= widest_;
  swept.max().array() += widest_;
  std::vector<CollisionScene::Bounds> near;
  for (const CollisionScene::Bounds& box : boxes) {
    if (swept.intersects(box.box)) near.push_back(box);
  }
  for (int j = 0; j < samples_; ++j) {
    const double phi = 2 * M_PI * j / samples_;
    const Eigen::Vector3d e = centre + rho * (std::cos(phi) * v + std::sin(phi) * v2);
    bool hit = false;
    for (const LineCapsule& c : upper_) {
      hit = hit || capsule_hits(s + c.t0 * (e - s), s + c.t1 * (e - s), c.radius - slack, near, kNoTag);
    }
    for (const LineCapsule& c : fore_) {
      hit = hit || capsule_hits(e + c.t0 * (w - e), e + c.t1 * (w - e), c.radius - slack, near, kNoTag);
    }
    if (!hit) return false;  // this elbow position may be free: IK must decide
  }
  return true;
}

}  // namespace kin_core
