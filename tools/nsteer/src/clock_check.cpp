#include "clock_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <thread>

#include <nsteer/dds/executor.hpp>
#include <nsteer/runtime/node.hpp>

#include "system.h"

namespace nsteer::cli {

void ClockOffsetEstimator::add(const std::string& host, long long stamp_ns, long long receive_ns) {
  samples_[host].push_back({receive_ns, receive_ns - stamp_ns});
}

std::vector<ClockOffsetEstimator::Estimate> ClockOffsetEstimator::estimates(long long now_ns) {
  std::map<std::string, std::pair<long long, int>> minimum;  // host -> (min delay, samples)
  for (auto& [host, list] : samples_) {
    std::erase_if(list, [&](const Sample& s) { return s.receive_ns < now_ns - kWindowNs; });
    if (static_cast<int>(list.size()) < kMinSamples) continue;
    long long m = std::numeric_limits<long long>::max();
    for (const auto& s : list) m = std::min(m, s.delay_ns);
    minimum[host] = {m, static_cast<int>(list.size())};
  }
  std::vector<Estimate> out;
  const auto local = minimum.find(local_);
  if (local == minimum.end()) return out;
  for (const auto& [host, m] : minimum) {
    if (host == local_) continue;
    out.push_back({host, static_cast<double>(m.first - local->second.first) / 1e6, m.second});
  }
  return out;
}

class ClockCheck::Impl {
 public:
  Impl(const runtime::LaunchSpec& spec, const std::string& host, int domain, double threshold_ms)
      : host_(host), threshold_ms_(threshold_ms), estimator_(host), executor_(options(spec, host, domain)) {
    for (const auto& h : spec.hosts) hosts_.insert(h.name);
    runtime::Context& ctx = executor_.make_context({"launch@" + host, "nsteer_launch", "", host});
    ctx_ = &ctx;
    ctx.subscribe<system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat,
                                     [this](const system::Heartbeat& hb, const runtime::SampleInfo& info) {
                                       // Hosts of this launch file only (another deployment on
                                       // the domain is not ours to judge).
                                       if (!hosts_.contains(hb.host())) return;
                                       estimator_.add(hb.host(), hb.stamp(), info.receive_time);
                                     });
    ctx.every(runtime::kNanosPerSecond, [this] { evaluate(); });
    thread_ = std::thread([this] {
      try {
        executor_.run();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "nsteer launch: clock check stopped: %s\n", e.what());
      }
    });
  }
  ~Impl() {
    executor_.stop();
    thread_.join();
  }

 private:
  static dds::ExecutorOptions options(const runtime::LaunchSpec& spec, const std::string& host, int domain) {
    dds::ExecutorOptions o;
    o.domain = domain;
    o.qos_file = spec.qos_file;
    o.participant_profile = spec.qos_profile;
    if (spec.discovery_server) o.discovery_server = spec.discovery_server->locator();
    // Under DDS Security the launcher is an operator tool: the identity "nsteer" of make-certs.sh.
    if (!spec.security_dir.empty()) o.security_identity = spec.security_dir + "/nsteer";
    o.host = host;
    o.process = "nsteer launch (clock check)";
    o.handle_signals = false;  // the launcher handles them and destroys us
    return o;
  }

  void evaluate() {
    for (const auto& e : estimator_.estimates(ctx_->now())) {
      const bool over = std::abs(e.offset_ms) > threshold_ms_;
      const bool warned = warned_.contains(e.host);
      int& streak = over_streak_[e.host];
      streak = over ? streak + 1 : 0;
      char text[512];
      if (first_.insert(e.host).second && !over) {
        // Once per host, on stdout only: the check runs and what it sees.
        std::printf(
            "nsteer launch: clock check: host '%s' within %.1f ms of this host (%+.2f ms over %d "
            "heartbeats)\n",
            e.host.c_str(), threshold_ms_, e.offset_ms, e.samples);
        std::fflush(stdout);
      }
      if (streak >= ClockCheck::kPersist && !warned) {
        std::snprintf(
            text, sizeof text,
            "clock check: host '%s' is %+.2f ms from this host '%s' (limit %.1f ms; min of receive time - "
            "stamp over %d heartbeats in 10 s, minus this host's: %s). Measurement stamps from '%s' are not "
            "comparable with ours: check chrony "
            "(deploy/README.md)",
            e.host.c_str(), e.offset_ms, host_.c_str(), threshold_ms_, e.samples,
            e.offset_ms < 0 ? "its clock is ahead of ours"
                            : "its clock is behind ours, or its minimum latency to us is that much higher "
                              "than on this host",
            e.host.c_str());
        ctx_->event(runtime::Severity::warn, text);
        warned_.insert(e.host);
      } else if (warned && std::abs(e.offset_ms) < threshold_ms_ / 2) {
        std::snprintf(text, sizeof text,
                      "clock check: host '%s' is back within %.1f ms of this host (%+.2f ms)", e.host.c_str(),
                      threshold_ms_ / 2, e.offset_ms);
        ctx_->event(runtime::Severity::info, text);
        warned_.erase(e.host);
      }
    }
  }

  std::string host_;
  double threshold_ms_;
  ClockOffsetEstimator estimator_;  // used on the executor thread only
  std::set<std::string> hosts_, warned_, first_;
  std::map<std::string, int> over_streak_;
  dds::DdsExecutor executor_;
  runtime::Context* ctx_ = nullptr;
  std::thread thread_;
};

ClockCheck::ClockCheck(const runtime::LaunchSpec& spec, const std::string& host, int domain,
                       double threshold_ms)
    : impl_(std::make_unique<Impl>(spec, host, domain, threshold_ms)) {}

ClockCheck::~ClockCheck() = default;

}  // namespace nsteer::cli
