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
  // A 224.0.0.0/4 route on each host's link, as on the lab's switch. Without it (and with the
  // link's MULTICAST flag off) SPDP multicast cannot leave a host: only a discovery server works.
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

 private:
  NetnsLab() = default;
  std::string prefix_;                                       // nsteer-<pid>
  std::vector<std::pair<std::string, std::string>> hosts_;  // host name -> namespace
  std::vector<std::string> created_;                        // namespaces to delete
};

}  // namespace nsteer::testing
