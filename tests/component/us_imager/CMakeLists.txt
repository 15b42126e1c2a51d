find_package(OpenCV REQUIRED COMPONENTS videoio)
nsteer_add_test(us_imager_node_test SOURCES us_imager_node_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_us_imager_node>" nsteer::ultrasound nsteer::msgs opencv_imgcodecs opencv_videoio
  LABELS component)
target_compile_definitions(us_imager_node_test PRIVATE
  NSTEER_USI_README="${CMAKE_SOURCE_DIR}/components/us_imager/README.md")
# The openigtlink backend against the fake OpenIGTLink server on loopback, in real time.
nsteer_add_test(us_imager_openigtlink_test SOURCES us_imager_openigtlink_test.cpp
  DEPS "$<LINK_LIBRARY:WHOLE_ARCHIVE,nsteer_us_imager_node>" nsteer::msgs nsteer::fakes LABELS drivers component TIMEOUT 60)
target_compile_definitions(us_imager_openigtlink_test PRIVATE
  NSTEER_USI_README="${CMAKE_SOURCE_DIR}/components/us_imager/README.md")
if(TARGET nsteer_us_imager AND TARGET nsteer::test_support)
  nsteer_add_test(us_imager_dds_test SOURCES us_imager_dds_test.cpp
    DEPS nsteer::test_support nsteer::msgs opencv_imgcodecs LABELS component TIMEOUT 60)
  add_dependencies(us_imager_dds_test nsteer_us_imager)
endif()
target_include_directories(us_imager_openigtlink_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/support/include)
