# gtest main shared by every test: maps "all cases skipped" to exit code 77 so ctest reports
# the test as skipped, never passed.
add_library(nsteer_test_main STATIC support/test_main.cpp)
target_link_libraries(nsteer_test_main PUBLIC GTest::gtest)
# The component-test harness (tests/support/README.md): nsteer::test_support.
add_subdirectory(support)

add_subdirectory(fakes)  # fake devices for the driver tests (libs/devices clients)
nsteer_add_children(unit)
nsteer_add_children(component)
nsteer_add_children(integration)
nsteer_add_children(distributed)
nsteer_add_children(recording)
nsteer_add_children(bench)
add_subdirectory(console)  # the operator console (components/console)
add_subdirectory(fuzz)     # libFuzzer target for the launch-file parser (clang only)
