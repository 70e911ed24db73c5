// IkSolverPosLmaJl: round trips, limits respected, unreachable targets, determinism.
#include "check.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"
#include "kin_core/split_mix64.hpp"

using namespace kin_core;

static std::shared_ptr<const ArmModel> arm() { return std::make_shared<const ArmModel>(check::lwr4()); }

using check::random_q;

// A configuration well inside the LWR's limits, away from singularities.
static Eigen::VectorXd within_limits_q() {
  Eigen::VectorXd q(7);
  q << 0.3, -0.5, 0.2, 1.1, -0.4, 0.7, 0.1;
  return q;
}

TEST(round_trips_reach_the_target_within_limits) {
  auto a = arm();
  IkSolverPosLmaJl ik(a);
  SplitMix64 rng(7);
  int ok = 0;
  for (int n = 0; n < 300; ++n) {
    const Eigen::Isometry3d target = a->forward(random_q(*a, rng));
    const IkResult r = ik.solve(target, Eigen::VectorXd::Zero(7));
    if (!r.success) continue;
    ++ok;
    CHECK(a->within_limits(r.q));
    const Eigen::Isometry3d reached = a->forward(r.q);
    CHECK((reached.translation() - target.translation()).norm() <= 1e-5);
    CHECK(Eigen::AngleAxisd(target.linear().transpose() * reached.linear()).angle() <= 1e-4);
  }
  CHECK(ok >= 299);
}

TEST(seed_at_the_solution_returns_it) {
  auto a = arm();
  IkSolverPosLmaJl ik(a);
  const Eigen::VectorXd q = within_limits_q();
  const IkResult r = ik.solve(a->forward(q), q);
  CHECK(r.success);
  CHECK(r.attempts == 1);
  CHECK((r.q - q).norm() < 1e-6);
}

TEST(a_seed_within_the_tolerances_is_returned_untouched) {
  // The workspace model's configurations already meet the tolerances; LMA is not run on them.
  auto a = arm();
  IkSolverPosLmaJl ik(a);
  const Eigen::VectorXd q = within_limits_q();
  Eigen::VectorXd near = q;
  near(6) += 5e-5;  // the last joint turns the tool about its axis: a rotation error of 5e-5 rad
  const IkResult kept = ik.solve(a->forward(q), near);
  CHECK(kept.success);
  CHECK(kept.q == near);
  Eigen::VectorXd off = q;
  off(6) += 5e-4;  // beyond eps_rotation (1e-4): refined
  const IkResult refined = ik.solve(a->forward(q), off);
  CHECK(refined.success);
  CHECK(refined.q != off);
  CHECK(refined.rotation_error <= 1e-4);
}

TEST(a_seed_beyond_the_limits_is_never_returned_as_is) {
  auto a = arm();
  IkSolverPosLmaJl ik(a);
  const Eigen::VectorXd q = within_limits_q();
  Eigen::VectorXd beyond = q;
  beyond(0) += 2 * M_PI;  // the same pose, outside joint 0's limits
  CHECK(!a->within_limits(beyond));
  const IkResult r = ik.solve(a->forward(q), beyond);
  CHECK(r.success);
  CHECK(a->within_limits(r.q));
}

TEST(far_target_is_unreachable) {
  auto a = arm();
  IkOptions o;
  o.max_restarts = 5;
  IkSolverPosLmaJl ik(a, o);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0, 0.3);
  CHECK(!a->may_reach(far));
  const IkResult r = ik.solve(far, Eigen::VectorXd::Zero(7));
  CHECK(!r.success);
  CHECK(r.attempts == 0);  // the shoulder-wrist test says no before any IK
}

TEST(wrist_test_never_rejects_a_reachable_target) {
  auto a = arm();
  SplitMix64 rng(99);
  for (int n = 0; n < 20000; ++n) CHECK(a->may_reach(a->forward(random_q(*a, rng))));
}

TEST(unreachable_orientation_uses_every_restart) {
  // The wrist 0.78 m straight above the shoulder (the arm almost stretched, forearm up) with
  // the gripper pointing down: a6 would have to bend ~180 deg, beyond its 120 deg limit.
  auto a = arm();
  IkOptions o;
  o.max_restarts = 5;
  IkSolverPosLmaJl ik(a, o);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0, 0, 0.3105 + 0.78 - 0.198);
  t.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z down
  CHECK(a->may_reach(t));
  const IkResult r = ik.solve(t, Eigen::VectorXd::Zero(7));
  CHECK(!r.success);
  CHECK(r.attempts == 6);
  CHECK(r.position_error > 0.1);
}

TEST(solves_are_deterministic_and_independent_of_history) {
  auto a = arm();
  IkSolverPosLmaJl first(a);
  IkSolverPosLmaJl second(a);
  SplitMix64 rng(11);
  std::vector<Eigen::Isometry3d> targets;
  for (int n = 0; n < 50; ++n) targets.push_back(a->forward(random_q(*a, rng)));
  std::vector<Eigen::VectorXd> forward_order;
  for (const auto& t : targets) forward_order.push_back(first.solve(t, Eigen::VectorXd::Zero(7)).q);
  for (int n = 49; n >= 0; --n) {
    CHECK((second.solve(targets[n], Eigen::VectorXd::Zero(7)).q - forward_order[n]).norm() == 0.0);
  }
}

TEST(more_candidates_never_return_a_farther_solution) {
  auto a = arm();
  IkOptions many;
  many.candidates = 4;
  IkSolverPosLmaJl one(a);
  IkSolverPosLmaJl four(a, many);
  SplitMix64 rng(3);
  for (int n = 0; n < 40; ++n) {
    const Eigen::VectorXd seed = random_q(*a, rng);
    const Eigen::Isometry3d target = a->forward(random_q(*a, rng));
    const IkResult r1 = one.solve(target, seed);
    const IkResult r4 = four.solve(target, seed);
    if (r1.success && r4.success && r1.attempts > 1) CHECK((r4.q - seed).norm() <= (r1.q - seed).norm() + 1e-9);
  }
}

TEST(bad_input_throws) {
  auto a = arm();
  IkSolverPosLmaJl ik(a);
  CHECK_THROWS(ik.solve(Eigen::Isometry3d::Identity(), Eigen::VectorXd::Zero(3)));
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = std::nan("");
  CHECK_THROWS(checked_pose(m, "target"));
  Eigen::Matrix4d skew = Eigen::Matrix4d::Identity();
  skew(0, 1) = 0.5;
  CHECK_THROWS(checked_pose(skew, "target"));
  IkOptions o;
  o.candidates = 0;
  CHECK_THROWS(IkSolverPosLmaJl(a, o));
}

TEST_MAIN()
