# yaml-cpp for a cross build. Debian's libyaml-cpp-dev is not multiarch-installable (it cannot be
# installed for arm64 next to the amd64 one), but its runtime library libyaml-cpp0.7 is, and the
# headers in /usr/include/yaml-cpp are the same for every architecture. So: the target
# architecture's libyaml-cpp.so.0.7 and the shared headers, as the imported target `yaml-cpp`
# that libs/runtime links. A target-architecture yaml-cpp CMake package, if there is one, wins.
include_guard(GLOBAL)
find_package(yaml-cpp QUIET CONFIG)
if(TARGET yaml-cpp)
  return()
endif()
find_library(NSTEER_CROSS_YAML_CPP NAMES yaml-cpp libyaml-cpp.so.0.8 libyaml-cpp.so.0.7
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} NO_DEFAULT_PATH)
find_path(NSTEER_CROSS_YAML_CPP_INCLUDE yaml-cpp/yaml.h PATHS /usr/include NO_DEFAULT_PATH)
if(NOT NSTEER_CROSS_YAML_CPP OR NOT NSTEER_CROSS_YAML_CPP_INCLUDE)
  message(FATAL_ERROR "cross build: no yaml-cpp for ${CMAKE_LIBRARY_ARCHITECTURE} (library: "
                      "${NSTEER_CROSS_YAML_CPP}, headers: ${NSTEER_CROSS_YAML_CPP_INCLUDE}); install "
                      "libyaml-cpp0.7:<arch> and libyaml-cpp-dev (deploy/install-deps.sh --rpi-cross)")
endif()
add_library(yaml-cpp SHARED IMPORTED GLOBAL)
set_target_properties(yaml-cpp PROPERTIES IMPORTED_LOCATION ${NSTEER_CROSS_YAML_CPP}
                                          INTERFACE_INCLUDE_DIRECTORIES ${NSTEER_CROSS_YAML_CPP_INCLUDE})
