# Cross-build for the Raspberry Pi (64-bit Raspberry Pi OS / Debian 12 arm64) on a Debian 12
# amd64 machine, with Debian's cross compiler and the arm64 builds of the libraries installed
# next to the amd64 ones (multiarch; deploy/install-deps.sh does both):
#   cmake -S . -B build-rpi -DCMAKE_TOOLCHAIN_FILE=deploy/toolchains/rpi-arm64.cmake \
#         -DNSTEER_ONLY=nid_driver -DCMAKE_BUILD_TYPE=Release
#   cmake --build build-rpi          # -> build-rpi/bin/nsteer_nid_driver (aarch64 ELF)
# The main build does this by itself into <build>/rpi-arm64 when the tool chain is installed
# (NSTEER_RPI_CROSS, top-level CMakeLists.txt). Run on the build machine with qemu-user:
#   qemu-aarch64 build-rpi/bin/nsteer_nid_driver --launch FILE --process nid
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# Debian multiarch: arm64 libraries live in /usr/lib/aarch64-linux-gnu, their (architecture-
# independent) headers in /usr/include, shared with the amd64 packages.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)   # fastddsgen and cmake run on the build machine
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
find_program(NSTEER_QEMU_AARCH64 qemu-aarch64)
if(NSTEER_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${NSTEER_QEMU_AARCH64})
endif()
# pkg-config (Fast DDS's CMake package looks OpenSSL up with it): the arm64 .pc files only.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
# -O2 (Debian's own optimisation level) rather than CMake's Release -O3: quicker to build, and
# nid_driver's 125 Hz loop does not need more.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "C++ flags of a Release build")
