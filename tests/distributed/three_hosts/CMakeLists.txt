# Multi-host tests: launch_configs/sim_three_hosts.yaml on three network namespaces (needs
# CAP_NET_ADMIN / CAP_SYS_ADMIN; skipped with the reason otherwise). Each runs a whole simulated
# system in real time, so they run alone (RUN_SERIAL).
add_library(nsteer_three_hosts STATIC netns_lab.cpp three_hosts.cpp)
target_link_libraries(nsteer_three_hosts PUBLIC nsteer::test_support yaml-cpp GTest::gtest)
_nsteer_common(nsteer_three_hosts)

set(three_host_components sim_world phantom_motion robot_driver nid_driver em_tracker ft_sensor us_imager
    target_tracker needle_estimator steering_controller health_monitor recorder insertion_runner)
nsteer_add_test(three_hosts_multicast_test SOURCES three_hosts_multicast_test.cpp DEPS nsteer_three_hosts
  LABELS distributed TIMEOUT 180 RUN_SERIAL)
# Without multicast anywhere (nftables drops it in every namespace): needs nft (nftables).
nsteer_add_test(three_hosts_discovery_server_test SOURCES three_hosts_discovery_server_test.cpp
  DEPS nsteer_three_hosts LABELS distributed TIMEOUT 180 RUN_SERIAL)
foreach(t three_hosts_multicast_test three_hosts_discovery_server_test)
  add_dependencies(${t} nsteer)
  foreach(c ${three_host_components})
    add_dependencies(${t} nsteer_${c})
  endforeach()
endforeach()
# The Pi's share cross-built for arm64 (cmake/rpi_cross.cmake): the multicast variant runs it
# under qemu-aarch64 in the Pi's namespace.
# qemu-user 7.2 lacks IP_MULTICAST_IF: an arm64 LD_PRELOAD shim makes that one call succeed
# (qemu_multicast_if_shim.c says why that is safe in the Pi's namespace).
if(NSTEER_RPI_BIN_DIR)
  find_program(NSTEER_AARCH64_CC aarch64-linux-gnu-gcc REQUIRED)
  set(shim ${CMAKE_CURRENT_BINARY_DIR}/qemu_multicast_if_shim.so)
  add_custom_command(OUTPUT ${shim}
    COMMAND ${NSTEER_AARCH64_CC} -O2 -Wall -Wextra -Werror -shared -fPIC -o ${shim}
            ${CMAKE_CURRENT_SOURCE_DIR}/qemu_multicast_if_shim.c -ldl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/qemu_multicast_if_shim.c
    COMMENT "arm64 LD_PRELOAD shim for qemu-aarch64 (IP_MULTICAST_IF)")
  add_custom_target(qemu_multicast_if_shim ALL DEPENDS ${shim})
  add_dependencies(three_hosts_multicast_test rpi_arm64 qemu_multicast_if_shim)
  set_property(TEST three_hosts_multicast_test APPEND PROPERTY ENVIRONMENT
               "NSTEER_RPI_BIN_DIR=${NSTEER_RPI_BIN_DIR}" "NSTEER_QEMU_SHIM=${shim}")
endif()
