#include "netns_lab.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace nsteer::testing {
namespace {

constexpr const char* kIp = "/usr/sbin/ip";
constexpr const char* kNamePrefix = "nsteer-";  // nsteer-<pid>-<host>, nsteer-<pid>-sw

std::string quote(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += (s.empty() ? "" : " ") + a;
  return s;
}

// Runs argv without a shell, stdout+stderr into `out`; returns the exit code (-1: not started).
int run(const std::vector<std::string>& argv, std::string* out) {
  int fds[2];
  if (::pipe(fds) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    _exit(127);
  }
  ::close(fds[1]);
  std::string text;
  char buf[1024];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR)) {
    if (n > 0) text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (out != nullptr) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void must(const std::vector<std::string>& args) {
  std::string out;
  if (NetnsLab::ip(args, &out) != 0) throw std::runtime_error("ip " + quote(args) + " failed: " + out);
}

void kill_all_in(const std::string& ns) {
  std::string pids;
  NetnsLab::ip({"netns", "pids", ns}, &pids);
  std::istringstream in(pids);
  for (pid_t pid; in >> pid;) ::kill(pid, SIGKILL);  // only processes this test started there
}

// Namespaces of earlier runs whose test process is gone (killed before its destructor ran).
void remove_stale() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/run/netns", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kNamePrefix, 0) != 0) continue;
    const std::string rest = name.substr(std::char_traits<char>::length(kNamePrefix));
    char* end = nullptr;
    const long pid = std::strtol(rest.c_str(), &end, 10);
    if (end == rest.c_str() || *end != '-' || pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // owner alive
    kill_all_in(name);
    NetnsLab::ip({"netns", "del", name});
  }
}

}  // namespace

int NetnsLab::ip(const std::vector<std::string>& args, std::string* out) {
  std::vector<std::string> argv{kIp};
  argv.insert(argv.end(), args.begin(), args.end());
  return run(argv, out);
}

std::unique_ptr<NetnsLab> NetnsLab::create(const std::vector<std::pair<std::string, std::string>>& hosts,
                                           NetnsOptions options, std::string* why) {
  remove_stale();
  std::unique_ptr<NetnsLab> lab(new NetnsLab());
  lab->prefix_ = kNamePrefix + std::to_string(::getpid());
  const std::string sw = lab->prefix_ + "-sw";
  std::string out;
  if (ip({"netns", "add", sw}, &out) != 0) {
    if (why != nullptr) *why = "cannot create a network namespace (needs CAP_NET_ADMIN and CAP_SYS_ADMIN): " + out;
    return nullptr;
  }
  lab->created_.push_back(sw);
  // The switch: a bridge without multicast snooping (it floods multicast like a plain switch).
  must({"-n", sw, "link", "set", "lo", "up"});
  must({"-n", sw, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0"});
  must({"-n", sw, "link", "set", "br0", "up"});
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    const auto& [host, address] = hosts[i];
    const std::string netns = lab->prefix_ + "-" + host;
    must({"netns", "add", netns});
    lab->created_.push_back(netns);
    lab->hosts_.emplace_back(host, netns);
    const std::string port = "port" + std::to_string(i);
    must({"-n", sw, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", netns});
    must({"-n", sw, "link", "set", port, "master", "br0", "up"});
    must({"-n", netns, "link", "set", "lo", "up"});
    must({"-n", netns, "addr", "add", address + "/24", "dev", "eth0"});
    must({"-n", netns, "link", "set", "eth0", "multicast", options.multicast ? "on" : "off", "up"});
    if (options.multicast) must({"-n", netns, "route", "add", "224.0.0.0/4", "dev", "eth0"});
  }
  return lab;
}

NetnsLab::~NetnsLab() {
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    kill_all_in(*it);
    std::string out;
    if (ip({"netns", "del", *it}, &out) != 0) std::fprintf(stderr, "NetnsLab: ip netns del %s: %s\n", it->c_str(), out.c_str());
  }
}

const std::string& NetnsLab::ns(const std::string& host) const {
  for (const auto& [name, netns] : hosts_) {
    if (name == host) return netns;
  }
  throw std::invalid_argument("NetnsLab: no host '" + host + "'");
}

std::vector<std::string> NetnsLab::exec_argv(const std::string& host, const std::vector<std::string>& command) const {
  // `exec "$0" "$@"` keeps the pid: signalling the ChildProcess signals the command itself.
  std::vector<std::string> argv{"netns", "exec", ns(host), "/bin/sh", "-c",
                                "mount -t tmpfs -o size=512m nsteer-shm /dev/shm && exec \"$0\" \"$@\""};
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

}  // namespace nsteer::testing
