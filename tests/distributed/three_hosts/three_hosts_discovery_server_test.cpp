// launch_configs/sim_three_hosts.yaml on three network namespaces without multicast: every
// participant is a client of `fastdds discovery` on cell_pc (the recorder a SUPER_CLIENT), and
// one short insertion completes across the "hosts".
#include <gtest/gtest.h>

#include "three_hosts.hpp"

TEST(ThreeHosts, DiscoveryServerWithoutMulticastOneInsertionCompletes) {
  nsteer::testing::run_three_host_insertion(nsteer::testing::Discovery::discovery_server);
}
