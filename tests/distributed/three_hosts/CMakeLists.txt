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
