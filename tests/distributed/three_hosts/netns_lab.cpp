#include "netns_lab.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace nsteer::testing {
namespace {

constexpr const char* kIp = "/usr/sbin/ip";
constexpr const char* kNft = "/usr/sbin/nft";
constexpr const char* kNoMulticastTable = "nsteer_no_multicast";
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

// Drops every IPv4 multicast datagram a host sends (output hook: before the kernel loops it
// back to local sockets, so also inside the host) or receives.
void block_multicast(const std::string& ns) {
  if (::access(kNft, X_OK) != 0) {
    throw std::runtime_error(std::string(kNft) +
                             " not found: the no-multicast lab needs nftables (deploy/install-deps.sh)");
  }
  for (const char* hook : {"output", "input"}) {
    must({"netns", "exec", ns, kNft, "add", "table", "ip", kNoMulticastTable});
    must({"netns", "exec", ns, kNft, "add", "chain", "ip", kNoMulticastTable, hook, "{", "type", "filter",
          "hook", hook, "priority", "0", ";", "}"});
    must({"netns", "exec", ns, kNft, "add", "rule", "ip", kNoMulticastTable, hook, "ip", "daddr",
          "224.0.0.0/4", "counter", "drop"});
  }
}

// A UDP socket inside network namespace `ns`: made on a thread that joined it (a socket stays
// in the namespace it was made in; the test's own threads are not moved).
int socket_in(const std::string& ns) {
  int fd = -1;
  std::string error;
  std::thread([&] {
    const std::string path = "/run/netns/" + ns;
    const int nsfd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (nsfd < 0) {
      error = "cannot open " + path;
      return;
    }
    if (::setns(nsfd, CLONE_NEWNET) != 0) error = "setns(" + path + ") failed";
    ::close(nsfd);
    if (error.empty()) fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (error.empty() && fd < 0) error = "socket() in " + ns + " failed";
  }).join();
  if (!error.empty()) throw std::runtime_error("NetnsLab: " + error);
  return fd;
}

in_addr to_addr(const std::string& text) {
  in_addr a{};
  if (::inet_pton(AF_INET, text.c_str(), &a) != 1)
    throw std::invalid_argument("NetnsLab: bad address " + text);
  return a;
}

struct Fd {
  int fd;
  ~Fd() { ::close(fd); }
};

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
    lab->hosts_.push_back({host, netns, address});
    const std::string port = "port" + std::to_string(i);
    must({"-n", sw, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", netns});
    must({"-n", sw, "link", "set", port, "master", "br0", "up"});
    must({"-n", netns, "link", "set", "lo", "up"});
    must({"-n", netns, "addr", "add", address + "/24", "dev", "eth0"});
    must({"-n", netns, "link", "set", "eth0", "multicast", options.multicast ? "on" : "off", "up"});
    if (options.multicast) {
      must({"-n", netns, "route", "add", "224.0.0.0/4", "dev", "eth0"});
    } else {
      block_multicast(netns);
    }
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

const NetnsLab::Host& NetnsLab::host(const std::string& name) const {
  for (const auto& h : hosts_) {
    if (h.name == name) return h;
  }
  throw std::invalid_argument("NetnsLab: no host '" + name + "'");
}

const std::string& NetnsLab::ns(const std::string& name) const { return host(name).ns; }

bool NetnsLab::datagram_reaches(const std::string& from, const std::string& to, bool multicast) const {
  constexpr std::uint16_t kPort = 7399;  // beside SPDP's 7400, so no participant reads it
  const in_addr group = to_addr("239.255.0.1");
  const in_addr from_address = to_addr(host(from).address);
  const in_addr to_address = to_addr(host(to).address);
  Fd rx{socket_in(ns(to))};
  const int one = 1;
  ::setsockopt(rx.fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in bind_to{};
  bind_to.sin_family = AF_INET;
  bind_to.sin_port = htons(kPort);
  bind_to.sin_addr.s_addr = htonl(INADDR_ANY);
  if (::bind(rx.fd, reinterpret_cast<sockaddr*>(&bind_to), sizeof bind_to) != 0) {
    throw std::runtime_error("NetnsLab: cannot bind the probe's receiver on " + to);
  }
  if (multicast) {
    ip_mreq join{group, to_address};
    if (::setsockopt(rx.fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
      throw std::runtime_error("NetnsLab: the probe's receiver on " + to + " cannot join 239.255.0.1");
    }
  }
  Fd tx{socket_in(ns(from))};
  if (multicast) {
    const unsigned char loop = 1;
    ::setsockopt(tx.fd, IPPROTO_IP, IP_MULTICAST_IF, &from_address, sizeof from_address);
    ::setsockopt(tx.fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
  }
  sockaddr_in dest{};
  dest.sin_family = AF_INET;
  dest.sin_port = htons(kPort);
  dest.sin_addr = multicast ? group : to_address;
  const char payload[] = "nsteer netns probe";
  for (int i = 0; i < 3; ++i) {
    // A dropped multicast datagram fails with EPERM: that is the answer, not an error.
    (void)::sendto(tx.fd, payload, sizeof payload, 0, reinterpret_cast<sockaddr*>(&dest), sizeof dest);
  }
  pollfd p{rx.fd, POLLIN, 0};
  if (::poll(&p, 1, 300) <= 0) return false;
  char buf[64];
  const ssize_t n = ::recv(rx.fd, buf, sizeof buf, 0);
  return n == static_cast<ssize_t>(sizeof payload);
}

long NetnsLab::dropped_multicast(const std::string& name) const {
  std::string out;
  if (ip({"netns", "exec", ns(name), kNft, "list", "table", "ip", kNoMulticastTable}, &out) != 0) return 0;
  long total = 0;
  const std::regex counter(R"(counter packets (\d+))");
  for (std::sregex_iterator it(out.begin(), out.end(), counter), end; it != end; ++it)
    total += std::stol((*it)[1]);
  return total;
}

std::vector<std::string> NetnsLab::exec_argv(const std::string& host, const std::vector<std::string>& command) const {
  // `exec "$0" "$@"` keeps the pid: signalling the ChildProcess signals the command itself.
  std::vector<std::string> argv{"netns", "exec", ns(host), "/bin/sh", "-c",
                                "mount -t tmpfs -o size=512m nsteer-shm /dev/shm && exec \"$0\" \"$@\""};
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

}  // namespace nsteer::testing
