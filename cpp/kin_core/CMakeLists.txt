# kin_core: arm model (KDL), inverse kinematics, collision scene (FCL), workspace model.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(orocos_kdl 1.5 REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(Threads REQUIRED)

add_library(kin_core STATIC
  src/arm_model.cpp
  src/ik_solver_pos_lma_jl.cpp
  src/batch_ik.cpp
  src/collision_scene.cpp
  src/elbow_swivel_check.cpp
  src/cell_occupancy.cpp
  src/grasp_confirmer.cpp
  src/servicer_pose.cpp
  src/workspace_model.cpp
  src/pose_grid.cpp
  src/workspace_model_builder.cpp
)
target_include_directories(kin_core PUBLIC include ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(kin_core PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} fcl Threads::Threads)
target_compile_options(kin_core PRIVATE -Wall -Wextra)

if(OOS_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(OOS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
