// kin_core._core: the compiled part of kin_core. Python code imports kin_core, not this.
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "Kinematics core of oos: arm model (KDL), IK with limits, FCL collision scene, arm motion (OMPL).";
  py::register_exception<kin_core::InputError>(m, "InputError", PyExc_ValueError);
  kin_core::bindings::init_arm_model(m);
  kin_core::bindings::init_ik(m);
  kin_core::bindings::init_collision_scene(m);
  kin_core::bindings::init_workspace(m);
  kin_core::bindings::init_grasp_confirmer(m);
  kin_core::bindings::init_joint_path_checker(m);
  kin_core::bindings::init_joint_path_planner(m);
  kin_core::bindings::init_module_boxes(m);
}
