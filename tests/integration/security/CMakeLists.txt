# DDS Security (deploy/README.md, "DDS Security"): certificates made by
# deploy/security/make-certs.sh into a temporary folder by each test, never checked in.
# A participant without a certificate and one without write permission are kept out; bad
# security files stop a component (and nsteer launch) at start, naming the file and the cause.
nsteer_add_test(security_access_test SOURCES security_access_test.cpp DEPS nsteer::test_support nsteer::msgs
  LABELS security integration TIMEOUT 60)
nsteer_add_test(security_bad_input_test SOURCES security_bad_input_test.cpp DEPS nsteer::test_support
  LABELS security integration TIMEOUT 60)
add_dependencies(security_bad_input_test nsteer nsteer_robot_driver nsteer_health_monitor)
# launch_configs/sim_gelatin.yaml with `security: {dir: ...}`: the secure simulated system
# completes one short insertion (as sim_launch_test, every process with its own identity).
# NOT PASSING YET, so not part of the default run (make test): on the 2-core development machine
# the 14 secure processes (91 authentication handshakes at start, every sample encrypted) drive
# the load average to ~14 and nodes never report OK in time (deploy/README.md, "Not done yet").
# -DNSTEER_SECURE_SIM_TEST=ON registers it, to try on the lab machines.
option(NSTEER_SECURE_SIM_TEST "Register secure_sim_launch_test (the secure simulated insertion; not passing on 2 cores)" OFF)
if(NSTEER_SECURE_SIM_TEST)
  nsteer_add_test(secure_sim_launch_test SOURCES secure_sim_launch_test.cpp DEPS nsteer::test_support yaml-cpp
    LABELS security integration TIMEOUT 180 RUN_SERIAL)
  add_dependencies(secure_sim_launch_test nsteer)
  foreach(c sim_world phantom_motion robot_driver nid_driver em_tracker ft_sensor us_imager target_tracker
            needle_estimator steering_controller health_monitor recorder insertion_runner console)
    add_dependencies(secure_sim_launch_test nsteer_${c})
  endforeach()
endif()
