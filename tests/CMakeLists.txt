# gtest main shared by every test: maps "all cases skipped" to exit code 77 so ctest reports
# the test as skipped, never passed.
add_library(nsteer_test_main STATIC support/test_main.cpp)
target_link_libraries(nsteer_test_main PUBLIC GTest::gtest)
# One precompiled header for every test (nsteer_add_test reuses it): gtest, Eigen and yaml-cpp
# parsed once. 10 random test files compiled with / without it on a quiet machine: 58.8 / 75.7 s
# CPU (−22 %, 14 Dec 2026); building it costs 16 s once. Built with the tests' own flags; a test compiled with
# other flags (a sanitizer, another -O) finds it invalid and parses the headers as before.
# Public: a test without Eigen of its own still compiles the header's text if the PCH is not used.
target_include_directories(nsteer_test_main SYSTEM PUBLIC $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>
                                                          $<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>)
_nsteer_common(nsteer_test_main)
target_precompile_headers(nsteer_test_main PRIVATE
  <algorithm> <chrono> <cmath> <cstdint> <filesystem> <fstream> <functional> <map> <memory> <optional>
  <set> <sstream> <string> <thread> <vector>
  <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <yaml-cpp/yaml.h>)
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
