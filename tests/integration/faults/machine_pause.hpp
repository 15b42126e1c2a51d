// Machine-wide pauses for the real-time soak (dds_soak.hpp): a monitor thread in the soak's own
// process sleeps sleep_ms at a time on CLOCK_MONOTONIC and records every wake-up more than
// threshold_ms late, and every sleep over which CLOCK_REALTIME or CLOCK_BOOTTIME advanced more
// than threshold_ms apart from CLOCK_MONOTONIC (a step of the wall clock; a suspend of the VM).
// With each record go the three clocks' advances, /proc/stat's steal time and
// /proc/pressure/cpu's "some" stall time over the sleep (both sampled about every 100 ms, so
// they cover up to 100 ms more than the sleep).
//
// The thread asks for SCHED_FIFO (priority 1; granted to root): it then preempts every ordinary
// process, so a late wake-up is not CPU contention inside the machine but the machine itself not
// running (the VM descheduled or paused by its host, or the kernel busy). Without it (realtime()
// false) a pause may also be the soak process starved by the load.
//
// attribute() then names the cause of each of the controller's long periods (control/status
// stamps, CLOCK_REALTIME): a period whose excess over the nominal one is at least half covered
// by a record of the monitor — another process, stalled over the same wall-clock interval — is
// a "machine pause" (or a "clock jump" when the wall clock stepped); one the monitor did not
// see stalled is a "node" stall (the controller, or what it waits for, alone).
#pragma once

#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace nsteer::testing {

// The three clocks read together (ns).
struct ClockReading {
  std::int64_t monotonic = 0, realtime = 0, boottime = 0;
};

inline ClockReading read_clocks() {
  auto ns = [](clockid_t id) {
    timespec t{};
    clock_gettime(id, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
  };
  ClockReading r;
  r.monotonic = ns(CLOCK_MONOTONIC);
  r.realtime = ns(CLOCK_REALTIME);
  r.boottime = ns(CLOCK_BOOTTIME);
  return r;
}

struct MachinePause {
  enum class Kind { pause, clock_jump, suspend };
  Kind kind = Kind::pause;
  std::int64_t realtime_from_ns = 0, realtime_to_ns = 0;  // CLOCK_REALTIME before the sleep, after the wake-up
  double monotonic_ms = 0, realtime_ms = 0, boottime_ms = 0;  // each clock's advance over the sleep
  double oversleep_ms = 0;                                     // monotonic advance minus the sleep asked for
  double steal_ms = -1, cpu_pressure_ms = -1;                  // -1: not readable on this machine
};

inline const char* to_string(MachinePause::Kind k) {
  switch (k) {
    case MachinePause::Kind::pause: return "pause";
    case MachinePause::Kind::clock_jump: return "clock_jump";
    case MachinePause::Kind::suspend: return "suspend";
  }
  return "?";
}

// One sleep of requested_ms between two readings: a record when it overslept by more than
// threshold_ms or the clocks drifted apart by more than threshold_ms; otherwise kept = false.
// A suspend (BOOTTIME ahead of MONOTONIC) wins over a clock jump, which wins over a pause.
inline MachinePause classify_sleep(const ClockReading& before, const ClockReading& after, double requested_ms,
                                   double threshold_ms, bool& kept) {
  MachinePause p;
  p.realtime_from_ns = before.realtime;
  p.realtime_to_ns = after.realtime;
  p.monotonic_ms = static_cast<double>(after.monotonic - before.monotonic) / 1e6;
  p.realtime_ms = static_cast<double>(after.realtime - before.realtime) / 1e6;
  p.boottime_ms = static_cast<double>(after.boottime - before.boottime) / 1e6;
  p.oversleep_ms = p.monotonic_ms - requested_ms;
  const bool suspended = p.boottime_ms - p.monotonic_ms > threshold_ms;
  const bool jumped = std::abs(p.realtime_ms - p.monotonic_ms) > threshold_ms;
  const bool overslept = p.oversleep_ms > threshold_ms;
  kept = suspended || jumped || overslept;
  p.kind = suspended ? MachinePause::Kind::suspend : jumped ? MachinePause::Kind::clock_jump : MachinePause::Kind::pause;
  return p;
}

// One of the controller's periods longer than the outlier threshold, from its two stamps.
struct PeriodOutlier {
  std::int64_t from_ns = 0, to_ns = 0;  // control/status stamps (CLOCK_REALTIME)
  long missed = 0;                      // missed cycles counted for this period
  std::string cause;                    // attribute(): "machine pause", "clock jump" or "node"
  double covered_ms = 0;                // of the period's excess, covered by the monitor's records
  double period_ms() const { return static_cast<double>(to_ns - from_ns) / 1e6; }
};

// Names each outlier's cause from the monitor's records (see the top of this file). The
// records' wall-clock intervals are those of whole sleeps (sleep_ms longer than the stall).
inline void attribute(std::vector<PeriodOutlier>& outliers, const std::vector<MachinePause>& pauses, double nominal_ms) {
  for (auto& o : outliers) {
    double stalled_ns = 0, jumped_ns = 0;
    for (const auto& p : pauses) {
      const std::int64_t overlap = std::min(o.to_ns, p.realtime_to_ns) - std::max(o.from_ns, p.realtime_from_ns);
      if (overlap <= 0) continue;
      (p.kind == MachinePause::Kind::clock_jump ? jumped_ns : stalled_ns) += static_cast<double>(overlap);
    }
    const double excess_ns = std::max(0.0, (o.period_ms() - nominal_ms) * 1e6);
    o.covered_ms = std::min(excess_ns, stalled_ns + jumped_ns) / 1e6;
    if (excess_ns > 0 && jumped_ns >= 0.5 * excess_ns) o.cause = "clock jump";
    else if (excess_ns > 0 && stalled_ns + jumped_ns >= 0.5 * excess_ns) o.cause = "machine pause";
    else o.cause = "node";
  }
}

// Steal time and CPU "some" pressure since boot, ms (-1 when unreadable).
inline double proc_stat_steal_ms() {
  std::ifstream f("/proc/stat");
  std::string cpu;
  long long v[8] = {};
  if (!(f >> cpu) || cpu != "cpu") return -1;
  for (auto& x : v)
    if (!(f >> x)) return -1;
  return static_cast<double>(v[7]) * 1e3 / static_cast<double>(sysconf(_SC_CLK_TCK));  // 8th field: steal
}
inline double cpu_pressure_some_ms() {
  std::ifstream f("/proc/pressure/cpu");
  std::string line;
  if (!std::getline(f, line) || line.rfind("some", 0) != 0) return -1;
  const auto at = line.find("total=");
  if (at == std::string::npos) return -1;
  return std::stod(line.substr(at + 6)) / 1e3;  // µs
}

class PauseMonitor {
 public:
  explicit PauseMonitor(double threshold_ms = 100.0, double sleep_ms = 2.0)
      : threshold_ms_(threshold_ms), sleep_ms_(sleep_ms) {}
  ~PauseMonitor() { stop(); }
  PauseMonitor(const PauseMonitor&) = delete;
  PauseMonitor& operator=(const PauseMonitor&) = delete;

  void start() {
    if (thread_.joinable()) return;
    stop_ = false;
    steal_start_ = proc_stat_steal_ms();
    pressure_start_ = cpu_pressure_some_ms();
    thread_ = std::thread([this] { loop(); });
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::vector<MachinePause> pauses() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pauses_;
  }
  long sleeps() const { return sleeps_.load(); }
  bool realtime() const { return realtime_.load(); }  // SCHED_FIFO granted
  double max_oversleep_ms() const { return max_oversleep_ms_.load(); }
  double threshold_ms() const { return threshold_ms_; }
  // Steal and CPU pressure accrued since start() (-1 when unreadable).
  double steal_ms() const {
    const double now = proc_stat_steal_ms();
    return now < 0 || steal_start_ < 0 ? -1 : now - steal_start_;
  }
  double cpu_pressure_ms() const {
    const double now = cpu_pressure_some_ms();
    return now < 0 || pressure_start_ < 0 ? -1 : now - pressure_start_;
  }

 private:
  void loop() {
    sched_param sp{};
    sp.sched_priority = 1;
    realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    const auto sleep_ns = static_cast<long>(sleep_ms_ * 1e6);
    double steal = proc_stat_steal_ms(), pressure = cpu_pressure_some_ms();
    const int sample_every = std::max(1, static_cast<int>(100.0 / sleep_ms_));
    for (int i = 0; !stop_; ++i) {
      const ClockReading before = read_clocks();
      timespec req{sleep_ns / 1'000'000'000, sleep_ns % 1'000'000'000};
      clock_nanosleep(CLOCK_MONOTONIC, 0, &req, nullptr);
      const ClockReading after = read_clocks();
      ++sleeps_;
      bool kept = false;
      MachinePause p = classify_sleep(before, after, sleep_ms_, threshold_ms_, kept);
      if (p.oversleep_ms > max_oversleep_ms_.load()) max_oversleep_ms_ = p.oversleep_ms;
      if (kept || i % sample_every == 0) {
        const double steal_now = proc_stat_steal_ms(), pressure_now = cpu_pressure_some_ms();
        if (kept) {
          p.steal_ms = steal_now < 0 || steal < 0 ? -1 : steal_now - steal;
          p.cpu_pressure_ms = pressure_now < 0 || pressure < 0 ? -1 : pressure_now - pressure;
          std::lock_guard<std::mutex> lock(mutex_);
          pauses_.push_back(p);
        }
        steal = steal_now;
        pressure = pressure_now;
      }
    }
  }

  double threshold_ms_, sleep_ms_;
  double steal_start_ = -1, pressure_start_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<long> sleeps_{0};
  std::atomic<bool> realtime_{false};
  std::atomic<double> max_oversleep_ms_{0.0};
  mutable std::mutex mutex_;
  std::vector<MachinePause> pauses_;
  std::thread thread_;
};

}  // namespace nsteer::testing
