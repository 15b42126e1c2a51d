# launch_configs/sim_gelatin.yaml over DDS processes via `nsteer launch`: a short real-time
# insertion (target moved closer, faster insertion) must end by itself with the targeting error.
nsteer_add_test(sim_launch_test SOURCES sim_launch_test.cpp DEPS nsteer::test_support yaml-cpp
  LABELS integration TIMEOUT 240 RUN_SERIAL)
add_dependencies(sim_launch_test nsteer)
foreach(c sim_world phantom_motion robot_driver nid_driver em_tracker ft_sensor us_imager target_tracker
          needle_estimator steering_controller health_monitor recorder insertion_runner console)
  add_dependencies(sim_launch_test nsteer_${c})
endforeach()
