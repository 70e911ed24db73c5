#include "kin_core/elbow_swivel_turn.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace kin_core {
namespace {

constexpr double kAxis = 1e-12;       // an axis must be exactly a coordinate axis
constexpr double kSingular = 1e-6;    // sin of the middle joint below this: no unique solution
constexpr int kShoulder = 0;          // joints 0-2
constexpr int kElbow = 3;
constexpr int kWrist = 4;             // joints 4-6

// +1 or -1 if `axis` is +-`unit`, else 0.
double sign_along(const Eigen::Vector3d& axis, const Eigen::Vector3d& unit) {
  if ((axis - unit).norm() < kAxis) return 1.0;
  if ((axis + unit).norm() < kAxis) return -1.0;
  return 0.0;
}

}  // namespace

ElbowSwivelTurn::ElbowSwivelTurn(std::shared_ptr<const ArmModel> arm) : arm_(std::move(arm)) {
  if (!arm_->has_spherical_shoulder_and_wrist() || arm_->dof() != 7) return;
  const auto& segments = arm_->description().segments;
  // Segments only translate after their joint, so each axis keeps its base-frame direction
  // at the zero configuration: the rotation of the first k joints is the product of theirs.
  for (int i = 0; i < 7; ++i) {
    if (i == kElbow) continue;
    const bool middle = i == kShoulder + 1 || i == kWrist + 1;
    signs_[static_cast<std::size_t>(i)] =
        sign_along(segments[static_cast<std::size_t>(i)].axis, middle ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ());
    if (signs_[static_cast<std::size_t>(i)] == 0.0) return;
  }
  applies_ = true;
}

Eigen::Matrix3d ElbowSwivelTurn::rotation(int joint, double value) const {
  const auto& axis = arm_->description().segments[static_cast<std::size_t>(joint)].axis;
  return Eigen::AngleAxisd(value, axis).toRotationMatrix();
}

// r = Rz(a) Ry(b) Rz(c) (ZYZ Euler angles): b = atan2(hypot(r02, r12), r22), a = atan2(r12, r02),
// c = atan2(r21, -r20); the other solution is (a + pi, -b, c + pi). Joint j turns by sign_j
// times its angle.
bool ElbowSwivelTurn::solve_triple(const Eigen::Matrix3d& r, int first, Eigen::VectorXd& q) const {
  const double sb = std::hypot(r(0, 2), r(1, 2));
  if (sb < kSingular) return false;
  const double b = std::atan2(sb, r(2, 2));
  const double a = std::atan2(r(1, 2), r(0, 2));
  const double c = std::atan2(r(2, 1), -r(2, 0));
  const std::array<std::array<double, 3>, 2> euler{{{a, b, c}, {a + M_PI, -b, c + M_PI}}};
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d chosen;
  for (const auto& e : euler) {
    Eigen::Vector3d v;
    bool within = true;
    for (int k = 0; k < 3 && within; ++k) {
      const int j = first + k;
      const double lo = arm_->lower()(j);
      const double hi = arm_->upper()(j);
      // The representative of the angle (mod 2 pi) within the limits nearest to q(j).
      double pick = std::numeric_limits<double>::quiet_NaN();
      const double base = std::remainder(signs_[static_cast<std::size_t>(j)] * e[static_cast<std::size_t>(k)], 2 * M_PI);
      for (int turn = -1; turn <= 1; ++turn) {
        const double value = base + 2 * M_PI * turn;
        if (value < lo || value > hi) continue;
        if (std::isnan(pick) || std::abs(value - q(j)) < std::abs(pick - q(j))) pick = value;
      }
      within = !std::isnan(pick);
      v(k) = pick;
    }
    if (!within) continue;
    const double distance = (v - q.segment<3>(first)).norm();
    if (distance < best) {
      best = distance;
      chosen = v;
    }
  }
  if (!std::isfinite(best)) return false;
  q.segment<3>(first) = chosen;
  return true;
}

std::optional<Eigen::VectorXd> ElbowSwivelTurn::turned(const Eigen::VectorXd& q, double angle) const {
  if (!applies_) return std::nullopt;
  arm_->check_joints(q);
  const Eigen::Vector3d wrist = arm_->forward(q) * arm_->wrist_in_tool();
  const Eigen::Vector3d line = wrist - arm_->shoulder();
  if (line.norm() < kSingular) return std::nullopt;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(angle, line.normalized()).toRotationMatrix();
  // Rotations of the shoulder (joints 0-2), up to the wrist (0-3) and of the wrist (4-6).
  Eigen::Matrix3d shoulder = Eigen::Matrix3d::Identity();
  for (int j = kShoulder; j < kElbow; ++j) shoulder = shoulder * rotation(j, q(j));
  const Eigen::Matrix3d upper = shoulder * rotation(kElbow, q(kElbow));
  Eigen::Matrix3d wrist_turns = Eigen::Matrix3d::Identity();
  for (int j = kWrist; j < 7; ++j) wrist_turns = wrist_turns * rotation(j, q(j));
  // Turning everything from the shoulder to the wrist about the line through both keeps the
  // wrist point; the wrist joints then undo the turn for the gripper.
  Eigen::VectorXd out = q;
  const Eigen::Matrix3d zyz_shoulder = turn * shoulder;
  const Eigen::Matrix3d zyz_wrist = upper.transpose() * turn.transpose() * upper * wrist_turns;
  if (!solve_triple(zyz_shoulder, kShoulder, out) || !solve_triple(zyz_wrist, kWrist, out)) return std::nullopt;
  return out;
}

}  // namespace kin_core
