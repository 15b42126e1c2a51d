nsteer_add_test(insertion_runner_test SOURCES insertion_runner_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_insertion_runner_node>" nsteer::msgs LABELS component TIMEOUT 60)
target_compile_definitions(insertion_runner_test PRIVATE
  NSTEER_IR_README="${CMAKE_SOURCE_DIR}/components/insertion_runner/README.md")
target_include_directories(insertion_runner_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/support/include)
