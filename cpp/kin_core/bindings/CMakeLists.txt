# The Python module oos.kin_core._core: thin pybind11 bindings, one file per header.
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core
  module.cpp
  bind_arm_model.cpp
  bind_ik.cpp
  bind_collision_scene.cpp
  bind_workspace.cpp
  bind_grasp_confirmer.cpp
  bind_joint_path_checker.cpp
  bind_joint_path_planner.cpp
  bind_module_boxes.cpp
)
target_link_libraries(_core PRIVATE kin_core)
install(TARGETS _core DESTINATION oos/kin_core)
