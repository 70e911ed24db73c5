foreach(name arm_model ik_solver_pos_lma_jl batch_ik cell_occupancy collision_scene elbow_swivel_check
    elbow_swivel_turn grasp_confirmer
    workspace_model joint_path_checker joint_path_planner)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE kin_core)
  add_test(NAME ${name} COMMAND test_${name})
endforeach()
add_executable(bench_ik_cpp bench_ik_cpp.cpp)
add_executable(bench_workspace_cpp bench_workspace_cpp.cpp)
target_link_libraries(bench_workspace_cpp PRIVATE kin_core)
target_link_libraries(bench_ik_cpp PRIVATE kin_core)
