# The Raspberry Pi's share (nid_driver), cross-built for arm64 as part of the main build into
# <build>/rpi-arm64 (deploy/toolchains/rpi-arm64.cmake), so the multi-host test can run the
# real arm64 binary under qemu-user in the Pi's network namespace.
#   NSTEER_RPI_CROSS=AUTO (default): when the cross tool chain, qemu-aarch64 and the arm64
#                                    Fast DDS are installed (deploy/install-deps.sh does)
#   NSTEER_RPI_CROSS=ON / OFF        : required / never
include_guard(GLOBAL)
set(NSTEER_RPI_CROSS AUTO CACHE STRING "Cross-build the Raspberry Pi's share into <build>/rpi-arm64 (AUTO, ON, OFF)")
set(NSTEER_RPI_BIN_DIR "" CACHE INTERNAL "")
if(CMAKE_CROSSCOMPILING OR NSTEER_ONLY OR NSTEER_RPI_CROSS STREQUAL "OFF")
  return()
endif()
find_program(NSTEER_AARCH64_CXX aarch64-linux-gnu-g++)
find_program(NSTEER_QEMU_AARCH64 qemu-aarch64)
find_file(NSTEER_AARCH64_FASTRTPS libfastrtps.so PATHS /usr/lib/aarch64-linux-gnu NO_DEFAULT_PATH)
find_file(NSTEER_AARCH64_YAML_CPP NAMES libyaml-cpp.so.0.7 libyaml-cpp.so.0.8 PATHS /usr/lib/aarch64-linux-gnu NO_DEFAULT_PATH)
set(_missing "")
foreach(v NSTEER_AARCH64_CXX NSTEER_QEMU_AARCH64 NSTEER_AARCH64_FASTRTPS NSTEER_AARCH64_YAML_CPP)
  if(NOT ${v})
    list(APPEND _missing ${v})
  endif()
endforeach()
if(_missing)
  if(NSTEER_RPI_CROSS STREQUAL "ON")
    message(FATAL_ERROR "NSTEER_RPI_CROSS=ON but not found: ${_missing} (deploy/install-deps.sh installs "
                        "crossbuild-essential-arm64, qemu-user, libfastrtps-dev:arm64, libyaml-cpp0.7:arm64)")
  endif()
  message(STATUS "Raspberry Pi cross-build left out (not found: ${_missing})")
  return()
endif()
include(ExternalProject)
set(_rpi_dir ${CMAKE_BINARY_DIR}/rpi-arm64)
set(_launcher "")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(_launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
# With make, $(MAKE) joins the parent's job server (the outer -jN covers this build too).
if(CMAKE_GENERATOR MATCHES "Makefiles")
  set(_build_command $(MAKE) nsteer_nid_driver)
else()
  # Ninja has no job server: one job, beside the outer build's -jN, instead of ninja's default
  # nproc + 2. Its ~40 files start with the outer build and end long before it.
  set(_build_command ${CMAKE_COMMAND} --build ${_rpi_dir} --target nsteer_nid_driver -j 1)
endif()
ExternalProject_Add(rpi_arm64
  SOURCE_DIR ${CMAKE_SOURCE_DIR}
  BINARY_DIR ${_rpi_dir}
  CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${CMAKE_SOURCE_DIR}/deploy/toolchains/rpi-arm64.cmake
             -DNSTEER_ONLY=nid_driver -DCMAKE_BUILD_TYPE=Release ${_launcher}
  BUILD_COMMAND ${_build_command}
  BUILD_ALWAYS ON            # a source change must reach the arm64 binary too
  INSTALL_COMMAND ""
  USES_TERMINAL_BUILD OFF)
set(NSTEER_RPI_BIN_DIR ${_rpi_dir}/bin CACHE INTERNAL "")
message(STATUS "Raspberry Pi share cross-built into ${_rpi_dir} (nid_driver, arm64)")
