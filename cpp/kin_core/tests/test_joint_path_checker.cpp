// JointPathChecker and CollisionScene::first_collision: known geometry (a sweep of the first
// joint past a box), the grasped module, the tool's tip on a touched module, joint limits,
// the sampling bound against a dense walk, batch equals single, add_module_boxes.
#include <algorithm>
#include <cmath>

#include "check.hpp"
#include "kin_core/joint_path_checker.hpp"
#include "kin_core/module_boxes.hpp"
#include "kin_core/split_mix64.hpp"

using namespace kin_core;

namespace {

std::shared_ptr<const ArmModel> arm() {
  static const auto a = std::make_shared<const ArmModel>(check::lwr4());
  return a;
}
const Eigen::Isometry3d kBase = Eigen::Isometry3d::Identity();

// The forearm horizontal along +x (joint 4 at 90 deg): the gripper point at x = 0.588,
// z = 0.7105, pointing +x; `yaw` turns it about the base's z axis (joint 1).
Eigen::VectorXd horizontal(double yaw) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(0) = yaw;
  q(3) = M_PI / 2;
  return q;
}

RowMatrixXd path_of(std::initializer_list<Eigen::VectorXd> waypoints) {
  RowMatrixXd p(static_cast<Eigen::Index>(waypoints.size()), 7);
  Eigen::Index i = 0;
  for (const Eigen::VectorXd& q : waypoints) p.row(i++) = q.transpose();
  return p;
}

// A 0.4 m module held on the gripper, square to it: its face centre on the gripper point.
GraspedModule module_on_gripper(int tag) {
  GraspedModule g;
  g.pose_in_tool = Eigen::Translation3d(0, 0, 0.2);
  g.size = Eigen::Vector3d::Constant(0.4);
  g.tag = tag;
  return g;
}

}  // namespace

TEST(the_horizontal_pose_is_where_the_tests_think) {
  const Eigen::Vector3d tip = arm()->forward(horizontal(0)).translation();
  CHECK_NEAR(tip.x(), 0.39 + 0.078 + 0.12, 1e-9);
  CHECK_NEAR(tip.z(), 0.3105 + 0.40, 1e-9);
}

TEST(a_free_sweep_passes_with_the_bound_s_sample_count) {
  CollisionScene s(arm());
  s.add_box({-1.5, 0, 0.5}, {0.4, 0.4, 0.4}, 7);  // behind the arm
  JointPathChecker c(arm());
  const RowMatrixXd p = path_of({horizontal(-0.8), horizontal(0.8)});
  const JointPathCheck r = c.check(s, kBase, p, {});
  CHECK(r.ok());
  const Eigen::VectorXd reach = c.joint_reach(std::nullopt);
  CHECK_NEAR(reach(0), 1.2985 + 0.05, 1e-12);  // from the first joint to the tool's tip, plus its radius
  const std::vector<double> times = c.sample_times(reach, std::nullopt, horizontal(-0.8), horizontal(0.8));
  CHECK(r.samples == 1 + static_cast<long>(times.size()));
  CHECK(c.samples(p, std::nullopt).rows() == r.samples);
  CHECK(times.back() == 1.0);
  // Only the first joint moves: the gripper point, 0.588 m from its axis, travels 1.6 rad;
  // the tool's far side is 0.05 m farther. So at least the first over 1 cm samples, and at
  // most the second plus one per chunk (global travel / 10 steps); the global bound alone
  // would take 1.6 R_0 / 1 cm.
  const long chunks = static_cast<long>(std::ceil(1.6 * reach(0) / 0.1));
  CHECK(static_cast<double>(times.size()) >= 1.6 * 0.588 / 0.01);
  CHECK(static_cast<double>(times.size()) <= 1.6 * 0.638 / 0.01 + static_cast<double>(chunks));
  CHECK(static_cast<double>(times.size()) < 1.6 * reach(0) / 0.01);
}

TEST(a_sweep_through_a_module_names_the_link_and_the_module) {
  CollisionScene s(arm());
  const int box = s.add_box({0.2, 0, 0.7105}, {0.1, 0.1, 0.1}, 7);  // on the forearm at yaw 0
  JointPathChecker c(arm());
  const JointPathCheck r = c.check(s, kBase, path_of({horizontal(-0.8), horizontal(0.8)}), {});
  CHECK(r.outcome == JointPathCheck::Outcome::kCollision);
  CHECK(r.collision.obstacle == Collision::Obstacle::kBox);
  CHECK(r.collision.box_id == box);
  CHECK(r.collision.tag == 7);
  CHECK(c.part_name(r.collision) == "link j5");  // the forearm (segment 5 of check::lwr4)
  CHECK(c.obstacle_name(r.collision) == "module 7");
  CHECK(r.segment == 0);
  CHECK(r.fraction > 0.0 && r.fraction < 0.5);  // first contact before the middle
  CHECK(c.describe(r).rfind("link j5 hits module 7 on segment 0 at", 0) == 0);
  // The first colliding sample: the one before it is free.
  const RowMatrixXd all = c.samples(path_of({horizontal(-0.8), horizontal(0.8)}), std::nullopt);
  CHECK(r.samples >= 2);
  CHECK(!s.first_collision(kBase, all.row(r.samples - 2).transpose(), MotionContacts{}));
  CHECK((all.row(r.samples - 1).transpose() - r.q).norm() == 0.0);
}

TEST(a_grasped_module_sweeping_through_a_neighbour_is_named) {
  CollisionScene s(arm());
  // Below the held module at yaw 0, clear of every link.
  s.add_box({0.788, 0, 0.7105 - 0.35}, {0.4, 0.4, 0.4}, 9);
  JointPathChecker c(arm());
  const RowMatrixXd p = path_of({horizontal(-0.8), horizontal(0.8)});
  CHECK(c.check(s, kBase, p, {}).ok());  // the arm alone passes
  MotionContacts holding;
  holding.grasped = module_on_gripper(3);
  const JointPathCheck r = c.check(s, kBase, p, holding);
  CHECK(r.outcome == JointPathCheck::Outcome::kCollision);
  CHECK(r.collision.part == Collision::kGraspedPart);
  CHECK(r.collision.tag == 9);
  CHECK(c.part_name(r.collision) == "grasped module 3");
  CHECK(c.obstacle_name(r.collision) == "module 9");
  // The held module makes the bound larger, and so the samples more.
  CHECK(c.joint_reach(holding.grasped)(0) > c.joint_reach(std::nullopt)(0));
}

TEST(a_grasped_module_may_lie_flush_against_its_neighbours) {
  CollisionScene s(arm());
  const Eigen::VectorXd q = horizontal(0);
  MotionContacts holding;
  // Held where the gripper holds it: its box in the client frame, taken at q.
  holding.grasped = GraspedModule::held_at(*arm(), kBase, q, {0.788, 0, 0.7105}, Eigen::Vector3d::Constant(0.4), 3);
  CHECK((holding.grasped->pose_in_tool.translation() - Eigen::Vector3d(0, 0, 0.2)).norm() < 1e-12);
  s.add_box({0.788, 0.4, 0.7105}, {0.4, 0.4, 0.4}, 4);   // beside it, face to face
  s.add_box({0.788, 0, 0.7105 + 0.4}, {0.4, 0.4, 0.4}, 5);  // on top
  CHECK(!s.first_collision(kBase, q, holding));
  s.add_box({0.788 + 0.39, 0, 0.7105}, {0.4, 0.4, 0.4}, 6);  // 1 cm into it
  const auto hit = s.first_collision(kBase, q, holding);
  CHECK(hit && hit->part == Collision::kGraspedPart && hit->tag == 6);
}

TEST(a_grasped_module_folded_into_the_arm_hits_a_link) {
  CollisionScene s(arm());
  const Eigen::VectorXd q = horizontal(0);
  MotionContacts holding;
  // A box held behind the gripper point, over the forearm (only the tool may hold it).
  holding.grasped = GraspedModule{};
  holding.grasped->pose_in_tool = Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.25));
  holding.grasped->size = {0.1, 0.1, 0.1};
  holding.grasped->tag = 3;
  const auto hit = s.first_collision(kBase, q, holding);
  CHECK(hit && hit->part == Collision::kGraspedPart && hit->obstacle == Collision::Obstacle::kLink);
}

TEST(the_tool_tip_may_enter_a_touched_module_one_radius_deep) {
  CollisionScene s(arm());
  const Eigen::VectorXd up = Eigen::VectorXd::Zero(7);  // gripper point at z = 1.2985
  MotionContacts touching;
  touching.touched = {3};
  const int id = s.add_box({0, 0, 1.2985 + 0.2}, {0.4, 0.4, 0.4}, 3);  // face on the gripper point
  CHECK(!s.first_collision(kBase, up, touching));
  const auto hit = s.first_collision(kBase, up, MotionContacts{});  // not touched: the tool hits it
  CHECK(hit && hit->tag == 3);
  JointPathChecker c(arm());
  CHECK(c.part_name(*hit) == "link interface-adapter");
  s.move_box(id, {0, 0, 1.2985 + 0.2 - 0.03});  // the gripper point 3 cm inside
  const auto deep = s.first_collision(kBase, up, touching);
  CHECK(deep && deep->tag == 3);
  // Other links never touch it: lowered onto the flange, it is hit by link j7.
  s.move_box(id, {0, 0, 1.2985 + 0.2 - 0.12});
  const auto flange = s.first_collision(kBase, up, touching);
  CHECK(flange && c.part_name(*flange) == "link j7");
}

TEST(the_servicer_body_is_an_obstacle) {
  CollisionScene s(arm());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(1) = 120 * M_PI / 180;
  q(3) = -120 * M_PI / 180;
  const auto hit = s.first_collision(kBase, q, MotionContacts{});
  CHECK(hit && hit->obstacle == Collision::Obstacle::kServicerBody);
  JointPathChecker c(arm());
  CHECK(c.obstacle_name(*hit) == "servicer body");
}

TEST(the_lowest_box_id_is_reported_whatever_the_tree) {
  CollisionScene s(arm());
  for (int k = 0; k < 20; ++k) s.add_box({5.0 + k, 0, 0}, {0.4, 0.4, 0.4}, 100 + k);
  const int first = s.add_box({0, 0, 0.6}, {0.2, 0.2, 0.2}, 1);  // both on the upper arm
  s.add_box({0, 0, 0.5}, {0.2, 0.2, 0.2}, 2);
  const auto hit = s.first_collision(kBase, Eigen::VectorXd::Zero(7), MotionContacts{});
  CHECK(hit && hit->box_id == first && hit->tag == 1);
}

TEST(first_collision_agrees_with_is_collision_free) {
  // With nothing held or touched the rules are the same: every link against every box, the
  // links past the first against the servicer body.
  CollisionScene s(arm());
  s.add_box({0.45, 0.1, 0.6}, {0.3, 0.3, 0.3}, 1);
  s.add_box({-0.3, -0.4, 0.9}, {0.3, 0.3, 0.3}, 2);
  s.add_box({0.0, 0.5, 0.2}, {0.4, 0.4, 0.4}, 3);
  SplitMix64 rng(21);
  int colliding = 0;
  ArmCollisionProbe probe(*arm(), {});
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::VectorXd q = check::random_q(*arm(), rng);
    const bool hit = s.first_collision(kBase, q, probe).has_value();
    CHECK(hit == !s.is_collision_free(kBase, q));
    colliding += hit;
  }
  CHECK(colliding > 300 && colliding < 2700);
}

TEST(a_waypoint_beyond_its_limits_is_named) {
  CollisionScene s(arm());
  JointPathChecker c(arm());
  Eigen::VectorXd bad = horizontal(0);
  bad(1) = 2.5;  // a2 limit is 120 deg
  const JointPathCheck r = c.check(s, kBase, path_of({horizontal(0), bad}), {});
  CHECK(r.outcome == JointPathCheck::Outcome::kJointLimit);
  CHECK(r.segment == 1 && r.joint == 1);
  CHECK(c.describe(r) == "joint j2 beyond its limits at waypoint 1");
}

TEST(no_point_travels_more_than_max_step_between_samples) {
  // A dense walk between each pair of samples: the path length of every capsule end and
  // every corner of the held module stays within max_step.
  JointPathChecker c(arm(), 0.02);
  SplitMix64 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd q0 = check::random_q(*arm(), rng);
    const Eigen::VectorXd q1 = check::random_q(*arm(), rng);
    std::optional<GraspedModule> g;
    if (trial % 2) g = module_on_gripper(1);
    const RowMatrixXd p = path_of({q0, q1});
    const RowMatrixXd samples = c.samples(p, g);
    const auto points = [&](const Eigen::VectorXd& q) {
      std::vector<Eigen::Vector3d> out;
      for (const LinkCapsule& k : arm()->capsules(q)) {
        out.push_back(k.a);
        out.push_back(k.b);
      }
      if (g) {
        const Eigen::Isometry3d box = arm()->forward(q) * g->pose_in_tool;
        for (int corner = 0; corner < 8; ++corner) {
          const Eigen::Vector3d sign((corner & 4) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 1) ? 1 : -1);
          out.push_back(box * (0.5 * sign.cwiseProduct(g->size)));
        }
      }
      return out;
    };
    for (Eigen::Index k = 0; k + 1 < samples.rows(); ++k) {
      const Eigen::VectorXd a = samples.row(k).transpose();
      const Eigen::VectorXd b = samples.row(k + 1).transpose();
      std::vector<Eigen::Vector3d> prev = points(a);
      std::vector<double> travelled(prev.size(), 0.0);
      const int sub = 8;
      for (int j = 1; j <= sub; ++j) {
        const std::vector<Eigen::Vector3d> now = points(a + (b - a) * (double(j) / sub));
        for (std::size_t i = 0; i < now.size(); ++i) travelled[i] += (now[i] - prev[i]).norm();
        prev = now;
      }
      for (double t : travelled) worst = std::max(worst, t);
    }
  }
  CHECK(worst <= 0.02);
  CHECK(worst > 0.002);  // and the bound is not absurdly loose on random motions
}

TEST(segment_checks_agree_with_the_path_check) {
  CollisionScene s(arm());
  s.add_box({0.45, 0.1, 0.6}, {0.3, 0.3, 0.3}, 1);
  s.add_box({-0.3, -0.4, 0.9}, {0.3, 0.3, 0.3}, 2);
  JointPathChecker c(arm());
  SplitMix64 rng(5);
  int colliding = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Eigen::VectorXd q0 = check::random_q(*arm(), rng);
    const Eigen::VectorXd q1 = check::random_q(*arm(), rng);
    if (s.first_collision(kBase, q0, MotionContacts{})) continue;
    ArmCollisionProbe probe(*arm(), {});
    const Eigen::VectorXd reach = c.joint_reach(std::nullopt);
    const JointPathCheck r = c.check(s, kBase, path_of({q0, q1}), {});
    CHECK(c.segment_is_free(s, kBase, probe, reach, q0, q1) == r.ok());
    const double t = c.free_fraction(s, kBase, probe, reach, q0, q1);
    if (r.ok()) {
      CHECK(t == 1.0);
    } else {
      ++colliding;
      const std::vector<double> times = c.sample_times(reach, std::nullopt, q0, q1);
      const auto first = std::find(times.begin(), times.end(), r.fraction);
      CHECK(first != times.end());
      CHECK(t == (first == times.begin() ? 0.0 : *(first - 1)));
    }
  }
  CHECK(colliding > 5);
}

TEST(batch_equals_single_on_any_thread_count) {
  CollisionScene s(arm());
  s.add_box({0.45, 0.1, 0.6}, {0.3, 0.3, 0.3}, 1);
  JointPathChecker c(arm());
  SplitMix64 rng(8);
  std::vector<RowMatrixXd> paths;
  for (int i = 0; i < 30; ++i) paths.push_back(path_of({check::random_q(*arm(), rng), check::random_q(*arm(), rng)}));
  const auto one = c.check_batch(s, kBase, paths, {}, 1);
  const auto two = c.check_batch(s, kBase, paths, {}, 2);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const JointPathCheck r = c.check(s, kBase, paths[i], {});
    CHECK(one[i].outcome == r.outcome && two[i].outcome == r.outcome);
    CHECK(one[i].samples == r.samples && two[i].samples == r.samples);
    CHECK(one[i].collision.box_id == r.collision.box_id && two[i].collision.box_id == r.collision.box_id);
  }
}

TEST(bad_paths_throw) {
  CollisionScene s(arm());
  JointPathChecker c(arm());
  CHECK_THROWS(c.check(s, kBase, RowMatrixXd(0, 7), {}));
  CHECK_THROWS(c.check(s, kBase, RowMatrixXd::Zero(2, 6), {}));
  RowMatrixXd nan = RowMatrixXd::Zero(2, 7);
  nan(1, 3) = NAN;
  CHECK_THROWS(c.check(s, kBase, nan, {}));
  CHECK_THROWS(JointPathChecker(arm(), 0.0));
  MotionContacts flat;
  flat.grasped = GraspedModule{};  // size 0
  CHECK_THROWS(c.check(s, kBase, RowMatrixXd::Zero(1, 7), flat));
}

TEST(module_boxes_are_tagged_with_their_module_and_keep_outs_follow_payloads) {
  CollisionScene s(arm());
  CellOccupancy o;
  o.occupy({3, 0, 1}, 5, 0);
  o.occupy({2, 0, 1}, 6, 1 << 4);  // a payload facing +z
  o.occupy({40, 0, 0}, 7, 0);      // far away
  const std::vector<ModuleBox> boxes = add_module_boxes(s, o, {1, 0, 0}, 0.4, -1);
  CHECK(boxes.size() == 3);
  CHECK(s.size() == 3);
  CHECK(boxes[0].module == 6 && boxes[0].face == -1);
  CHECK(boxes[1].module == 6 && boxes[1].face == 4);
  CHECK(boxes[2].module == 5 && boxes[2].face == -1);
  CHECK(s.tag(boxes[1].box_id) == 6);
  // Relative to the base cell: module 6's cube centred at 0.4 * (1, 0, 1).
  const auto b = s.bounds()[static_cast<std::size_t>(boxes[0].box_id)];
  CHECK((b.box.center() - Eigen::Vector3d(0.4, 0, 0.4)).norm() < 1e-12);
  CollisionScene t(arm());
  CHECK(add_module_boxes(t, o, {1, 0, 0}, 0.4, 6).size() == 1);  // the held module left out
  CHECK(motion_radius_cells(*arm(), 0.4) > arm()->reach() / 0.4 + 1.0);
}

TEST_MAIN()
