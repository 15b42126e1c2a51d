// launch_configs/sim_three_hosts.yaml on three network namespaces joined by a bridge, UDP only,
// simple (multicast) discovery: one short insertion completes across the "hosts".
#include <gtest/gtest.h>

#include "three_hosts.hpp"

TEST(ThreeHosts, MulticastDiscoveryOneInsertionCompletes) {
  nsteer::testing::run_three_host_insertion(nsteer::testing::Discovery::multicast);
}
