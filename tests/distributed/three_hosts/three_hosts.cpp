#include "three_hosts.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/testing/component.hpp>
#include <nsteer/testing/launch_copy.hpp>

#include "netns_lab.hpp"

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr const char* kIp = "/usr/sbin/ip";

// sim_three_hosts.yaml with only what makes it short and private changed (as sim_launch_test
// does for sim_gelatin.yaml): its own domain, a target 25 mm deep, 4 mm/s, a run folder in dir.
fs::path write_short_launch_file(const fs::path& dir, int domain, Discovery discovery) {
  LaunchCopy launch("launch_configs/sim_three_hosts.yaml", domain);
  launch.set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
  launch.set("steering_controller", "v_tip_mps", YAML::Load("0.004"));
  launch.set("insertion_runner", "run_dir", YAML::Node((dir / "run").string()));
  launch.set("insertion_runner", "timeout_s", YAML::Load("60"));
  launch.set("recorder", "output", YAML::Node((dir / "run" / "recording.mcap").string()));
  if (discovery == Discovery::discovery_server) {
    launch.root()["qos_profile"] = "discovery_client";
    launch.root()["discovery_server"] = YAML::Load("{host: cell_pc, port: 11811}");
    launch.set("recorder", "participant_profile", YAML::Node("discovery_super_client"));
  }
  launch.set("recorder", "qos_file", YAML::Node(source_path("deploy/qos/nsteer.xml")));
  const fs::path file = dir / "sim_three_hosts_short.yaml";
  launch.write(file);
  return file;
}

// The ELF machine of an executable: 62 (x86-64), 183 (AArch64); -1 when it is not an ELF file.
int elf_machine(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char header[20] = {};
  if (!in.read(reinterpret_cast<char*>(header), sizeof header)) return -1;
  if (header[0] != 0x7f || header[1] != 'E' || header[2] != 'L' || header[3] != 'F') return -1;
  return header[18] | (header[19] << 8);  // e_machine, little-endian (EI_DATA 1 on both)
}

}  // namespace

void run_three_host_insertion(Discovery discovery, PiShare pi) {
  const bool ds = discovery == Discovery::discovery_server;
  const bool arm64 = pi == PiShare::arm64_qemu;
  std::string nid_arm64;
  const std::string qemu = "/usr/bin/qemu-aarch64";
  if (arm64) {
    const char* dir = std::getenv("NSTEER_RPI_BIN_DIR");
    if (dir == nullptr || *dir == '\0') {
      GTEST_SKIP() << "no arm64 build of the Pi's share: the build found no cross tool chain "
                      "(NSTEER_RPI_CROSS, cmake/rpi_cross.cmake; deploy/install-deps.sh installs it)";
    }
    nid_arm64 = std::string(dir) + "/nsteer_nid_driver";
    ASSERT_EQ(elf_machine(nid_arm64), 183) << nid_arm64 << " is not an AArch64 executable";
    ASSERT_EQ(::access(qemu.c_str(), X_OK), 0) << qemu << " missing (Debian package qemu-user)";
  }
  const fs::path dir = fs::temp_directory_path() /
                       ("nsteer_three_hosts_" + std::string(ds ? "ds_" : "mc_") + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int domain = unique_domain();
  const fs::path file = write_short_launch_file(dir, domain, discovery);

  const YAML::Node hosts = YAML::LoadFile(file.string())["hosts"];
  std::vector<std::pair<std::string, std::string>> addresses;
  for (const auto& h : hosts) addresses.emplace_back(h.first.as<std::string>(), h.second["address"].as<std::string>());
  const std::string cell_address = hosts["cell_pc"]["address"].as<std::string>();

  std::string why;
  auto lab = NetnsLab::create(addresses, {.multicast = !ds}, &why);
  if (!lab) GTEST_SKIP() << why;
  // What the lab lets through, probed as Fast DDS sends SPDP. Unicast always reaches the other
  // host (the probe works); multicast reaches it only in the multicast variant. Without
  // multicast it does not even reach a socket on the same host: simple discovery cannot work
  // anywhere, so a completed insertion proves discovery went through the server.
  ASSERT_TRUE(lab->datagram_reaches("rpi", "cell_pc", false))
      << "unicast between the namespaces does not work";
  if (ds) {
    ASSERT_FALSE(lab->datagram_reaches("rpi", "cell_pc", true)) << "multicast crosses the no-multicast lab";
    ASSERT_FALSE(lab->datagram_reaches("cell_pc", "cell_pc", true)) << "multicast loops back inside a host";
  } else {
    ASSERT_TRUE(lab->datagram_reaches("rpi", "cell_pc", true))
        << "multicast does not cross the multicast lab";
  }

  const std::string nsteer = bin_path("nsteer");
  auto launch = [&](const std::string& host) {
    return std::make_unique<ChildProcess>(
        kIp, lab->exec_argv(host, {nsteer, "launch", file.string(), "--host", host, "--grace", "5"}));
  };
  std::unique_ptr<ChildProcess> server;
  if (ds) {
    server = std::make_unique<ChildProcess>(
        // = `fastdds discovery -i 0 ...`, without the Python wrapper that would outlive a signal
        kIp, lab->exec_argv("cell_pc", {"/usr/bin/fast-discovery-server", "-i", "0", "-l", cell_address, "-p", "11811"}));
  }
  const auto start = std::chrono::steady_clock::now();
  auto us_pc = launch("us_pc");
  // The Pi runs only nid_driver: as its systemd unit (deploy/systemd/nsteer-nid.service) does,
  // the component's own executable with the launch file's process, here the arm64 one emulated.
  // qemu_multicast_if_shim.c: qemu-user 7.2 lacks one socket option Fast DDS sets.
  const char* shim = std::getenv("NSTEER_QEMU_SHIM");
  std::vector<std::string> qemu_argv = {qemu};
  if (shim != nullptr && *shim != '\0') qemu_argv.insert(qemu_argv.end(), {"-E", std::string("LD_PRELOAD=") + shim});
  qemu_argv.insert(qemu_argv.end(), {nid_arm64, "--launch", file.string(), "--process", "nid"});
  auto rpi = arm64 ? std::make_unique<ChildProcess>(kIp, lab->exec_argv("rpi", qemu_argv)) : launch("rpi");
  auto cell_pc = launch("cell_pc");

  const auto code = cell_pc->wait_for_exit(150s);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string out = cell_pc->out() + cell_pc->err();
  ASSERT_TRUE(code.has_value()) << "the cell_pc share did not end by itself\n" << out;
  EXPECT_EQ(*code, 0) << out;
  EXPECT_NE(out.find("START sent"), std::string::npos) << out;
  EXPECT_NE(out.find("REACHED"), std::string::npos) << out;
  const std::regex error_line(R"(targeting error: (\d+\.\d\d) mm)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, error_line)) << out;
  const double error_mm = std::stod(m[1]);
  std::printf("three hosts (%s%s): targeting error %.2f mm, cell_pc share ran %.1f s\n",
              ds ? "discovery server" : "multicast", arm64 ? ", the Pi's nid_driver arm64 under qemu" : "",
              error_mm, seconds);
  EXPECT_LE(error_mm, 2.0) << out;
  if (ds) {
    EXPECT_NE(out.find("discovery server " + cell_address + ":11811 (host 'cell_pc') answered"), std::string::npos)
        << out;
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "result.json"));
  // The recorder's own participant (a SUPER_CLIENT with a discovery server) saw the topics of
  // every host: thousands of messages in a run.
  const std::regex recorded(R"(recorder: stopped, (\d+) messages)");
  ASSERT_TRUE(std::regex_search(out, m, recorded)) << out;
  EXPECT_GT(std::stol(m[1]), 1000) << out;

  // The other shares ran the whole time (a process of theirs dying would have ended them) and
  // stop cleanly on SIGTERM, as systemd stops them.
  for (auto* share : {us_pc.get(), rpi.get()}) {
    EXPECT_TRUE(share->running()) << share->out() << share->err();
    share->signal(SIGTERM);
    EXPECT_EQ(share->wait_for_exit(10s), std::optional<int>(0)) << share->out() << share->err();
  }
  if (arm64) {
    EXPECT_NE(rpi->err().find("process 'nid' on host 'rpi'"), std::string::npos) << rpi->err();
  } else {
    EXPECT_NE(rpi->out().find("started 'nid'"), std::string::npos) << rpi->out();
  }
  EXPECT_NE(us_pc->out().find("started 'imager'"), std::string::npos) << us_pc->out();
  if (server) server->terminate(2000ms);
  if (ds) {
    // Informational: multicast the participants (or the kernel's IGMP) tried to send and the lab
    // dropped.
    for (const auto& [host, address] : addresses) {
      std::printf("  %s: %ld multicast datagrams dropped\n", host.c_str(), lab->dropped_multicast(host));
    }
  }
  fs::remove_all(dir);
}

}  // namespace nsteer::testing
