# B-mode simulator and the paper's target tracker (DESIGN.md §9). DDS-free: OpenCV and Eigen only.
nsteer_add_library(ultrasound
  SOURCES src/image_geometry.cpp src/bmode_simulator.cpp src/circle_fit.cpp src/ncc_matcher.cpp
          src/target_tracker.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgproc)
