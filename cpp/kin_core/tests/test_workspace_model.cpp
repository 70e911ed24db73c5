// WorkspaceModel (built by WorkspaceModelBuilder) and PoseGrid: symmetries, forward/inverse
// round trips, grid intersection.
#include <algorithm>
#include <set>
#include <tuple>

#include "check.hpp"
#include "kin_core/pose_grid.hpp"
#include "kin_core/workspace_model_builder.hpp"

using namespace kin_core;

static const WorkspaceModel& model() {
  static const WorkspaceModel m = [] {
    auto arm = std::make_shared<const ArmModel>(check::lwr4());
    return WorkspaceModelBuilder(arm, WorkspaceBuildParameters{}).build();
  }();
  return m;
}

using Key = std::tuple<int, int, int, int, int>;  // cell x, y, z, offset, orientation
static Key key(const ServicerPose& p) { return {p.cell.x(), p.cell.y(), p.cell.z(), p.offset, p.orientation}; }

TEST(model_has_reachable_entries_for_every_orientation) {
  const WorkspaceModel& m = model();
  for (int n = 0; n < kOrientations; ++n) {
    long count = 0;
    for (const ReachableFace& r : m.faces_reachable({Eigen::Vector3i::Zero(), 0, n})) count += r.quality >= 0;
    CHECK(count > 50);
  }
}

TEST(half_turn_kinds_are_the_turned_classes_exactly) {
  const WorkspaceModel& m = model();
  const int mirror[6] = {0, 1, 3, 2, 5, 4};
  const int r = m.radius();
  long compared = 0;
  for (int o = 0; o < kOffsets; ++o) {
    const Eigen::Vector3i ov = offset_vector(o);
    for (int n = 0; n < 4; ++n)
      for (int dz = -r + 1; dz < r; ++dz)
        for (int dy = -r + 1; dy < r; ++dy)
          for (int dx = -r; dx <= r; ++dx)
            for (int f = 0; f < 6; ++f) {
              const float turned = m.quality(o * 8 + n + 4, {dx, dy, dz}, f);
              const float source = m.quality(o * 8 + n, {dx, ov.y() - dy, ov.z() - dz}, mirror[f]);
              CHECK(turned == source);
              ++compared;
            }
  }
  CHECK(compared > 100000);
}

TEST(quarter_turned_client_gives_the_quarter_turned_answer) {
  // Kind (o, n + 2) is kind (o'', n) after Rx(90 deg), computed independently by IK: a client
  // turned by a quarter turn about x must give the turned answer.
  const WorkspaceModel& m = model();
  const int turn_face[6] = {0, 1, 5, 4, 2, 3};  // Rx(90)^T: +y -> -z, -y -> +z, +z -> +y, -z -> -y
  const int r = m.radius();
  long agree = 0;
  long reachable = 0;
  for (int o = 0; o < kOffsets; ++o) {
    const Eigen::Vector3i ov = offset_vector(o);
    const int o2 = ov.x() + 2 * ov.z() + 4 * ov.y();
    for (int n = 0; n < 2; ++n)
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r + 1; dy < r; ++dy)
          for (int dx = -r; dx <= r; ++dx)
            for (int f = 0; f < 6; ++f) {
              const bool a = m.quality(o * 8 + n + 2, {dx, dy, dz}, f) >= 0;
              const bool b = m.quality(o2 * 8 + n, {dx, dz, ov.y() - dy}, turn_face[f]) >= 0;
              agree += a == b;
              reachable += a;
            }
  }
  const long total = 2L * kOffsets * (2 * r + 1) * (2 * r - 1) * (2 * r + 1) * 6;
  std::printf("  quarter-turn agreement %ld / %ld (%ld reachable)\n", agree, total, reachable);
  CHECK(reachable > 1000);
  CHECK(total - agree <= reachable / 200);  // at most 0.5 % of the reachable entries differ
}

TEST(forward_and_inverse_models_agree) {
  const WorkspaceModel& m = model();
  const ServicerPose pose{Eigen::Vector3i(3, -2, 1), 5, 1};
  const auto faces = m.faces_reachable(pose);
  CHECK(!faces.empty());
  for (const ReachableFace& r : faces) {
    const auto poses = m.poses_reaching(r.target);
    CHECK(std::any_of(poses.begin(), poses.end(), [&](const PoseCandidate& c) { return c.pose == pose; }));
    CHECK(m.reaches(pose, r.target));
  }
  const FaceTarget target{Eigen::Vector3i(1, 1, 0), 3};
  const auto poses = m.poses_reaching(target);
  CHECK(!poses.empty());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CHECK(m.reaches(poses[i].pose, target));
    if (i > 0) CHECK(poses[i - 1].quality >= poses[i].quality);
  }
}

TEST(pose_grid_intersection_is_set_intersection) {
  const WorkspaceModel& m = model();
  const FaceTarget a{Eigen::Vector3i(0, 0, 0), 3};
  const FaceTarget b{Eigen::Vector3i(1, 0, 0), 4};
  std::set<Key> sa;
  std::set<Key> both;
  for (const auto& c : m.poses_reaching(a)) sa.insert(key(c.pose));
  for (const auto& c : m.poses_reaching(b)) {
    if (sa.count(key(c.pose))) both.insert(key(c.pose));
  }
  PoseGrid windowed = PoseGrid::reaching(m, a);
  windowed.intersect(PoseGrid::reaching(m, b));  // different windows: the general path
  PoseGrid big_a({-10, -10, -10}, {10, 10, 10});
  PoseGrid big_b({-10, -10, -10}, {10, 10, 10});
  big_a.add_reaching(m, a);
  big_b.add_reaching(m, b);
  big_a.intersect(big_b);  // same bounds: the fast path
  std::set<Key> from_window;
  std::set<Key> from_big;
  for (const auto& p : windowed.poses()) from_window.insert(key(p));
  for (const auto& p : big_a.poses()) from_big.insert(key(p));
  CHECK(!both.empty());
  CHECK(from_window == both);
  CHECK(from_big == both);
  // poses_reaching_all: the same set, rated by the worse of the two, best first.
  const auto all = m.poses_reaching_all({a, b});
  std::set<Key> from_all;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const ServicerPose& p = all[i].pose;
    from_all.insert(key(p));
    const float worst = std::min(m.quality(p.kind(), a.cell - p.cell, a.face), m.quality(p.kind(), b.cell - p.cell, b.face));
    CHECK(all[i].quality == worst);
    if (i > 0) CHECK(all[i - 1].quality >= all[i].quality);
  }
  CHECK(from_all == both);
  CHECK(m.poses_reaching_all({a}).size() == m.poses_reaching(a).size());
  // The existence query agrees, for a pair some pose reaches and for one no pose can.
  const FaceTarget far{Eigen::Vector3i(4 * m.radius(), 0, 0), 3};
  CHECK(m.any_pose_reaches_all({a, b}));
  CHECK(m.poses_reaching_all({a, far}).empty());
  CHECK(!m.any_pose_reaches_all({a, far}));
}

TEST(seed_joints_reach_the_face_for_computed_and_turned_kinds) {
  const WorkspaceModel& m = model();
  const ArmModel arm(check::lwr4());
  int checked = 0;
  for (int kind : {0, 9, 18, 27, 36, 45, 54, 63}) {
    const ServicerPose pose{Eigen::Vector3i::Zero(), kind / 8, kind % 8};
    for (const ReachableFace& r : m.faces_reachable(pose)) {
      const Eigen::VectorXd q = m.seed_joints(kind, r.target.cell, r.target.face);
      CHECK(q.size() == 7);
      if (q.size() != 7) continue;
      const Eigen::Isometry3d want =
          base_transform(pose, m.edge()).inverse() * face_target(r.target.cell, r.target.face, m.edge());
      const Eigen::Isometry3d got = arm.forward(q);
      CHECK((got.translation() - want.translation()).norm() < 1e-4);  // float storage
      CHECK((got.linear().col(2) - want.linear().col(2)).norm() < 1e-4);  // roll is free
      ++checked;
    }
  }
  CHECK(checked > 100);
  CHECK(m.seed_joints(0, {99, 0, 0}, 0).size() == 0);
}

TEST(bad_queries_throw) {
  const WorkspaceModel& m = model();
  CHECK_THROWS(m.poses_reaching({Eigen::Vector3i::Zero(), 6}));
  CHECK_THROWS(m.reaches({Eigen::Vector3i::Zero(), 8, 0}, {Eigen::Vector3i::Zero(), 0}));
  CHECK_THROWS(PoseGrid({0, 0, 0}, {-1, 0, 0}));
  CHECK_THROWS(WorkspaceModel(0.4, 5, std::vector<float>(10, 0.0f)));
  CHECK_THROWS(WorkspaceModel(m.edge(), m.radius(), m.classes(), std::vector<float>(5, 0.0f), 7));
  CHECK(m.quality(0, {99, 0, 0}, 0) < 0);
}

TEST_MAIN()
