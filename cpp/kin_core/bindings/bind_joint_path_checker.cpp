#include "bindings.hpp"
#include "kin_core/joint_path_checker.hpp"

namespace kin_core::bindings {
namespace {

const char* outcome_name(JointPathCheck::Outcome o) {
  switch (o) {
    case JointPathCheck::Outcome::kFree:
      return "free";
    case JointPathCheck::Outcome::kCollision:
      return "collision";
    case JointPathCheck::Outcome::kJointLimit:
      return "joint_limit";
  }
  return "free";
}

}  // namespace

void init_joint_path_checker(py::module_& m) {
  py::class_<JointPathCheckView>(m, "JointPathCheck", "What a path check found (JointPathChecker.check).")
      .def_property_readonly("ok", [](const JointPathCheckView& v) { return v.check.ok(); })
      .def("__bool__", [](const JointPathCheckView& v) { return v.check.ok(); })
      .def_property_readonly(
          "outcome", [](const JointPathCheckView& v) { return outcome_name(v.check.outcome); },
          "'free', 'collision' or 'joint_limit'.")
      .def_property_readonly("samples", [](const JointPathCheckView& v) { return v.check.samples; },
                             "Configurations checked.")
      .def_property_readonly("segment", [](const JointPathCheckView& v) { return v.check.segment; },
                             "Collision: the segment of the first colliding sample; joint limit: the waypoint; else -1.")
      .def_property_readonly("fraction", [](const JointPathCheckView& v) { return v.check.fraction; },
                             "Collision: where on that segment, 0..1.")
      .def_property_readonly(
          "q", [](const JointPathCheckView& v) -> py::object { return v.check.ok() ? py::none() : py::cast(v.check.q); },
          "The colliding sample or the waypoint beyond its limits (dof,), or None when free.")
      .def_property_readonly(
          "collision",
          [](const JointPathCheckView& v) -> py::object {
            if (v.check.outcome != JointPathCheck::Outcome::kCollision) return py::none();
            return py::cast(v.check.collision);
          },
          "What hit what (Collision), or None.")
      .def_property_readonly("joint", [](const JointPathCheckView& v) { return v.check.joint; },
                             "Joint limit: the joint beyond its limits, else -1.")
      .def_readonly("part", &JointPathCheckView::part, "'link e1', 'grasped module 3', 'joint a2', or ''.")
      .def_readonly("obstacle", &JointPathCheckView::obstacle,
                    "'module 7', 'servicer body', 'link e1', 'joint limits', or ''.")
      .def_readonly("description", &JointPathCheckView::description)
      .def("__repr__", [](const JointPathCheckView& v) { return "JointPathCheck(" + v.description + ")"; });

  py::class_<JointPathChecker, std::shared_ptr<JointPathChecker>>(
      m, "JointPathChecker",
      "Collision check of a joint-space path, sampled so that no point of a link or of the grasped module "
      "travels more than max_step between samples (JointPathChecker).")
      .def(py::init<std::shared_ptr<const ArmModel>, double>(), py::arg("arm"), py::arg("max_step") = 0.01)
      .def_property_readonly("max_step", &JointPathChecker::max_step, "Metres.")
      .def("joint_reach", &JointPathChecker::joint_reach, py::arg("grasped") = py::none(),
           "The sampling bound's R_i per joint (dof,), metres: the farthest any point joint i moves (links, "
           "grasped module) can be from the joint's origin.")
      .def(
          "sample_times",
          [](const JointPathChecker& c, const Eigen::VectorXd& q0, const Eigen::VectorXd& q1,
             const std::optional<GraspedModule>& grasped) {
            c.arm().check_joints(q0);
            c.arm().check_joints(q1);
            return c.sample_times(c.joint_reach(grasped), grasped, q0, q1);
          },
          py::arg("q0"), py::arg("q1"), py::arg("grasped") = py::none(),
          "Where on the segment q0 -> q1 (dof,) its samples after q0 lie: ascending t in (0, 1], the last 1.")
      .def("samples", &JointPathChecker::samples, py::arg("path"), py::arg("grasped") = py::none(),
           "Every configuration check() looks at (S, dof), in order, for path (M, dof).")
      .def(
          "check",
          [](const JointPathChecker& c, const CollisionScene& scene, const Eigen::Matrix4d& base,
             const RowMatrixXd& path, const std::optional<GraspedModule>& grasped, const std::vector<int>& touched) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            const MotionContacts contacts{grasped, touched};
            JointPathCheck r;
            {
              py::gil_scoped_release release;
              r = c.check(scene, b, path, contacts);
            }
            return view_of(c, r);
          },
          py::arg("scene"), py::arg("base"), py::arg("path"), py::arg("grasped") = py::none(),
          py::arg("touched") = std::vector<int>{},
          "Checks path (M, dof) waypoints, radians, for the arm mounted at base (4, 4) in scene: joint limits, "
          "then every sample in order (the grasped module held, the tool's tip allowed into the modules tagged "
          "in touched); names the first colliding sample.")
      .def(
          "check_batch",
          [](const JointPathChecker& c, const CollisionScene& scene, const Eigen::Matrix4d& base,
             const std::vector<RowMatrixXd>& paths, const std::optional<GraspedModule>& grasped,
             const std::vector<int>& touched, int threads) {
            const Eigen::Isometry3d b = checked_pose(base, "base");
            const MotionContacts contacts{grasped, touched};
            std::vector<JointPathCheck> found;
            {
              py::gil_scoped_release release;
              found = c.check_batch(scene, b, paths, contacts, threads);
            }
            std::vector<JointPathCheckView> out;
            out.reserve(found.size());
            for (const JointPathCheck& r : found) out.push_back(view_of(c, r));
            return out;
          },
          py::arg("scene"), py::arg("base"), py::arg("paths"), py::arg("grasped") = py::none(),
          py::arg("touched") = std::vector<int>{}, py::arg("threads") = 0,
          "check() of each path [(M_i, dof)] on all cores (threads=0), the GIL released; equals single calls.");
}

}  // namespace kin_core::bindings
