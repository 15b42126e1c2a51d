# B-mode simulator and the paper's target tracker (DESIGN.md §9). DDS-free: OpenCV and Eigen only.
if(NSTEER_ONLY AND NOT OpenCV_FOUND)
  message(STATUS "libs/ultrasound left out: no OpenCV for this build (NSTEER_ONLY=${NSTEER_ONLY})")
  return()
endif()
nsteer_add_library(ultrasound
  SOURCES src/image_geometry.cpp src/bmode_simulator.cpp src/circle_fit.cpp src/ncc_matcher.cpp
          src/target_tracker.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgproc)
