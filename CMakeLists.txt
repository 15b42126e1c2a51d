# nsteer: ultrasound- and force-guided flexible needle steering over Fast DDS.
# Layers: libs/ (pure algorithms, DDS-free) <- components/ (nodes, backends) <- tools/.
cmake_minimum_required(VERSION 3.25)
project(nsteer VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(NSTEER_BUILD_TESTS "Build unit, component and integration tests" ON)
option(NSTEER_BUILD_BENCH "Build Google Benchmark executables (not run by ctest)" ON)
option(NSTEER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# A host's share only (the Raspberry Pi's nid_driver, cross-built: deploy/toolchains/): these
# components, components/dds and the libraries they need; no tools, tests or benchmarks, and
# no OpenCV or zstd (libs/ultrasound and libs/mcap are left out when those are missing).
set(NSTEER_ONLY "" CACHE STRING "Build only these components, e.g. nid_driver (empty: everything)")
if(NSTEER_ONLY)
  set(NSTEER_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(NSTEER_BUILD_BENCH OFF CACHE BOOL "" FORCE)
endif()

include(cmake/nsteer.cmake)

# mold (Debian package mold) links the ~100 executables several times faster than GNU ld:
# measured 2.43 -> 0.34 s wall for bin/nsteer. Used when installed (deploy/install-deps.sh).
if(NOT CMAKE_CROSSCOMPILING)
  find_program(NSTEER_MOLD mold)
  if(NSTEER_MOLD)
    add_link_options(-fuse-ld=mold)
  endif()
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(CMAKE_CROSSCOMPILING)
  include(cmake/cross_yaml_cpp.cmake)
else()
  find_package(yaml-cpp REQUIRED)
endif()
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
if(NSTEER_ONLY)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
else()
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
endif()
if(NSTEER_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(NSTEER_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Every folder with a CMakeLists.txt is picked up, so adding a library or a component
# never edits this file. Order does not matter: targets are resolved at generate time.
add_subdirectory(idl)
nsteer_add_children(libs)
if(NSTEER_ONLY)
  add_subdirectory(components/dds)
  foreach(component ${NSTEER_ONLY})
    if(NOT EXISTS ${CMAKE_SOURCE_DIR}/components/${component}/CMakeLists.txt)
      message(FATAL_ERROR "NSTEER_ONLY: no component '${component}' under components/")
    endif()
    add_subdirectory(components/${component})
  endforeach()
else()
  nsteer_add_children(components)
  nsteer_add_children(tools)
endif()
include(cmake/rpi_cross.cmake)  # the Raspberry Pi's share, cross-built into <build>/rpi-arm64
if(NSTEER_BUILD_TESTS)
  add_subdirectory(tests)
endif()

nsteer_check_layers()
