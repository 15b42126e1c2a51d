file(GLOB sim_backend_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# Whole archives: the components register themselves from static initialisers.
nsteer_add_test(sim_backends_test SOURCES ${sim_backend_tests}
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_robot_driver_node,nsteer_em_tracker_node,nsteer_ft_sensor_node,nsteer_sim_world_node,nsteer_phantom_motion_node>"
       nsteer::msgs LABELS component)
target_compile_definitions(sim_backends_test PRIVATE NSTEER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(sim_backends_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/support/include)
