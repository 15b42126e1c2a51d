nsteer_add_test(ultrasound_geometry_fit_test SOURCES image_geometry_test.cpp circle_fit_test.cpp
                DEPS nsteer::ultrasound LABELS unit)
nsteer_add_test(ultrasound_simulator_test SOURCES bmode_simulator_test.cpp
                DEPS nsteer::ultrasound nsteer::sim LABELS unit)
nsteer_add_test(ultrasound_tracker_test SOURCES target_tracker_test.cpp
                DEPS nsteer::ultrasound nsteer::sim LABELS unit)
nsteer_add_test(ultrasound_ncc_test SOURCES ncc_matcher_test.cpp
                DEPS nsteer::ultrasound opencv_imgproc LABELS unit)
