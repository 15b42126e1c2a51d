# Every test here includes tests/support/include/nsteer/testing/component_checks.hpp (via support.hpp).
include_directories(${CMAKE_SOURCE_DIR}/tests/support/include)
nsteer_add_test(drivers_ft_sensor_test SOURCES ft_sensor_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_ft_sensor_node>" nsteer::fakes LABELS drivers component TIMEOUT 60)
nsteer_add_test(drivers_em_tracker_test SOURCES em_tracker_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_em_tracker_node>" nsteer::fakes LABELS drivers component TIMEOUT 60)
nsteer_add_test(drivers_robot_driver_test SOURCES robot_driver_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_robot_driver_node>" nsteer::fakes LABELS drivers component TIMEOUT 60)
# phantom_motion's `ur` backend (part of the component).
nsteer_add_test(drivers_phantom_ur_arm_test SOURCES phantom_ur_arm_test.cpp
  DEPS nsteer::phantom_motion nsteer::devices nsteer::fakes LABELS drivers component TIMEOUT 60)
nsteer_add_test(drivers_nid_driver_test SOURCES nid_driver_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_nid_driver_node>" nsteer::fakes LABELS drivers component TIMEOUT 60)
