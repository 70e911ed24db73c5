# kin_core: arm model (KDL), inverse kinematics, collision scene (FCL), workspace model,
# joint-space motion (path check, OMPL planner).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(orocos_kdl 1.5 REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(Threads REQUIRED)
find_package(ompl 1.5 REQUIRED)
# Debian's omplConfig.cmake lists, in OMPL_LIBRARIES, the Boost libraries OMPL was built
# with as .so files of -dev packages it does not depend on; libompl.so itself links them.
# So link OMPL's own library only.
find_library(OOS_OMPL_LIBRARY NAMES ompl PATHS ${OMPL_LIBRARY_DIRS} NO_DEFAULT_PATH REQUIRED)

add_library(kin_core STATIC
  src/arm_model.cpp
  src/ik_solver_pos_lma_jl.cpp
  src/batch_ik.cpp
  src/collision_scene.cpp
  src/elbow_swivel_check.cpp
  src/elbow_swivel_turn.cpp
  src/cell_occupancy.cpp
  src/grasp_confirmer.cpp
  src/servicer_pose.cpp
  src/workspace_model.cpp
  src/pose_grid.cpp
  src/workspace_model_builder.cpp
  src/joint_path_checker.cpp
  src/joint_path_planner.cpp
  src/module_boxes.cpp
)
target_include_directories(kin_core PUBLIC include ${orocos_kdl_INCLUDE_DIRS})
target_include_directories(kin_core SYSTEM PRIVATE ${OMPL_INCLUDE_DIR})
target_link_libraries(kin_core PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} fcl Threads::Threads
                      ${OOS_OMPL_LIBRARY})
target_compile_options(kin_core PRIVATE -Wall -Wextra)

if(OOS_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(OOS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
