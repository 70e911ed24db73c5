// solve_ik_batch equals single calls, on one thread or several.
#include "check.hpp"
#include "kin_core/batch_ik.hpp"
#include "kin_core/split_mix64.hpp"

using namespace kin_core;

TEST(batch_equals_single_calls_on_any_thread_count) {
  auto a = std::make_shared<const ArmModel>(check::lwr4());
  SplitMix64 rng(5);
  std::vector<Eigen::Isometry3d> targets;
  for (int n = 0; n < 400; ++n) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q(i) = rng.uniform(a->lower()(i), a->upper()(i));
    targets.push_back(a->forward(q));
  }
  const RowMatrixXd seed = RowMatrixXd::Zero(1, 7);
  const BatchIkResult one = solve_ik_batch(a, IkOptions{}, targets, seed, 1);
  const BatchIkResult two = solve_ik_batch(a, IkOptions{}, targets, seed, 2);
  IkSolverPosLmaJl single(a);
  for (int n = 0; n < 400; ++n) {
    const IkResult r = single.solve(targets[n], Eigen::VectorXd::Zero(7));
    CHECK(one.success[n] == r.success);
    CHECK(two.success[n] == r.success);
    if (r.success) {
      CHECK((one.q.row(n).transpose() - r.q).norm() == 0.0);
      CHECK((two.q.row(n).transpose() - r.q).norm() == 0.0);
    }
  }
}

TEST(batch_rejects_bad_seed_shapes) {
  auto a = std::make_shared<const ArmModel>(check::lwr4());
  std::vector<Eigen::Isometry3d> targets(3, Eigen::Isometry3d::Identity());
  CHECK_THROWS(solve_ik_batch(a, IkOptions{}, targets, RowMatrixXd::Zero(2, 7)));
  CHECK_THROWS(solve_ik_batch(a, IkOptions{}, targets, RowMatrixXd::Zero(3, 6)));
}

TEST_MAIN()
