// One short simulated insertion with launch_configs/sim_three_hosts.yaml spread over three
// network namespaces (NetnsLab): `nsteer launch FILE --host H` on each "host", as the lab runs
// it. Shared by the multicast and the discovery-server variants.
#pragma once

namespace nsteer::testing {

enum class Discovery {
  multicast,         // simple discovery, multicast routes on every link
  discovery_server,  // no multicast at all; `fastdds discovery` on cell_pc, clients everywhere
};

// Runs the insertion and checks it with gtest assertions (GTEST_SKIP when network namespaces
// cannot be created here): the cell_pc share ends by itself with exit code 0 and the targeting
// error, the us_pc and rpi shares ran throughout and stop cleanly.
void run_three_host_insertion(Discovery discovery);

}  // namespace nsteer::testing
