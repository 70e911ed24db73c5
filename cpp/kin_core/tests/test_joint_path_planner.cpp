// JointPathPlanner: the strategies in turn on one small client (the tool on one module's face,
// then on another's, a third module between them), determinism, failures that say why.
#include <cmath>

#include "check.hpp"
#include "kin_core/joint_path_planner.hpp"
#include "kin_core/servicer_pose.hpp"

using namespace kin_core;

namespace {

std::shared_ptr<const ArmModel> arm() {
  static const auto a = std::make_shared<const ArmModel>(check::lwr4());
  return a;
}
const Eigen::Isometry3d kBase = Eigen::Isometry3d::Identity();
constexpr double kEdge = 0.4;
constexpr int kM = 1, kN = 2, kB = 3;  // module ids (box tags)

// Modules M at cell (2, 0, 2) and N at (0, 2, 2), and between them a low box B (the lower
// half of cell (1, 1, 2)) that the arm sweeping from one to the other at the faces' height
// hits, and that the arm passing high over it clears.
struct Client {
  CollisionScene scene{arm()};
  Client() {
    scene.add_box(kEdge * Eigen::Vector3d(2, 0, 2), Eigen::Vector3d::Constant(kEdge), kM);
    scene.add_box(kEdge * Eigen::Vector3d(0, 2, 2), Eigen::Vector3d::Constant(kEdge), kN);
    scene.add_box({0.4, 0.4, 0.7}, {0.4, 0.4, 0.2}, kB);
  }
};

// The joints grasping face -x of M (the forearm roughly horizontal), collision-free with
// the tool on M; the same turned by 90 deg about the base's z axis grasps face -y of N.
Eigen::VectorXd grasp_m(const CollisionScene& scene) {
  IkSolverPosLmaJl ik(arm());
  MotionContacts touching;
  touching.touched = {kM};
  Eigen::VectorXd seed = Eigen::VectorXd::Zero(7);
  seed(1) = -0.3;
  seed(3) = 1.9;
  seed(5) = -0.1;
  const IkResult r = ik.solve(face_target({2, 0, 2}, 1, kEdge), seed, [&](const Eigen::VectorXd& q) {
    return !scene.first_collision(kBase, q, touching);
  });
  CHECK(r.success);
  return r.q;
}

JointPathRequest request_m_to_n(const CollisionScene& scene) {
  JointPathRequest r;
  r.base = kBase;
  r.start = grasp_m(scene);
  r.goal = r.start;
  r.goal(0) += M_PI / 2;
  r.contacts.touched = {kM, kN};
  return r;
}

}  // namespace

TEST(the_client_is_what_the_tests_think) {
  Client c;
  const JointPathRequest r = request_m_to_n(c.scene);
  CHECK(std::abs(r.start(0)) < 1.0);  // so the goal is within the limits
  CHECK(arm()->within_limits(r.goal));
  CHECK((arm()->forward(r.goal).translation() - Eigen::Vector3d(0, 0.6, 0.8)).norm() < 1e-4);
  JointPathChecker checker(arm());
  RowMatrixXd straight(2, 7);
  straight << r.start.transpose(), r.goal.transpose();
  const JointPathCheck s = checker.check(c.scene, kBase, straight, r.contacts);
  CHECK(s.outcome == JointPathCheck::Outcome::kCollision && s.collision.tag == kB);
}

TEST(a_free_straight_motion_is_the_straight_path) {
  CollisionScene empty(arm());
  JointPathPlanner p(arm());
  Client c;
  JointPathRequest r = request_m_to_n(c.scene);
  r.contacts.touched.clear();
  const JointPathPlan plan = p.plan(empty, r);
  CHECK(plan.success);
  CHECK(plan.strategy == PathStrategy::kStraight);
  CHECK(plan.path.rows() == 2);
  CHECK(plan.iterations == 0);
}

TEST(the_sampling_planner_goes_round_the_module_between) {
  Client c;
  JointPathPlanner p(arm());
  const JointPathRequest r = request_m_to_n(c.scene);
  const JointPathPlan plan = p.plan(c.scene, r);
  CHECK(plan.success);
  CHECK(plan.strategy == PathStrategy::kSampled);
  CHECK(plan.iterations > 0);
  CHECK(plan.path.rows() >= 3);
  CHECK((plan.path.row(0).transpose() - r.start).norm() == 0.0);
  CHECK((plan.path.row(plan.path.rows() - 1).transpose() - r.goal).norm() == 0.0);
  JointPathChecker checker(arm());
  CHECK(checker.check(c.scene, kBase, plan.path, r.contacts).ok());
}

TEST(the_same_seed_gives_the_same_path) {
  Client c;
  const JointPathRequest r = request_m_to_n(c.scene);
  JointPathPlanner p(arm());
  const JointPathPlan a = p.plan(c.scene, r);
  const JointPathPlan b = p.plan(c.scene, r);                 // the same planner again
  const JointPathPlan d = JointPathPlanner(arm()).plan(c.scene, r);  // a new one
  CHECK(a.success && b.success && d.success);
  CHECK(a.path.rows() == b.path.rows() && a.path == b.path);
  CHECK(a.path.rows() == d.path.rows() && a.path == d.path);
  JointPathPlannerOptions other;
  other.random_seed = 2;
  const JointPathPlan e = JointPathPlanner(arm(), other).plan(c.scene, r);
  CHECK(e.success);
  CHECK(e.path.rows() != a.path.rows() || e.path != a.path);
}

TEST(retreat_and_approach_through_the_stow_configuration) {
  Client c;
  JointPathRequest r = request_m_to_n(c.scene);
  r.start_normal = Eigen::Vector3d(-1, 0, 0);  // face -x of M
  r.goal_normal = Eigen::Vector3d(0, -1, 0);   // face -y of N
  r.stow = Eigen::VectorXd::Zero(7);           // straight up
  JointPathPlanner p(arm());
  const JointPathPlan plan = p.plan(c.scene, r);
  CHECK(plan.success);
  CHECK(plan.strategy == PathStrategy::kRetreatApproach);
  // start, 10 waypoints 1 cm apart out of M's face, stow, 10 into N's, goal.
  CHECK(plan.path.rows() == 23);
  CHECK(plan.iterations == 0);
  const Eigen::Isometry3d at_start = arm()->forward(r.start);
  for (int k = 1; k <= 10; ++k) {  // straight out along -x, turned as at the start
    const Eigen::Isometry3d out = arm()->forward(plan.path.row(k).transpose());
    CHECK((out.translation() - Eigen::Vector3d(0.6 - 0.01 * k, 0, 0.8)).norm() < 1e-4);
    CHECK(out.linear().isApprox(at_start.linear(), 1e-3));
  }
  CHECK((plan.path.row(11).transpose() - *r.stow).norm() == 0.0);
  const Eigen::Isometry3d in = arm()->forward(plan.path.row(12).transpose());
  CHECK((in.translation() - Eigen::Vector3d(0, 0.5, 0.8)).norm() < 1e-4);
}

TEST(failures_say_why) {
  Client c;
  JointPathPlanner p(arm());
  JointPathRequest r = request_m_to_n(c.scene);
  r.contacts.touched = {kM};  // the goal's tool on N without leave
  const JointPathPlan goal = p.plan(c.scene, r);
  CHECK(!goal.success && goal.path.rows() == 0);
  CHECK(goal.failure.rfind("goal: link interface-adapter hits module 2", 0) == 0);

  JointPathPlannerOptions few;
  few.max_iterations = 1;
  JointPathPlanner hurried(arm(), few);
  const JointPathPlan none = hurried.plan(c.scene, request_m_to_n(c.scene));
  CHECK(!none.success);
  CHECK(none.failure.find("straight: ") == 0);
  CHECK(none.failure.find("sampled: no path within 1 RRTConnect iterations") != std::string::npos);

  JointPathRequest bad = request_m_to_n(c.scene);
  bad.start_normal = Eigen::Vector3d::Zero();
  CHECK_THROWS(p.plan(c.scene, bad));
  bad = request_m_to_n(c.scene);
  bad.goal = Eigen::VectorXd::Zero(6);
  CHECK_THROWS(p.plan(c.scene, bad));
}

TEST_MAIN()
