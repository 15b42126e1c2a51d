// A private three-machine network on one Linux host, for the multi-host tests: one network
// namespace per lab host, each with a veth pair to a bridge that lives in a fourth namespace
// (the root namespace is never touched), private 10.x addresses from the launch file, and a
// private /dev/shm per host (see exec_argv), so the "hosts" share neither a network stack nor
// shared memory. Everything is removed by the destructor, also when the test fails; namespaces
// left by a test that was killed (SIGKILL) are removed by the next run.
//
//   auto lab = NetnsLab::create({{"us_pc", "10.231.0.11"}, {"cell_pc", "10.231.0.12"}},
//                               {.multicast = true}, &why_not);   // nullopt: not permitted here
//   ChildProcess p("/usr/sbin/ip", lab->exec_argv("cell_pc", {nsteer, "launch", ...}));
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace nsteer::testing {

struct NetnsOptions {
  // true: a 224.0.0.0/4 route on each host's link, as on the lab's switch.
  // false: no multicast at all, also not inside one host. Switching the link's MULTICAST flag
  // off and leaving out the route is not enough: a socket with IP_MULTICAST_IF (as Fast DDS
  // sets it) still sends multicast out of the link and loops it back locally. So each host
  // also gets an nftables table that drops every IPv4 multicast datagram in its output and
  // input hooks (needs `nft`, Debian package nftables). Only a discovery server works then.
  bool multicast = true;
};

class NetnsLab {
 public:
  // Creates the namespaces, the bridge and the links. nullopt with `*why` set when this
  // machine does not let us (no CAP_NET_ADMIN / CAP_SYS_ADMIN: the test is skipped); throws
  // std::runtime_error when a later step fails (the part already made is removed).
  static std::unique_ptr<NetnsLab> create(const std::vector<std::pair<std::string, std::string>>& hosts,
                                          NetnsOptions options, std::string* why);
  ~NetnsLab();  // kills what still runs in the namespaces, deletes them
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  const std::string& ns(const std::string& host) const;  // namespace name of a host
  // Arguments for /usr/sbin/ip that run `command` on `host`: inside its network namespace,
  // with a fresh tmpfs on /dev/shm (ip netns exec gives the command its own mount namespace).
  std::vector<std::string> exec_argv(const std::string& host, const std::vector<std::string>& command) const;
  // Runs `ip -n NS ARGS...` style commands; returns the exit code (output to `out` if given).
  static int ip(const std::vector<std::string>& args, std::string* out = nullptr);

  // Whether a UDP datagram sent on `from` reaches a socket on `to` within 300 ms, sent the way
  // Fast DDS sends SPDP: to 239.255.0.1 with IP_MULTICAST_IF = from's address and multicast
  // loop on (the receiver joined the group on to's address), or (multicast = false) to to's
  // unicast address. Checks what the lab lets through; throws std::runtime_error when a
  // socket cannot be set up. `from` == `to` checks delivery inside one host.
  bool datagram_reaches(const std::string& from, const std::string& to, bool multicast) const;
  // Multicast datagrams the nftables table of a host dropped so far (0 with multicast on).
  long dropped_multicast(const std::string& host) const;

 private:
  NetnsLab() = default;
  std::string prefix_;                                       // nsteer-<pid>
  struct Host {
    std::string name, ns, address;
  };
  const Host& host(const std::string& name) const;
  std::vector<Host> hosts_;
  std::vector<std::string> created_;                        // namespaces to delete
};

}  // namespace nsteer::testing
