// One short simulated insertion with launch_configs/sim_three_hosts.yaml spread over three
// network namespaces (NetnsLab): `nsteer launch FILE --host H` on each "host", as the lab runs
// it. Shared by the multicast and the discovery-server variants.
#pragma once

namespace nsteer::testing {

enum class Discovery {
  multicast,         // simple discovery, multicast routes on every link
  discovery_server,  // no multicast at all; `fastdds discovery` on cell_pc, clients everywhere
};

// What runs in the Pi's namespace.
enum class PiShare {
  native,          // `nsteer launch FILE --host rpi`, this machine's build
  arm64_qemu,      // the cross-built arm64 nsteer_nid_driver (<build>/rpi-arm64, env
                   // NSTEER_RPI_BIN_DIR) under qemu-aarch64, started as the Pi's systemd unit does
};

// Runs the insertion and checks it with gtest assertions (GTEST_SKIP when network namespaces
// cannot be created here, or the arm64 build / qemu-aarch64 is missing for PiShare::arm64_qemu):
// the cell_pc share ends by itself with exit code 0 and the targeting error, the us_pc and rpi
// shares ran throughout and stop cleanly.
void run_three_host_insertion(Discovery discovery, PiShare pi = PiShare::native);

}  // namespace nsteer::testing
