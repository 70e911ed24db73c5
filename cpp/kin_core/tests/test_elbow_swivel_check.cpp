// ElbowSwivelCheck: it never calls a reachable, collision-free target blocked; it does prove
// real blocked targets; it stands aside for arms of another shape.
#include "check.hpp"
#include "kin_core/elbow_swivel_check.hpp"
#include "kin_core/ik_solver_pos_lma_jl.hpp"

using namespace kin_core;
using check::random_q;

static std::shared_ptr<const ArmModel> arm() { return std::make_shared<const ArmModel>(check::lwr4()); }
static const Eigen::Isometry3d kBase = Eigen::Isometry3d::Identity();

// Module-sized boxes on a 0.4 m grid around the arm, none over the servicer body, the one in
// the first slot tagged 1 (a grasped module), the others 0.
static void fill(CollisionScene& scene, SplitMix64& rng, int boxes) {
  for (int n = 0; n < boxes; ++n) {
    const Eigen::Vector3d cell(std::floor(rng.uniform(-3, 4)), std::floor(rng.uniform(-3, 4)),
                               std::floor(rng.uniform(0, 4)));
    scene.add_box(0.4 * cell + Eigen::Vector3d(0.2, 0.2, 0.2), {0.4, 0.4, 0.4}, n == 0 ? 1 : 0);
  }
}

TEST(applies_to_the_lwr_and_not_to_a_six_joint_arm) {
  CHECK(ElbowSwivelCheck(arm()).applies());
  ArmDescription six = check::lwr4();
  six.segments.pop_back();
  auto a6 = std::make_shared<const ArmModel>(six);
  ElbowSwivelCheck check(a6);
  CHECK(!check.applies());
  CollisionScene scene(a6);
  scene.add_box({0, 0, 0.3}, {5, 5, 5}, 0);  // everything collides, yet no proof is claimed
  CHECK(!check.always_collides(scene, kBase, a6->forward(Eigen::VectorXd::Zero(6))));
  ArmDescription offset = check::lwr4();
  offset.segments[4].translation = {0.06, 0, 0.39};  // a forearm off the elbow-wrist line
  CHECK(!ElbowSwivelCheck(std::make_shared<const ArmModel>(offset)).applies());
}

TEST(never_blocks_a_configuration_that_is_collision_free) {
  // The claim itself: if some q reaching the target is free, the check must not say blocked.
  auto a = arm();
  ElbowSwivelCheck swivel(a);
  SplitMix64 rng(21);
  int free = 0;
  for (int n = 0; n < 4000; ++n) {
    CollisionScene scene(a);
    fill(scene, rng, 1 + n % 12);
    const Eigen::VectorXd q = random_q(*a, rng);
    for (int tag : {kNoTag, 1}) {
      if (!scene.is_collision_free(kBase, q, tag)) continue;
      ++free;
      CHECK(!swivel.always_collides(scene, kBase, a->forward(q), tag));
    }
  }
  CHECK(free > 1000);  // the loop really tested the claim
}

TEST(proves_real_blocked_targets_and_ik_agrees) {
  // Targets of random configurations in cluttered scenes: where the check says blocked, IK
  // with many restarts finds no collision-free solution either; and it does say it often.
  auto a = arm();
  ElbowSwivelCheck swivel(a);
  IkOptions options;
  options.max_restarts = 150;
  IkSolverPosLmaJl ik(a, options);
  SplitMix64 rng(8);
  int proven = 0;
  int blocked_by_ik = 0;
  for (int n = 0; n < 600 && proven < 40; ++n) {
    CollisionScene scene(a);
    fill(scene, rng, 14);
    const Eigen::VectorXd q = random_q(*a, rng);
    const Eigen::Isometry3d target = a->forward(q);
    if (scene.is_collision_free(kBase, q)) continue;
    const bool says = swivel.always_collides(scene, kBase, target);
    const IkResult r = ik.solve(target, q, [&](const Eigen::VectorXd& x) { return scene.is_collision_free(kBase, x); });
    blocked_by_ik += r.success ? 0 : 1;
    if (says) {
      ++proven;
      CHECK(!r.success);
    }
  }
  CHECK(proven >= 10);
  CHECK(proven <= blocked_by_ik);
}

TEST(the_ik_hook_stops_before_restarts_only_when_told) {
  auto a = arm();
  IkOptions options;
  options.max_restarts = 5;
  IkSolverPosLmaJl ik(a, options);
  const Eigen::Isometry3d target = a->forward(Eigen::VectorXd::Constant(7, 0.3));
  auto never = [](const Eigen::VectorXd&) { return false; };
  CHECK(ik.solve(target, Eigen::VectorXd::Zero(7), never, [] { return false; }).attempts == 1);
  CHECK(ik.solve(target, Eigen::VectorXd::Zero(7), never, [] { return true; }).attempts == 6);
}

TEST_MAIN()
