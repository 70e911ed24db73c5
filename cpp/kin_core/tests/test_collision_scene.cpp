// CollisionScene: true and false cases with known geometry, ignore tags, distance, body; the
// list broad phase answers as the tree does.
#include <cmath>

#include "check.hpp"
#include "kin_core/collision_scene.hpp"

using namespace kin_core;

static std::shared_ptr<const ArmModel> arm() { return std::make_shared<const ArmModel>(check::lwr4()); }
static const Eigen::Isometry3d kBase = Eigen::Isometry3d::Identity();
static const Eigen::VectorXd kUp = Eigen::VectorXd::Zero(7);  // the arm points straight up

TEST(empty_scene_is_free_with_infinite_distance) {
  CollisionScene s(arm());
  CHECK(s.is_collision_free(kBase, kUp));
  CHECK(std::isinf(s.distance(kBase, kUp)));
}

TEST(box_on_the_arm_collides_box_beside_it_does_not) {
  CollisionScene s(arm());
  // A module whose face the tool touches: only the tool may touch the grasped module.
  const int grasped = s.add_box({0, 0, 1.2985 + 0.2}, {0.4, 0.4, 0.4}, 3);
  CHECK(!s.is_collision_free(kBase, kUp));
  CHECK(s.is_collision_free(kBase, kUp, 3));
  s.move_box(grasped, {0, 0, 1.0});  // now the forearm passes through it: a real collision
  CHECK(!s.is_collision_free(kBase, kUp, 3));
  s.remove_box(grasped);
  s.add_box({0.5, 0, 0.5}, {0.2, 0.2, 0.2}, 4);
  CHECK(s.is_collision_free(kBase, kUp));
  // Nearest: the upper arm (radius 0.065, axis x = 0) to the box face at x = 0.4 (shrunk by
  // the contact tolerance).
  CHECK_NEAR(s.distance(kBase, kUp), 0.4 + kContactTolerance - 0.065, 1e-5);  // GJK tolerance
}

TEST(touching_boxes_do_not_collide) {
  CollisionScene s(arm());
  s.add_box({0, 0, -0.6}, {0.4, 0.4, 0.4}, 1);  // its top face touches the body's bottom face
  CHECK(!s.body_collides(kBase));
  s.add_box({0, 0, -0.2}, {0.2, 0.2, 0.2}, 2);  // inside the body
  CHECK(s.body_collides(kBase));
}

TEST(moving_a_box_and_the_base_pose_are_honoured) {
  CollisionScene s(arm());
  const int id = s.add_box({1.0, 0, 0.5}, {0.2, 0.2, 0.2}, 1);
  CHECK(s.is_collision_free(kBase, kUp));
  s.move_box(id, {0.0, 0, 0.5});
  CHECK(!s.is_collision_free(kBase, kUp));
  Eigen::Isometry3d shifted = Eigen::Isometry3d::Identity();
  shifted.translation() = Eigen::Vector3d(-1.0, 0, 0);
  CHECK(s.is_collision_free(shifted, kUp));
}

TEST(moving_boxes_together_moves_and_retags_them_all_or_none) {
  CollisionScene s(arm());
  const int a = s.add_box({1.0, 0, 0.5}, {0.2, 0.2, 0.2}, 1);
  const int b = s.add_box({-1.0, 0, 0.5}, {0.4, 0.4, 0.4}, 2);
  CHECK(s.is_collision_free(kBase, kUp));
  // One bad entry: nothing moves.
  CHECK_THROWS(s.move_boxes({{a, {0.0, 0, 0.5}, 1}, {42, {0, 0, 0}, 1}}));
  CHECK_THROWS(s.move_boxes({{a, {0.0, 0, 0.5}, 1}, {b, {NAN, 0, 0}, 1}}));
  CHECK(s.is_collision_free(kBase, kUp));
  // b onto the tool, with a new tag: only the tool may touch it, and only by that tag.
  s.move_boxes({{a, {1.0, 0, 1.5}, 1}, {b, {0, 0, 1.2985 + 0.2}, 7}});
  CHECK(!s.is_collision_free(kBase, kUp));
  CHECK(s.is_collision_free(kBase, kUp, 7));
  CHECK(!s.is_collision_free(kBase, kUp, 2));
  s.move_boxes({{a, {0.0, 0, 0.5}, 1}});  // a onto the upper arm
  CHECK(!s.is_collision_free(kBase, kUp, 7));
}

TEST(servicer_body_overlap) {
  CollisionScene s(arm());
  s.add_box({0, 0, -0.3}, {0.4, 0.4, 0.2}, 2);
  CHECK(s.body_collides(kBase));
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(0, 0, 1.0);
  CHECK(!s.body_collides(up));
}

TEST(arm_folded_into_its_own_body_collides) {
  // a2 at 120 deg and a4 at 120 deg bring the forearm down into the servicer body.
  CollisionScene s(arm());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(1) = 120 * M_PI / 180;
  q(3) = -120 * M_PI / 180;
  const auto caps = s.arm().capsules(q);
  CHECK(caps.back().b.z() < 0.0);  // the tool ends below the base: inside the body
  CHECK(!s.is_collision_free(kBase, q));
}

TEST(list_broad_phase_answers_as_the_tree_does) {
  // The same boxes (module cubes, some moved, retagged and removed) in both scenes; every
  // query on random configurations and bases must give the same answer.
  CollisionScene tree(arm(), CollisionScene::BroadPhase::kTree);
  CollisionScene list(arm(), CollisionScene::BroadPhase::kList);
  kin_core::SplitMix64 rng(7);
  const auto cell = [&rng] { return Eigen::Vector3d(0.3 * std::round(rng.uniform(-4, 4)), 0.3 * std::round(rng.uniform(-4, 4)),
                                                    0.3 * std::round(rng.uniform(-1, 5))); };
  std::vector<int> ids;
  for (int i = 0; i < 120; ++i) {
    const Eigen::Vector3d c = cell();
    const int id = tree.add_box(c, Eigen::Vector3d::Constant(0.3), i % 5);
    CHECK(list.add_box(c, Eigen::Vector3d::Constant(0.3), i % 5) == id);
    ids.push_back(id);
  }
  std::vector<CollisionScene::BoxMove> moves;
  for (std::size_t i = 0; i < ids.size(); i += 3) moves.push_back({ids[i], cell(), static_cast<int>(i % 7)});
  tree.move_boxes(moves);
  list.move_boxes(moves);
  for (std::size_t i = 1; i < ids.size(); i += 10) {
    tree.remove_box(ids[i]);
    list.remove_box(ids[i]);
  }
  const ArmModel& a = tree.arm();
  int free = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Eigen::VectorXd q(a.dof());
    for (int j = 0; j < a.dof(); ++j) q(j) = rng.uniform(a.lower()(j), a.upper()(j));
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.translation() = cell() + Eigen::Vector3d(0, 0, 0.15);
    const int ignore = trial % 6 - 1;
    const bool f = tree.is_collision_free(base, q, ignore);
    free += f ? 1 : 0;
    CHECK(list.is_collision_free(base, q, ignore) == f);
    CHECK(list.body_collides(base) == tree.body_collides(base));
    CHECK_NEAR(list.distance(base, q, ignore), tree.distance(base, q, ignore), 1e-9);
    const MotionContacts contacts{std::nullopt, {ignore}};
    const auto ct = tree.first_collision(base, q, contacts);
    const auto cl = list.first_collision(base, q, contacts);
    CHECK(ct.has_value() == cl.has_value());
    if (ct && cl) CHECK(ct->part == cl->part && ct->box_id == cl->box_id && ct->obstacle == cl->obstacle);
  }
  CHECK(free > 20 && free < 380);  // both kinds of answer were compared
}

TEST(bad_boxes_throw) {
  CollisionScene s(arm());
  CHECK_THROWS(s.add_box({0, 0, 0}, {0.1, 0, 0.1}, 0));
  CHECK_THROWS(s.move_box(42, {0, 0, 0}));
}

TEST_MAIN()
