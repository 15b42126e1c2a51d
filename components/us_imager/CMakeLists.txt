find_package(OpenCV REQUIRED COMPONENTS videoio)
nsteer_add_component(us_imager
  SOURCES src/us_imager_node.cpp src/image_sequence.cpp src/igtl_image.cpp
  MAIN src/main.cpp
  DEPS nsteer::ultrasound nsteer::devices nsteer::msgs opencv_imgcodecs opencv_videoio)
