// ElbowSwivelCheck: it never calls a reachable, collision-free target blocked; it does prove
// real blocked targets; it stands aside for arms of another shape.
#include <limits>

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

TEST(segment_box_distance_is_the_least_over_the_segment) {
  // Against a dense walk along the segment: never more than the walk's least (the walk only
  // looks at some points), and less by at most the walk's step.
  SplitMix64 rng(12);
  int touching = 0;
  for (int n = 0; n < 2000; ++n) {
    const Eigen::Vector3d lo(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Eigen::AlignedBox3d box(lo, lo + Eigen::Vector3d(rng.uniform(0.01, 0.8), rng.uniform(0.01, 0.8),
                                                           rng.uniform(0.01, 0.8)));
    const Eigen::Vector3d a(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    Eigen::Vector3d b(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    if (n % 4 == 0) b(n % 3) = a(n % 3);  // parallel to a face plane
    if (n % 4 == 1) b = 2 * box.center() - a;  // through the box
    const int steps = 4000;
    double walked = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= steps; ++k) walked = std::min(walked, box.squaredExteriorDistance(a + (b - a) * (double(k) / steps)));
    const double exact = segment_box_distance2(a, b, box);
    CHECK(exact <= walked + 1e-12);
    CHECK(std::sqrt(walked) - std::sqrt(exact) <= (b - a).norm() / steps + 1e-12);
    touching += exact == 0.0;
  }
  CHECK(touching > 100);  // segments through the box were among them
}

TEST(never_blocks_a_configuration_that_boxes_only_just_miss) {
  // Boxes set a few millimetres off a link, beside it, at its end or across a corner: the
  // configuration is free (FCL says so), so the check, which measures each link against each
  // box exactly, must not call the target blocked.
  auto a = arm();
  ElbowSwivelCheck swivel(a);
  SplitMix64 rng(33);
  int free = 0;
  for (int n = 0; n < 3000; ++n) {
    const Eigen::VectorXd q = random_q(*a, rng);
    const std::vector<LinkCapsule> links = a->capsules(q);
    const LinkCapsule& link = links[static_cast<std::size_t>(rng.uniform(0, static_cast<double>(links.size())))];
    const Eigen::Vector3d axis = link.b - link.a;
    const Eigen::Vector3d along = link.a + rng.uniform(-0.2, 1.2) * axis;  // past the ends too
    Eigen::Vector3d out(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (axis.norm() > 1e-9) out -= out.dot(axis) / axis.squaredNorm() * axis;
    if (out.norm() < 1e-3) continue;
    out.normalize();
    const double gap = rng.uniform(0.0005, 0.005);
    const double side = rng.uniform(0.02, 0.4);
    // The box's nearest corner region lies `gap` beyond the link's surface along `out`, once
    // the scene has shrunk it by kContactTolerance (the box the check and FCL both see).
    const Eigen::Vector3d corner = along + (link.radius + gap) * out - kContactTolerance * out.cwiseSign();
    const Eigen::Vector3d centre = corner + 0.5 * side * out.cwiseSign();
    CollisionScene scene(a);
    scene.add_box(centre, Eigen::Vector3d::Constant(side), 0);
    if (!scene.is_collision_free(kBase, q)) continue;
    ++free;
    CHECK(!swivel.always_collides(scene, kBase, a->forward(q)));
  }
  CHECK(free > 500);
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
