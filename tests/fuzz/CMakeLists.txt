# libFuzzer target for the launch-file parser: bin/launch_fuzz, built with clang++ whatever the
# project's compiler (a custom command over the runtime sources it needs), only when clang++
# links -fsanitize=fuzzer here. launch_fuzz_test: a short deterministic run (-seed=1) from the
# seed corpus launch_configs/. Longer runs: docs/DEVELOPING.md.
find_program(NSTEER_FUZZ_CXX NAMES clang++ clang++-16 clang++-15 clang++-14)
if(NOT NSTEER_FUZZ_CXX)
  message(STATUS "launch_fuzz: no clang++, the fuzzer is not built")
  return()
endif()
set(_probe_src ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe.cpp)
file(WRITE ${_probe_src}
     "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
execute_process(COMMAND ${NSTEER_FUZZ_CXX} -fsanitize=fuzzer,address,undefined ${_probe_src}
                        -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe
                RESULT_VARIABLE _fuzz_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _fuzz_ok EQUAL 0)
  message(STATUS "launch_fuzz: ${NSTEER_FUZZ_CXX} cannot link -fsanitize=fuzzer, the fuzzer is not built")
  return()
endif()

set(_rt ${CMAKE_SOURCE_DIR}/libs/runtime)
set(_sources ${CMAKE_CURRENT_SOURCE_DIR}/launch_fuzz.cpp ${_rt}/src/launch.cpp ${_rt}/src/params.cpp
             ${_rt}/src/component.cpp)
set(_fuzzer ${CMAKE_BINARY_DIR}/bin/launch_fuzz)
add_custom_command(
  OUTPUT ${_fuzzer}
  COMMAND ${NSTEER_FUZZ_CXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
          -I${_rt}/include ${_sources} -lyaml-cpp -o ${_fuzzer}
  DEPENDS ${_sources} ${_rt}/include/nsteer/runtime/launch.hpp ${_rt}/include/nsteer/runtime/params.hpp
          ${_rt}/include/nsteer/runtime/component.hpp
  COMMENT "Building the libFuzzer target launch_fuzz with ${NSTEER_FUZZ_CXX}"
  VERBATIM)
add_custom_target(launch_fuzz ALL DEPENDS ${_fuzzer})

# 1000 runs from the seed corpus, seed 1, into a fresh work folder (new inputs never touch
# launch_configs/).
set(_work ${CMAKE_CURRENT_BINARY_DIR}/launch_fuzz_corpus)
add_test(NAME launch_fuzz_test
         COMMAND sh -c "rm -rf '${_work}' && mkdir -p '${_work}' && '${_fuzzer}' -runs=1000 -seed=1 -max_len=8192 '${_work}' '${CMAKE_SOURCE_DIR}/launch_configs'"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(launch_fuzz_test PROPERTIES LABELS "safety" TIMEOUT 300)
