// bench_dds: hop latency of nsteer messages over Fast DDS, next to a bare Fast DDS ping-pong
// measured in the same run (Google Benchmark; own main()).
//
// A hop is half a round trip: this process writes a ping, bench_dds_echo (another process)
// writes it back on the pong topic, this process waits for it. Per benchmark: mean hop (the
// "Time" column, manual time = RTT/2 per iteration) and the counters p50_us / p99_us over the
// iterations. Messages: control/robot_twist's type (nsteer::control::RobotTwist, QoS class
// command) and a 64 KB imaging/us_image (nsteer::imaging::UsImage 256x256 MONO8, QoS class
// image). Paths: nsteer (DdsExecutor: DDS listener -> executor thread -> callback, both ends) and
// bare (Fast DDS DataWriter/DataReader, echo from the listener thread, this end woken from the
// listener). Transports:
//   shm/...  echo on this host, profile "default": Fast DDS shared memory;
//   udp/...  this process and the echo in two network namespaces joined by a veth bridge
//            (tests/distributed's NetnsLab), profile "udp_only": UDPv4, kernel network stack.
//            Needs CAP_NET_ADMIN/CAP_SYS_ADMIN; skipped with the reason otherwise. This phase
//            runs in a second bench_dds process started inside namespace a.
//   shm_secure/..., udp_secure/...  the same, nsteer path only, both ends with DDS Security
//            (each phase a bench_dds process of its own)
//            (the identity "bench" of a deploy/security/make-certs.sh folder the benchmark makes
//            in a temporary folder; governance: discovery and data encrypted, AES-GCM-GMAC):
//            what authentication, access control and encryption add to a hop.
// Run: build-cc/bin/bench_dds [--benchmark_filter=...]   (from any directory; domain 230 or
// $BENCH_DDS_DOMAIN; QoS file <source>/deploy/qos/nsteer.xml or $BENCH_DDS_QOS_FILE).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include <nsteer/dds/executor.hpp>
#include <nsteer/msgs/types.hpp>

#include "../../distributed/three_hosts/netns_lab.hpp"
#include "bench_dds_common.hpp"

#ifndef NSTEER_SOURCE_DIR
#error "NSTEER_SOURCE_DIR must be defined"
#endif

namespace nsteer::bench {
namespace {

using SteadyClock = std::chrono::steady_clock;
namespace fs = std::filesystem;

// Latest pong id seen on one (path, message), and a way to wait for a given one.
class PongBox {
 public:
  void got(std::int64_t id) {
    {
      std::lock_guard lock(mutex_);
      last_ = id;
    }
    cv_.notify_all();
  }
  bool wait(std::int64_t id, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return last_ == id; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::int64_t last_ = -1;
};

template <class T>
class BarePong final : public fdds::DataReaderListener {
 public:
  explicit BarePong(PongBox& box) : box_(box) {}
  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) box_.got(sample_.stamp());
    }
  }

 private:
  PongBox& box_;
  T sample_;
};

// This end of all four ping-pongs.
class Pinger {
 public:
  // security_identity: empty, or a make-certs.sh identity folder for the nsteer path.
  Pinger(int domain, const std::string& qos_file, const std::string& profile, const std::string& security_identity)
      : executor_(options(domain, qos_file, profile, security_identity)),
        bare_(domain, qos_file, profile),
        bare_twist_pong_(box_[2]),
        bare_image_pong_(box_[3]) {
    runtime::Context& ctx = executor_.make_context({"bench_dds", "bench", "", "bench"});
    twist_ = ctx.writer<control::RobotTwist>(ping_topic("nsteer", "twist"), runtime::Qos::command);
    image_ = ctx.writer<imaging::UsImage>(ping_topic("nsteer", "image"), runtime::Qos::image);
    ctx.subscribe<control::RobotTwist>(pong_topic("nsteer", "twist"), runtime::Qos::command,
                                       [this](const control::RobotTwist& m) { box_[0].got(m.stamp()); });
    ctx.subscribe<imaging::UsImage>(pong_topic("nsteer", "image"), runtime::Qos::image,
                                    [this](const imaging::UsImage& m) { box_[1].got(m.stamp()); });
    bare_twist_ = bare_.writer(ping_topic("bare", "twist"), twist_type(), "command");
    bare_image_ = bare_.writer(ping_topic("bare", "image"), image_type(), "image");
    bare_.reader(pong_topic("bare", "twist"), twist_type(), "command", &bare_twist_pong_);
    bare_.reader(pong_topic("bare", "image"), image_type(), "image", &bare_image_pong_);
    thread_ = std::thread([this] { executor_.run(); });
  }
  ~Pinger() {
    executor_.stop();
    thread_.join();
  }

  // Waits until every ping writer and pong reader matched the echo.
  // bare_expected false: the echo runs the nsteer path only (the secure phases).
  bool wait_matched(std::chrono::seconds timeout, bool bare_expected) {
    const auto deadline = SteadyClock::now() + timeout;
    while (SteadyClock::now() < deadline) {
      bool all = true;
      for (const char* m : {"twist", "image"}) {
        all = all && executor_.matched(ping_topic("nsteer", m), runtime::Direction::write) > 0 &&
              executor_.matched(pong_topic("nsteer", m), runtime::Direction::read) > 0;
      }
      fdds::PublicationMatchedStatus s;
      for (auto* w : {bare_twist_, bare_image_}) {
        w->get_publication_matched_status(s);
        all = all && (!bare_expected || s.current_count > 0);
      }
      if (all) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));  // readers' side of matching too
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  // One round trip of (path, message): 0 nsteer twist, 1 nsteer image, 2 bare twist, 3 bare image.
  std::optional<std::chrono::nanoseconds> round_trip(int which) {
    const std::int64_t id = ++id_;
    const auto t0 = SteadyClock::now();
    switch (which) {
      case 0:
        twist_.write(make_twist(id));
        break;
      case 1:
        image_msg_.stamp(id);
        image_.write(image_msg_);
        break;
      case 2:
        twist_msg_.stamp(id);
        bare_twist_->write(&twist_msg_);
        break;
      case 3:
        image_msg_.stamp(id);
        bare_image_->write(&image_msg_);
        break;
    }
    if (!box_[which].wait(id, std::chrono::milliseconds(1000))) return std::nullopt;
    return SteadyClock::now() - t0;
  }

 private:
  static dds::ExecutorOptions options(int domain, const std::string& qos_file, const std::string& profile,
                                      const std::string& security_identity) {
    dds::ExecutorOptions o;
    o.security_identity = security_identity;
    o.domain = domain;
    o.qos_file = qos_file;
    o.participant_profile = profile;
    o.process = "bench_dds";
    o.handle_signals = false;
    return o;
  }

  PongBox box_[4];
  dds::DdsExecutor executor_;
  BareParticipant bare_;
  BarePong<control::RobotTwist> bare_twist_pong_;
  BarePong<imaging::UsImage> bare_image_pong_;
  runtime::Writer<control::RobotTwist> twist_;
  runtime::Writer<imaging::UsImage> image_;
  fdds::DataWriter* bare_twist_ = nullptr;
  fdds::DataWriter* bare_image_ = nullptr;
  control::RobotTwist twist_msg_ = make_twist(0);
  imaging::UsImage image_msg_ = make_image(0);
  std::int64_t id_ = 0;
  std::thread thread_;
};

void hop(benchmark::State& state, Pinger* pinger, int which) {
  std::vector<double> hops_us;
  hops_us.reserve(static_cast<std::size_t>(state.max_iterations));
  for (int i = 0; i < 20; ++i) (void)pinger->round_trip(which);  // warm-up
  for (auto _ : state) {
    const auto rtt = pinger->round_trip(which);
    if (!rtt) {
      state.SkipWithError("no pong within 1 s");
      break;
    }
    const double hop_s = std::chrono::duration<double>(*rtt).count() / 2;
    state.SetIterationTime(hop_s);
    hops_us.push_back(hop_s * 1e6);
  }
  if (hops_us.empty()) return;
  std::sort(hops_us.begin(), hops_us.end());
  auto pct = [&](double p) {
    return hops_us[static_cast<std::size_t>(p * static_cast<double>(hops_us.size() - 1))];
  };
  state.counters["p50_us"] = pct(0.50);
  state.counters["p99_us"] = pct(0.99);
}

// Starts argv (argv[0] a path) with stdout/stderr inherited; returns the pid.
pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

// Registers and runs the benchmarks of one transport against a running echo: all four, or with
// security the two of the nsteer path.
bool run_phase(const std::string& name, int domain, const std::string& qos_file, const std::string& profile,
               const std::string& security_identity = {}) {
  const bool secure = !security_identity.empty();
  Pinger pinger(domain, qos_file, profile, security_identity);
  if (!pinger.wait_matched(std::chrono::seconds(20), !secure)) {
    std::fprintf(stderr, "bench_dds: %s: the echo did not match within 20 s\n", name.c_str());
    return false;
  }
  benchmark::ClearRegisteredBenchmarks();
  const struct {
    const char* label;
    int which;
    int iterations;
  } cases[] = {{"nsteer/robot_twist", 0, 3000},
               {"bare/robot_twist", 2, 3000},
               {"nsteer/us_image_64k", 1, 1000},
               {"bare/us_image_64k", 3, 1000}};
  for (const auto& c : cases) {
    if (secure && std::string(c.label).starts_with("bare/")) continue;
    benchmark::RegisterBenchmark((name + "/" + c.label).c_str(), hop, &pinger, c.which)
        ->UseManualTime()
        ->Iterations(c.iterations)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  return true;
}

int run(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);  // before Initialize takes its flags
  benchmark::Initialize(&argc, argv);
  const char* d = std::getenv("BENCH_DDS_DOMAIN");
  const int domain = d != nullptr ? std::atoi(d) : 230;
  const char* q = std::getenv("BENCH_DDS_QOS_FILE");
  const std::string qos_file = q != nullptr ? q : std::string(NSTEER_SOURCE_DIR) + "/deploy/qos/nsteer.xml";
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string echo = (fs::path(self).parent_path() / "bench_dds_echo").string();
  const std::vector<std::string> echo_args{echo,         "--domain", std::to_string(domain),
                                           "--qos-file", qos_file,   "--profile"};
  const char* phase_env = std::getenv("BENCH_DDS_PHASE");
  const std::string phase = phase_env != nullptr ? phase_env : "";
  const char* identity_env = std::getenv("BENCH_DDS_IDENTITY");
  const std::string identity = identity_env != nullptr ? identity_env : "";
  if (phase == "udp") {
    // The second process, started below inside namespace a: its participants never see the
    // shared-memory phase's.
    return run_phase("udp", domain, qos_file, "udp_only") ? 0 : 1;
  }
  if (phase == "udp_secure") return run_phase("udp_secure", domain, qos_file, "udp_only", identity) ? 0 : 1;
  if (phase == "shm_secure") return run_phase("shm_secure", domain, qos_file, "default", identity) ? 0 : 1;

  // The identity both ends of the secure phases use, made now and removed at the end.
  const fs::path certs = fs::temp_directory_path() / ("bench_dds_certs_" + std::to_string(::getpid()));
  const std::string make_certs = std::string(NSTEER_SOURCE_DIR) + "/deploy/security/make-certs.sh " +
                                 certs.string() + " --components bench > /dev/null";
  if (std::system(make_certs.c_str()) != 0) throw std::runtime_error("failed: " + make_certs);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() { fs::remove_all(dir); }
  } cleanup{certs};
  const std::string bench_identity = (certs / "bench").string();
  const std::vector<std::string> secure_env{"/usr/bin/env", "NSTEER_SECURITY_IDENTITY=" + bench_identity};

  // Same host: shared memory, without and with security. Google Benchmark runs once per
  // process, so the secure phase is this program again (BENCH_DDS_PHASE=shm_secure).
  for (const bool secure : {false, true}) {
    std::vector<std::string> a = secure ? secure_env : std::vector<std::string>{};
    a.insert(a.end(), echo_args.begin(), echo_args.end());
    a.push_back("default");
    const pid_t pid = spawn(a);
    bool ok = false;
    if (secure) {
      std::vector<std::string> me{"/usr/bin/env", "BENCH_DDS_PHASE=shm_secure", "BENCH_DDS_IDENTITY=" + bench_identity,
                                  self};
      me.insert(me.end(), args.begin() + 1, args.end());
      int status = 0;
      ::waitpid(spawn(me), &status, 0);
      ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    } else {
      ok = run_phase("shm", domain, qos_file, "default");
    }
    stop(pid);
    if (!ok) return 1;
  }

  // Two network namespaces: UDP through the kernel and a bridge. The echo runs in b, this
  // program again (BENCH_DDS_PHASE=udp or udp_secure, same benchmark flags) in a.
  std::string why;
  auto lab = testing::NetnsLab::create({{"a", "10.232.0.1"}, {"b", "10.232.0.2"}}, {.multicast = true}, &why);
  if (!lab) {
    std::printf("bench_dds: udp benchmarks skipped: %s\n", why.c_str());
    return 0;
  }
  auto in_ns = [&](const std::string& host, std::vector<std::string> cmd) {
    std::vector<std::string> a{"/usr/sbin/ip"};
    const auto ns_argv = lab->exec_argv(host, cmd);
    a.insert(a.end(), ns_argv.begin(), ns_argv.end());
    return a;
  };
  for (const bool secure : {false, true}) {
    std::vector<std::string> e = secure ? secure_env : std::vector<std::string>{};
    e.insert(e.end(), echo_args.begin(), echo_args.end());
    e.push_back("udp_only");
    const pid_t echo_pid = spawn(in_ns("b", e));
    std::vector<std::string> me{"/usr/bin/env", std::string("BENCH_DDS_PHASE=") + (secure ? "udp_secure" : "udp"),
                                "BENCH_DDS_IDENTITY=" + bench_identity, self};
    me.insert(me.end(), args.begin() + 1, args.end());
    const pid_t me_pid = spawn(in_ns("a", me));
    int status = 0;
    ::waitpid(me_pid, &status, 0);
    stop(echo_pid);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "bench_dds: the %s phase failed (status %d)\n", secure ? "udp_secure" : "udp", status);
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace nsteer::bench

int main(int argc, char** argv) {
  try {
    return nsteer::bench::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dds: %s\n", e.what());
    return 1;
  }
}
