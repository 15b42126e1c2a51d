// bench_secure_discovery: how long N participants (each a process) take to discover each other,
// with and without DDS Security, and what they burn once discovery is over (deploy/README.md,
// section 6, "Few processes, one identity each"). A measuring tool, not a test: run by hand.
//
//   bench_secure_discovery --n N [--plain] [--profile default|udp_only] [--idle S] [--rate HZ]
//                          [--protect dlp] [--timeout S] [--domain D] [--stagger MS] [--verbose]
// --stagger starts the children MS apart instead of all at once; --verbose logs every discovery
// and authentication event and Fast DDS's warnings to stderr.
//
// The parent makes a deploy/security/make-certs.sh folder with the identities bench0..bench<N-1>
// (unless --plain), starts N copies of itself at once (--child I), and waits. Each child is one
// DdsExecutor (one participant, the nsteer QoS file's --profile) with one node: its heartbeat
// (system/heartbeat, 2 Hz, as every nsteer node), a reader of everyone's heartbeats and, with
// --rate, a RobotTwist writer on bench/load_I at HZ (QoS sensor) and a reader of
// bench/load_<I-1>. A child is "ready" when it has received a heartbeat of every other child:
// discovery, every authentication handshake it takes part in and the endpoint crypto tokens
// are then done. It then stays --idle S seconds and reports its CPU time before and after.
// --protect chooses what the governance protects: letters d (discovery), l (liveliness),
// p (payload), m (submessages / metadata), r (whole RTPS messages); default "dlp", the
// governance make-certs.sh writes. The parent re-signs the governance with the folder's CA.
//
// Per child it prints: ready time, handshakes completed / failed, participants discovered /
// dropped (a lease that ran out; under security a rediscovery means a new handshake), CPU until
// ready and while idle, load samples received, and the participants it discovered but never
// authenticated with; then the totals. Times are from the moment the parent started the children.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>

#include <nsteer/dds/executor.hpp>
#include <nsteer/msgs/types.hpp>

#ifndef NSTEER_SOURCE_DIR
#error "NSTEER_SOURCE_DIR must be defined"
#endif

namespace nsteer::bench {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using SteadyClock = std::chrono::steady_clock;

double ms_since(std::int64_t t0_ns) {
  const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch()).count();
  return static_cast<double>(now - t0_ns) / 1e6;
}

double cpu_ms(int who) {
  rusage u{};
  ::getrusage(who, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

struct Options {
  int n = 2;
  bool secure = true;
  bool verbose = false;
  std::string profile = "default";
  double idle_s = 10.0;
  double rate_hz = 0.0;
  std::string protect = "dlp";
  double timeout_s = 120.0;
  double stagger_ms = 0.0;
  int domain = 229;
  int child = -1;
  std::int64_t t0_ns = 0;
  std::string certs;
};

// Counts authentication and discovery events of the participant (Fast DDS listener threads).
class Watch final : public fdds::DomainParticipantListener {
 public:
  Watch(std::int64_t t0, int child, bool verbose) : t0_(t0), child_(child), verbose_(verbose) {}
  void onParticipantAuthentication(fdds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    std::lock_guard lock(mutex_);
    if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      ++authorized_;
      last_auth_ms_ = ms_since(t0_);
      std::ostringstream guid;
      guid << info.guid.guidPrefix;
      authorized_prefixes_.insert(guid.str());
    } else {
      ++unauthorized_;
    }
    if (verbose_) {
      std::ostringstream guid;
      guid << info.guid;
      std::fprintf(stderr, "[bench%d %.0f ms] %s %s\n", child_, ms_since(t0_),
                   info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT
                       ? "authorized"
                       : "UNAUTHORIZED",
                   guid.str().c_str());
    }
  }
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    std::lock_guard lock(mutex_);
    if (info.status == S::DISCOVERED_PARTICIPANT) {
      ++discovered_;
      std::ostringstream guid;
      guid << info.info.m_guid.guidPrefix;
      names_[guid.str()] = info.info.m_participantName.to_string();
    }
    // Only a lease that ran out; REMOVED is a participant that left (the others, when done).
    if (info.status == S::DROPPED_PARTICIPANT) ++dropped_;
    if (verbose_) {
      static const char* const names[] = {"discovered", "changed_qos", "REMOVED", "DROPPED", "ignored"};
      std::ostringstream guid;
      guid << info.info.m_guid;
      std::fprintf(stderr, "[bench%d %.0f ms] %s %s %s\n", child_, ms_since(t0_),
                   names[std::min<int>(static_cast<int>(info.status), 4)], info.info.m_participantName.c_str(),
                   guid.str().c_str());
    }
  }
  // The participants discovered but never authorized, by name.
  std::string unauthorized_names() {
    std::lock_guard lock(mutex_);
    std::string out;
    for (const auto& [prefix, name] : names_)
      if (!authorized_prefixes_.contains(prefix)) out += (out.empty() ? "" : ",") + name;
    return out.empty() ? "-" : out;
  }
  std::string summary() {
    std::lock_guard lock(mutex_);
    char buf[160];
    std::snprintf(buf, sizeof buf, "%d %d %.0f %d %d", authorized_, unauthorized_, last_auth_ms_, discovered_,
                  dropped_);
    return buf;
  }

 private:
  std::int64_t t0_;
  int child_;
  bool verbose_;
  std::mutex mutex_;
  int authorized_ = 0, unauthorized_ = 0, discovered_ = 0, dropped_ = 0;
  double last_auth_ms_ = 0.0;
  std::map<std::string, std::string> names_;  // guid prefix -> participant name
  std::set<std::string> authorized_prefixes_;
};

class Probe final : public runtime::Node {
 public:
  Probe(runtime::Context& ctx, const Options& o) : ctx_(ctx), o_(o) {
    ctx.subscribe<system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat, [this](const system::Heartbeat& h) {
      if (h.node() == ctx_.info().name || !seen_.insert(h.node()).second) return;
      if (static_cast<int>(seen_.size()) == o_.n - 1) {
        ready_ms_ = ms_since(o_.t0_ns);
        ready_cpu_ms_ = cpu_ms(RUSAGE_SELF);
        ready_ = true;
      }
    });
    if (o.rate_hz > 0) {
      load_ = ctx.writer<control::RobotTwist>("bench/load_" + std::to_string(o.child), runtime::Qos::sensor);
      ctx.subscribe<control::RobotTwist>("bench/load_" + std::to_string((o.child + o.n - 1) % o.n),
                                         runtime::Qos::sensor, [this](const control::RobotTwist&) { ++received_; });
      ctx.every(static_cast<runtime::Nanos>(1e9 / o.rate_hz), [this] {
        control::RobotTwist t;
        t.stamp(ctx_.now());
        t.valid_for_ns(60'000'000);
        load_.write(t);
      });
    }
  }
  std::atomic<bool> ready_{false};
  double ready_ms_ = 0.0;
  double ready_cpu_ms_ = 0.0;
  std::atomic<long> received_{0};

 private:
  runtime::Context& ctx_;
  const Options& o_;
  std::set<std::string> seen_;
  runtime::Writer<control::RobotTwist> load_;
};

int run_child(const Options& o) {
  dds::ExecutorOptions eo;
  eo.domain = o.domain;
  eo.qos_file = std::string(NSTEER_SOURCE_DIR) + "/deploy/qos/nsteer.xml";
  eo.participant_profile = o.profile;
  eo.process = "bench" + std::to_string(o.child);
  if (o.secure) eo.security_identity = o.certs + "/bench" + std::to_string(o.child);
  eo.handle_signals = false;
  if (o.verbose) {  // Fast DDS's warnings (and info, where compiled in) on stderr, not in the RESULT line
    namespace flog = eprosima::fastdds::dds;
    flog::Log::ClearConsumers();
    auto consumer = std::make_unique<flog::StdoutErrConsumer>();
    consumer->stderr_threshold(flog::Log::Info);
    flog::Log::RegisterConsumer(std::move(consumer));
    flog::Log::SetVerbosity(flog::Log::Info);
  }
  const double created_start = ms_since(o.t0_ns);
  dds::DdsExecutor executor(eo);
  const double created_ms = ms_since(o.t0_ns);
  Watch watch(o.t0_ns, o.child, o.verbose);
  {
    std::ostringstream guid;
    guid << executor.participant().guid();
    if (o.verbose) std::fprintf(stderr, "[bench%d %.0f ms] I am %s pid %d\n", o.child, created_ms, guid.str().c_str(), ::getpid());
  }
  executor.participant().set_listener(&watch, fdds::StatusMask::none());
  auto& probe = executor.add<Probe>(runtime::NodeInfo{eo.process, "bench", "", "local"}, o);
  std::thread runner([&] { executor.run(); });
  const auto deadline = SteadyClock::now() + std::chrono::duration<double>(o.timeout_s);
  while (!probe.ready_ && SteadyClock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  double idle_cpu = -1.0;
  long received = 0;
  if (probe.ready_) {
    const double c0 = cpu_ms(RUSAGE_SELF);
    const long r0 = probe.received_;
    std::this_thread::sleep_for(std::chrono::duration<double>(o.idle_s));
    idle_cpu = cpu_ms(RUSAGE_SELF) - c0;
    received = probe.received_ - r0;
  }
  // Before stopping: the others are still measuring their idle time.
  const std::string counts = watch.summary();
  std::printf("RESULT %d %.0f %.0f %s %.0f %.0f %.1f %ld %s\n", o.child, created_start, created_ms, counts.c_str(),
              probe.ready_ ? probe.ready_ms_ : -1.0, probe.ready_ ? probe.ready_cpu_ms_ : -1.0, idle_cpu, received,
              o.secure ? watch.unauthorized_names().c_str() : "-");
  std::fflush(stdout);
  // Let the slowest child finish its idle window before this participant leaves.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  executor.stop();
  runner.join();
  executor.participant().set_listener(nullptr);
  return probe.ready_ ? 0 : 1;
}

void run_or_throw(const std::string& cmd) {
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("failed: " + cmd);
}

// Governance of make-certs.sh with the protections of `protect`, re-signed by the CA.
void rewrite_governance(const std::string& dir, const std::string& protect) {
  const auto kind = [&](char c) { return protect.find(c) != std::string::npos ? "ENCRYPT" : "NONE"; };
  const std::string file = dir + "/governance.xml";
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const auto set = [&](const std::string& tag, const std::string& value) {
    const std::string open = "<" + tag + ">", close = "</" + tag + ">";
    const auto a = xml.find(open);
    const auto b = xml.find(close);
    if (a == std::string::npos || b == std::string::npos) throw std::runtime_error(file + ": no <" + tag + ">");
    xml.replace(a + open.size(), b - a - open.size(), value);
  };
  set("discovery_protection_kind", kind('d'));
  set("liveliness_protection_kind", kind('l'));
  set("data_protection_kind", kind('p'));
  set("metadata_protection_kind", kind('m'));
  set("rtps_protection_kind", kind('r'));
  set("enable_discovery_protection", protect.find('d') != std::string::npos ? "true" : "false");
  set("enable_liveliness_protection", protect.find('l') != std::string::npos ? "true" : "false");
  std::ofstream(file) << xml;
  run_or_throw("openssl smime -sign -text -in " + file + " -out " + dir + "/governance.p7s -signer " + dir +
               "/ca.pem -inkey " + dir + "/ca/ca.key");
}

int run_parent(Options o, const char* self) {
  const std::string certs = (fs::temp_directory_path() / ("nsteer_secdisc_" + std::to_string(::getpid()))).string();
  if (o.secure) {
    std::string names;
    for (int i = 0; i < o.n; ++i) {
      if (i > 0) names += ' ';
      names += "bench";
      names += std::to_string(i);
    }
    run_or_throw(std::string(NSTEER_SOURCE_DIR) + "/deploy/security/make-certs.sh " + certs + " --components '" +
                 names + "' > /dev/null");
    if (o.protect != "dlp") rewrite_governance(certs, o.protect);
  }
  std::string load0;
  std::getline(std::ifstream("/proc/loadavg"), load0);
  const std::int64_t t0 =
      std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch()).count();
  std::vector<pid_t> kids;
  std::vector<int> pipes;
  for (int i = 0; i < o.n; ++i) {
    int fd[2];
    if (::pipe(fd) != 0) throw std::runtime_error("pipe");
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::dup2(fd[1], 1);
      ::close(fd[0]);
      ::close(fd[1]);
      std::vector<std::string> args = {self,
                                       "--child", std::to_string(i),
                                       "--t0", std::to_string(t0),
                                       "--n", std::to_string(o.n),
                                       "--profile", o.profile,
                                       "--idle", std::to_string(o.idle_s),
                                       "--rate", std::to_string(o.rate_hz),
                                       "--timeout", std::to_string(o.timeout_s),
                                       "--domain", std::to_string(o.domain),
                                       "--certs", certs};
      if (!o.secure) args.push_back("--plain");
      if (o.verbose) args.push_back("--verbose");
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(self, argv.data());
      std::perror("execv");
      std::_Exit(127);
    }
    ::close(fd[1]);
    if (o.stagger_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(o.stagger_ms));
    kids.push_back(pid);
    pipes.push_back(fd[0]);
  }
  std::vector<std::string> lines(o.n);
  for (int i = 0; i < o.n; ++i) {
    char buf[512];
    ssize_t k;
    while ((k = ::read(pipes[i], buf, sizeof buf)) > 0) lines[i].append(buf, static_cast<std::size_t>(k));
    ::close(pipes[i]);
  }
  double total_cpu = 0.0;
  int failed = 0;
  for (pid_t p : kids) {
    int status = 0;
    rusage u{};
    ::wait4(p, &status, 0, &u);
    total_cpu += (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
  }
  std::string load1;
  std::getline(std::ifstream("/proc/loadavg"), load1);
  std::printf("N=%d %s profile=%s protect=%s rate=%.0f Hz idle=%.0f s   load before: %s   after: %s\n", o.n,
              o.secure ? "secure" : "plain", o.profile.c_str(), o.secure ? o.protect.c_str() : "-", o.rate_hz,
              o.idle_s, load0.c_str(), load1.c_str());
  std::printf("child create_start_ms created_ms auth_ok auth_failed last_auth_ms discovered dropped ready_ms "
              "cpu_to_ready_ms idle_cpu_ms received not_authenticated_with\n");
  double max_ready = 0, sum_ready_cpu = 0, sum_idle = 0;
  int drops = 0, not_ready = 0;
  for (int i = 0; i < o.n; ++i) {
    std::istringstream in(lines[i]);
    std::string tag;
    int child, a_ok, a_bad, disc, drop;
    double cs, cr, last_auth, ready, ready_cpu, idle;
    long received;
    in.str(lines[i].substr(std::min(lines[i].size(), lines[i].find("RESULT"))));
    if (!(in >> tag >> child >> cs >> cr >> a_ok >> a_bad >> last_auth >> disc >> drop >> ready >> ready_cpu >>
          idle >> received) ||
        tag != "RESULT") {
      std::printf("%d: no result (%s)\n", i, lines[i].c_str());
      ++not_ready;
      continue;
    }
    std::printf("%s", lines[i].substr(lines[i].find("RESULT") + 7).c_str());
    if (ready < 0) ++not_ready;
    max_ready = std::max(max_ready, ready);
    sum_ready_cpu += ready_cpu;
    sum_idle += idle;
    drops += drop;
  }
  std::printf("SUMMARY N=%d %s protect=%s rate=%.0f: all ready after %.0f ms (%d not ready), CPU until ready %.0f ms "
              "(all children), idle %.1f %% of one core (all children), %d participant drops, total child CPU %.0f ms\n",
              o.n, o.secure ? "secure" : "plain", o.secure ? o.protect.c_str() : "-", o.rate_hz, max_ready, not_ready,
              sum_ready_cpu, 100.0 * sum_idle / (o.idle_s * 1e3), drops, total_cpu);
  if (o.secure) fs::remove_all(certs);
  return failed == 0 ? 0 : 1;
}

int main_impl(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("option " + k + " needs a value");
      return argv[++i];
    };
    if (k == "--n") o.n = std::stoi(value());
    else if (k == "--plain") o.secure = false;
    else if (k == "--verbose") o.verbose = true;
    else if (k == "--profile") o.profile = value();
    else if (k == "--idle") o.idle_s = std::stod(value());
    else if (k == "--rate") o.rate_hz = std::stod(value());
    else if (k == "--protect") o.protect = value();
    else if (k == "--timeout") o.timeout_s = std::stod(value());
    else if (k == "--stagger") o.stagger_ms = std::stod(value());
    else if (k == "--domain") o.domain = std::stoi(value());
    else if (k == "--child") o.child = std::stoi(value());
    else if (k == "--t0") o.t0_ns = std::stoll(value());
    else if (k == "--certs") o.certs = value();
    else throw std::runtime_error("unknown option " + k);
  }
  if (o.n < 2 || o.n > 64) throw std::runtime_error("--n must be in [2, 64]");
  if (o.protect.find_first_not_of("dlpmr") != std::string::npos)
    throw std::runtime_error("--protect takes letters of dlpmr, not '" + o.protect + "'");
  if (o.child >= 0) return run_child(o);
  return run_parent(o, "/proc/self/exe");
}

}  // namespace
}  // namespace nsteer::bench

int main(int argc, char** argv) {
  try {
    return nsteer::bench::main_impl(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_secure_discovery: %s\n", e.what());
    return 2;
  }
}
