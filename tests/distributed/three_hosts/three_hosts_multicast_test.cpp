// launch_configs/sim_three_hosts.yaml on three network namespaces joined by a bridge, UDP only,
// simple (multicast) discovery: one short insertion completes across the "hosts". When the build
// cross-built the Pi's share (cmake/rpi_cross.cmake sets NSTEER_RPI_BIN_DIR), the Pi namespace
// runs that arm64 nid_driver under qemu-aarch64, talking DDS with the two amd64 hosts.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "three_hosts.hpp"

TEST(ThreeHosts, MulticastDiscoveryOneInsertionCompletes) {
  using nsteer::testing::PiShare;
  const char* rpi_bin = std::getenv("NSTEER_RPI_BIN_DIR");
  const bool arm64 = rpi_bin != nullptr && *rpi_bin != '\0';
  if (!arm64) {
    std::printf("the Pi's share runs natively: this build has no arm64 cross-build (cmake/rpi_cross.cmake)\n");
  }
  nsteer::testing::run_three_host_insertion(nsteer::testing::Discovery::multicast,
                                            arm64 ? PiShare::arm64_qemu : PiShare::native);
}
