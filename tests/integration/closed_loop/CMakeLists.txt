# The closed loop in virtual time (tools/nsteer/src/closed_loop.*), compiled here with the CLI's
# JSON/output helpers and only the components it composes (not all of nsteer_cli).
set(_cli ${CMAKE_SOURCE_DIR}/tools/nsteer)
nsteer_add_test(closed_loop_test
  SOURCES closed_loop_test.cpp ${_cli}/src/closed_loop.cpp ${_cli}/src/experiment.cpp ${_cli}/src/command.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_sim_world_node,nsteer_phantom_motion_node,nsteer_robot_driver_node,nsteer_nid_driver_node,nsteer_em_tracker_node,nsteer_ft_sensor_node,nsteer_us_imager_node,nsteer_target_tracker_node,nsteer_needle_estimator_node,nsteer_steering_controller_node,nsteer_insertion_runner_node>"
       nsteer::msgs nsteer::sim
  LABELS integration)
target_include_directories(closed_loop_test PRIVATE ${_cli}/include ${_cli}/src)
