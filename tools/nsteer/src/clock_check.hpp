// The remote-clock check of `nsteer launch --host H`: every fusion step pairs measurements by
// their stamps, so a host whose clock is off by more than 1 ms from this one's is reported
// (stderr and system/event, severity warn) while the launch runs.
//
// Estimate, from heartbeats only (one-way: sender's stamp, our receive time):
//   d(host) = min over the last 10 s of (receive time - stamp), per host
//   offset estimate(remote) = d(remote) - d(this host)
// d(this host) is the local minimum latency (the launcher's own clock cancels out); d(remote)
// is (our clock - remote clock) + the remote minimum latency. So the estimate is
//   (our clock - remote clock) + (min one-way latency from remote - min latency on this host):
// a remote clock ahead of ours by x gives -x + that latency difference, one behind gives
// +x + it. One-way stamps cannot separate the two terms: on a link whose minimum latency
// exceeds ~1 ms the check reports a clock that is fine, and a clock behind by x shows as
// x plus the latency. On a LAN (minimum latency ~0.1 ms) the estimate is the offset to within
// that. It is a sanity check for chrony (deploy/chrony), not a clock synchronisation.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nsteer/runtime/launch.hpp>

namespace nsteer::cli {

// The estimator alone (no DDS): feed it heartbeats, ask it per remote host.
class ClockOffsetEstimator {
 public:
  static constexpr long long kWindowNs = 10'000'000'000;  // 10 s of heartbeats (20 per node)
  static constexpr int kMinSamples = 8;                   // per host, in the window

  explicit ClockOffsetEstimator(std::string local_host) : local_(std::move(local_host)) {}
  void add(const std::string& host, long long stamp_ns, long long receive_ns);
  struct Estimate {
    std::string host;
    double offset_ms;  // d(remote) - d(local): > 0 remote clock behind ours, < 0 ahead
    int samples;
  };
  // Remote hosts with enough heartbeats in the window ending at now_ns (this host too).
  std::vector<Estimate> estimates(long long now_ns);

 private:
  struct Sample {
    long long receive_ns, delay_ns;
  };
  std::string local_;
  std::map<std::string, std::vector<Sample>> samples_;
};

// Runs the check on a participant of its own (the launch file's domain, QoS file, profile and
// discovery server) until destroyed, over the heartbeats of the launch file's hosts. Warns once per host when
// |estimate| exceeds threshold_ms at kPersist evaluations (1 s apart) in a row, and says so again (info) when
// it is back under half of it. (A loaded machine delays every heartbeat of a start-up burst by milliseconds:
// measured +5.4 ms from 6 heartbeats with the load average at 18 on 2 cores, between clocks that
// are one; the sample minimum and persistence keep that out.)
class ClockCheck {
 public:
  static constexpr int kPersist = 3;
  ClockCheck(const runtime::LaunchSpec& spec, const std::string& host, int domain, double threshold_ms);
  ~ClockCheck();
  ClockCheck(const ClockCheck&) = delete;
  ClockCheck& operator=(const ClockCheck&) = delete;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nsteer::cli
