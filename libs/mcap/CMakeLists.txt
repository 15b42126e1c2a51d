# MCAP container files (https://mcap.dev/spec): writer with zstd chunks and a full summary,
# a validating reader that names the byte offset of every problem, and recovery of files cut
# short. DDS-free: the recorder (components/recorder) and `nsteer record|replay|bag` build on it.
if(NSTEER_ONLY)
  find_package(zstd QUIET CONFIG)
  if(NOT zstd_FOUND)
    message(STATUS "libs/mcap left out: no zstd for this build (NSTEER_ONLY=${NSTEER_ONLY})")
    return()
  endif()
else()
  find_package(zstd REQUIRED CONFIG)
endif()
nsteer_add_library(mcap
  SOURCES src/crc32.cpp src/record_codec.cpp src/io.cpp src/writer.cpp src/reader.cpp src/scan.cpp src/recover.cpp
  DEPS zstd::libzstd_shared)
