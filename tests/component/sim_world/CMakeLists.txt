nsteer_add_test(sim_world_test SOURCES sim_world_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_sim_world_node>" nsteer::msgs nsteer::sim LABELS component TIMEOUT 60)
target_compile_definitions(sim_world_test PRIVATE
  NSTEER_SW_README="${CMAKE_SOURCE_DIR}/components/sim_world/README.md")
target_include_directories(sim_world_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/support/include)
