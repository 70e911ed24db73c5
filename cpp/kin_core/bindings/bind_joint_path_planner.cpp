#include <mutex>

#include "bindings.hpp"
#include "kin_core/joint_path_planner.hpp"

namespace kin_core::bindings {
namespace {

// The planner plus a lock: it owns an IK solver (not thread-safe), and plan() releases the GIL.
struct LockedJointPathPlanner {
  LockedJointPathPlanner(std::shared_ptr<const ArmModel> arm, JointPathPlannerOptions options)
      : planner(std::move(arm), options) {}
  JointPathPlanner planner;
  std::mutex mutex;
};

// JointPathPlan with its check in Python's words.
struct JointPathPlanView {
  JointPathPlan plan;
  JointPathCheckView check;
};

}  // namespace

void init_joint_path_planner(py::module_& m) {
  py::class_<JointPathPlannerOptions>(m, "JointPathPlannerOptions", "Tunables of JointPathPlanner.")
      .def(py::init<>())
      .def_readwrite("max_step", &JointPathPlannerOptions::max_step, "The checker's, metres.")
      .def_readwrite("retreat", &JointPathPlannerOptions::retreat, "Retreat / approach distance, metres.")
      .def_readwrite("line_step", &JointPathPlannerOptions::line_step,
                     "Spacing of the IK waypoints along a retreat or approach, metres.")
      .def_readwrite("max_iterations", &JointPathPlannerOptions::max_iterations, "RRTConnect iterations.")
      .def_readwrite("max_seconds", &JointPathPlannerOptions::max_seconds, "RRTConnect wall time (safety net).")
      .def_readwrite("range", &JointPathPlannerOptions::range, "RRTConnect's longest step, radians (0: OMPL's).")
      .def_readwrite("random_seed", &JointPathPlannerOptions::random_seed)
      .def_readwrite("simplify_rounds", &JointPathPlannerOptions::simplify_rounds);

  py::class_<JointPathPlanView>(m, "JointPathPlan", "A planned arm motion, or why there is none.")
      .def_property_readonly("success", [](const JointPathPlanView& v) { return v.plan.success; })
      .def("__bool__", [](const JointPathPlanView& v) { return v.plan.success; })
      .def_property_readonly(
          "strategy", [](const JointPathPlanView& v) { return strategy_name(v.plan.strategy); },
          "'straight', 'retreat_approach', 'sampled', or 'none' on failure.")
      .def_property_readonly("path", [](const JointPathPlanView& v) { return v.plan.path; },
                             "Waypoints (M, dof), start first, goal last; (0, dof) on failure.")
      .def_readonly("check", &JointPathPlanView::check, "The check of the path (on failure: of the last tried).")
      .def_property_readonly("failure", [](const JointPathPlanView& v) { return v.plan.failure; },
                             "Why, strategy by strategy; '' on success.")
      .def_property_readonly("iterations", [](const JointPathPlanView& v) { return v.plan.iterations; },
                             "RRTConnect iterations used (0 if it did not run).")
      .def("__repr__", [](const JointPathPlanView& v) {
        return std::string("JointPathPlan(") + strategy_name(v.plan.strategy) + ", " +
               std::to_string(v.plan.path.rows()) + " waypoints" + (v.plan.success ? "" : ": " + v.plan.failure) + ")";
      });

  py::class_<LockedJointPathPlanner>(
      m, "JointPathPlanner",
      "A collision-free joint path for one arm motion: straight; else retreat along the face normal and "
      "approach through the stow configuration; else RRTConnect (OMPL), simplified, re-checked.")
      .def(py::init<std::shared_ptr<const ArmModel>, JointPathPlannerOptions>(), py::arg("arm"),
           py::arg("options") = JointPathPlannerOptions{})
      .def_property_readonly("options", [](const LockedJointPathPlanner& p) { return p.planner.options(); })
      .def(
          "plan",
          [](LockedJointPathPlanner& p, const CollisionScene& scene, const Eigen::Matrix4d& base,
             const Eigen::VectorXd& start, const Eigen::VectorXd& goal, const std::optional<GraspedModule>& grasped,
             const std::vector<int>& touched, const std::optional<Eigen::Vector3d>& start_normal,
             const std::optional<Eigen::Vector3d>& goal_normal, const std::optional<Eigen::VectorXd>& stow) {
            JointPathRequest r;
            r.base = checked_pose(base, "base");
            r.start = start;
            r.goal = goal;
            r.contacts = MotionContacts{grasped, touched};
            r.start_normal = start_normal;
            r.goal_normal = goal_normal;
            r.stow = stow;
            JointPathPlan plan;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(p.mutex);
              plan = p.planner.plan(scene, r);
            }
            return JointPathPlanView{plan, view_of(p.planner.checker(), plan.check)};
          },
          py::arg("scene"), py::arg("base"), py::arg("start"), py::arg("goal"), py::arg("grasped") = py::none(),
          py::arg("touched") = std::vector<int>{}, py::arg("start_normal") = py::none(),
          py::arg("goal_normal") = py::none(), py::arg("stow") = py::none(),
          "A path from start to goal (dof,) for the arm mounted at base (4, 4) in scene, the grasped module "
          "held, the tool's tip allowed into the modules tagged in touched; start_normal and goal_normal (3,) "
          "are the outward normals (client frame) of the faces the tool touches at the ends, stow the safe "
          "configuration (dof,). Deterministic for given options; the GIL is released.");
}

}  // namespace kin_core::bindings
