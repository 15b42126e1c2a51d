# bench_dds: hop latency nsteer vs bare Fast DDS, shared memory and UDP between network
# namespaces (bench_dds.cpp says how). bench_dds_echo is its far end.
if(NOT NSTEER_BUILD_BENCH)
  return()
endif()
add_executable(bench_dds_echo bench_dds_echo.cpp)
target_link_libraries(bench_dds_echo PRIVATE nsteer::dds nsteer::msgs)
_nsteer_common(bench_dds_echo)
nsteer_add_bench(bench_dds SOURCES bench_dds.cpp ${CMAKE_SOURCE_DIR}/tests/distributed/three_hosts/netns_lab.cpp
  DEPS nsteer::dds nsteer::msgs)
target_compile_definitions(bench_dds PRIVATE NSTEER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(bench_dds bench_dds_echo)
# bench_secure_discovery: discovery time and idle CPU of N participant processes, plain or with
# DDS Security (deploy/README.md, "DDS Security"); a measuring tool run by hand.
add_executable(bench_secure_discovery bench_secure_discovery.cpp)
target_link_libraries(bench_secure_discovery PRIVATE nsteer::dds nsteer::msgs)
target_compile_definitions(bench_secure_discovery PRIVATE NSTEER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
_nsteer_common(bench_secure_discovery)
