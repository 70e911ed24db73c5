// ElbowSwivelTurn: a turned configuration keeps the gripper frame and moves the elbow round
// the shoulder-wrist line by the angle asked; it stands aside for arms of another shape.
#include <cmath>

#include "check.hpp"
#include "kin_core/elbow_swivel_turn.hpp"

using namespace kin_core;
using check::random_q;

// The elbow point: where the upper arm (segments up to the elbow joint) ends.
static Eigen::Vector3d elbow_point(const ArmModel& arm, const Eigen::VectorXd& q) {
  KDL::Frame f = KDL::Frame::Identity();
  for (unsigned int i = 0; i < 3; ++i) f = f * arm.chain().getSegment(i).pose(q(i));
  return {f.p.x(), f.p.y(), f.p.z()};
}

TEST(a_turn_keeps_the_gripper_and_turns_the_elbow) {
  auto arm = std::make_shared<const ArmModel>(check::lwr4());
  ElbowSwivelTurn turn(arm);
  CHECK(turn.applies());
  SplitMix64 rng(3);
  int turned = 0;
  for (int n = 0; n < 500; ++n) {
    const Eigen::VectorXd q = random_q(*arm, rng);
    const double angle = rng.uniform(-M_PI, M_PI);
    const std::optional<Eigen::VectorXd> t = turn.turned(q, angle);
    if (!t) continue;  // a joint would leave its limits
    ++turned;
    CHECK(arm->within_limits(*t));
    const Eigen::Isometry3d a = arm->forward(q);
    const Eigen::Isometry3d b = arm->forward(*t);
    CHECK((a.matrix() - b.matrix()).norm() < 1e-9);
    // The elbow lies on the circle about the shoulder-wrist line, turned by `angle`.
    const Eigen::Vector3d s = arm->shoulder();
    const Eigen::Vector3d u = (a * arm->wrist_in_tool() - s).normalized();
    const Eigen::Vector3d e0 = elbow_point(*arm, q) - s;
    const Eigen::Vector3d e1 = elbow_point(*arm, *t) - s;
    const Eigen::Vector3d want = Eigen::AngleAxisd(angle, u) * e0;
    CHECK((e1 - want).norm() < 1e-9);
    CHECK(std::abs((*t)(3) - q(3)) < 1e-12);  // the elbow joint is kept
  }
  CHECK(turned > 100);  // the limits leave many turns possible
  // No turn at all gives the same configuration back.
  const Eigen::VectorXd q = random_q(*arm, rng);
  if (const std::optional<Eigen::VectorXd> same = turn.turned(q, 0.0)) CHECK(((*same) - q).norm() < 1e-9);
}

TEST(stands_aside_for_an_arm_of_another_shape) {
  ArmDescription six = check::lwr4();
  six.segments.pop_back();
  ElbowSwivelTurn turn(std::make_shared<const ArmModel>(six));
  CHECK(!turn.applies());
  CHECK(!turn.turned(Eigen::VectorXd::Zero(6), 1.0).has_value());
  ArmDescription tilted = check::lwr4();
  tilted.segments[0].axis = {1, 0, 0};  // a shoulder that does not turn about z first
  CHECK(!ElbowSwivelTurn(std::make_shared<const ArmModel>(tilted)).applies());
}

TEST_MAIN()
