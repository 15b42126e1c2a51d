nsteer_add_test(health_monitor_test SOURCES health_monitor_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_health_monitor_node>" nsteer::msgs LABELS component)
target_compile_definitions(health_monitor_test PRIVATE NSTEER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(health_monitor_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/support/include)
