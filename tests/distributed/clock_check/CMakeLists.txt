# The remote-clock check of `nsteer launch` with a real (test-hook) clock offset, on one machine.
nsteer_add_test(clock_check_test SOURCES clock_check_test.cpp DEPS nsteer::test_support LABELS distributed TIMEOUT 60)
add_dependencies(clock_check_test nsteer nsteer_phantom_motion nsteer_nid_driver)
