// ArmModel: forward kinematics against hand-computed poses, limits, capsules, validation.
#include "check.hpp"
#include "kin_core/errors.hpp"

using kin_core::ArmModel;

static Eigen::VectorXd joints(std::initializer_list<double> degrees) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(degrees.size()));
  Eigen::Index i = 0;
  for (double d : degrees) q(i++) = d * M_PI / 180.0;
  return q;
}

TEST(forward_at_zero_points_straight_up) {
  const ArmModel arm(check::lwr4());
  const Eigen::Isometry3d t = arm.forward(Eigen::VectorXd::Zero(7));
  CHECK((t.translation() - Eigen::Vector3d(0, 0, 0.3105 + 0.40 + 0.39 + 0.078 + 0.12)).norm() < 1e-12);
  CHECK(t.linear().isIdentity(1e-12));
  CHECK_NEAR(arm.reach(), 1.2985, 1e-12);
}

TEST(forward_shoulder_at_90_degrees_points_along_minus_x) {
  // a2 turns about -y: +90 deg takes the arm's z axis to -x; the rest (0.988 m) lies along -x.
  const ArmModel arm(check::lwr4());
  const Eigen::Isometry3d t = arm.forward(joints({0, 90, 0, 0, 0, 0, 0}));
  CHECK((t.translation() - Eigen::Vector3d(-0.988, 0, 0.3105)).norm() < 1e-12);
  CHECK((t.linear().col(2) - Eigen::Vector3d(-1, 0, 0)).norm() < 1e-12);
}

TEST(forward_elbow_at_90_with_base_turned) {
  // a3 (+y) at 90 deg puts the last 0.588 m along +x; a1 at 90 deg turns that to +y.
  const ArmModel arm(check::lwr4());
  const Eigen::Isometry3d t = arm.forward(joints({90, 0, 0, 90, 0, 0, 0}));
  CHECK((t.translation() - Eigen::Vector3d(0, 0.588, 0.7105)).norm() < 1e-12);
  CHECK((t.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm() < 1e-12);
}

TEST(limits_and_joint_checks) {
  const ArmModel arm(check::lwr4());
  CHECK(arm.within_limits(joints({170, 120, -170, -120, 0, 0, 0})));
  CHECK(!arm.within_limits(joints({0, 121, 0, 0, 0, 0, 0})));
  CHECK_THROWS(arm.forward(Eigen::VectorXd::Zero(6)));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q(3) = std::nan("");
  CHECK_THROWS(arm.forward(q));
}

TEST(capsules_follow_the_links) {
  const ArmModel arm(check::lwr4());
  const auto c = arm.capsules(Eigen::VectorXd::Zero(7));
  CHECK(c.size() == 5);  // base, upper arm, forearm, flange, tool; zero-length links have none
  CHECK((c.front().a - Eigen::Vector3d::Zero()).norm() < 1e-12);
  CHECK((c.back().b - Eigen::Vector3d(0, 0, 1.2985)).norm() < 1e-12);
  CHECK_NEAR(c[1].radius, 0.065, 1e-12);
}

TEST(invalid_descriptions_name_the_field) {
  auto bad_axis = check::lwr4();
  bad_axis.segments[2].axis = Eigen::Vector3d(0, 0.6, 0.8);
  auto bad_limits = check::lwr4();
  bad_limits.segments[1].lower = 1.0;
  bad_limits.segments[1].upper = 0.5;
  auto bad_body = check::lwr4();
  bad_body.servicer_body.size = Eigen::Vector3d(0.5, -1, 0.5);
  for (const auto& [desc, field] : {std::pair{bad_axis, "segments[2].axis"},
                                    std::pair{bad_limits, "segments[1].lower/upper"},
                                    std::pair{bad_body, "servicer_body.size"}}) {
    bool named = false;
    try {
      ArmModel a(desc);
    } catch (const kin_core::InputError& e) {
      named = std::string(e.what()).find(field) != std::string::npos;
    }
    CHECK(named);
  }
}

TEST_MAIN()
