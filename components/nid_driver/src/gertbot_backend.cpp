#include <nsteer/nid_driver/gertbot_backend.hpp>

namespace nsteer::nid_driver {

GertbotBackend::GertbotBackend(GertbotBackendConfig config) : config_(std::move(config)), client_(config_.client) {
  if (!(config_.insertion_full_speed > 0.0) || !(config_.roll_full_speed > 0.0)) {
    throw devices::DeviceError("full speeds must be positive");
  }
  thread_ = std::thread([this] { deadman(); });
}

GertbotBackend::~GertbotBackend() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void GertbotBackend::deadman() {
  std::unique_lock lock(mutex_);
  while (!quit_) {
    if (!deadline_) {
      wake_.wait(lock);
    } else if (std::chrono::steady_clock::now() < *deadline_) {
      wake_.wait_until(lock, *deadline_);
    } else {
      client_.stop();
      deadline_.reset();
      ++deadman_stops_;
    }
  }
}

void GertbotBackend::start(runtime::Nanos now) {
  std::lock_guard lock(mutex_);
  client_.start(now);
}

NidReading GertbotBackend::read(runtime::Nanos now) {
  std::lock_guard lock(mutex_);
  devices::gertbot::PollResult p = client_.poll(now);
  NidReading r;
  if (deadman_stops_ > 0) {
    r.events.push_back({runtime::Severity::warn,
                        "deadman: motors stopped by the backend at the end of the last drive (the node's thread "
                        "was late by more than the command's validity)"});
    deadman_stops_ = 0;
  }
  for (auto& e : p.events) r.events.push_back({e.severity, std::move(e.text)});
  r.healthy = p.healthy && have_counts_;
  r.reason = p.reason;
  if (p.counts[0] && p.counts[1]) {
    counts_ = {*p.counts[0], *p.counts[1]};
    have_counts_ = true;
    r.fresh = true;
    r.stamp = p.counts_time;
    r.healthy = p.healthy;
  } else if (!have_counts_ && r.reason.empty()) {
    r.reason = "no encoder reading yet";
  }
  r.insertion = counts_[0] * config_.insertion_m_per_count;
  r.roll = counts_[1] * config_.roll_rad_per_count;
  return r;
}

void GertbotBackend::drive(runtime::Nanos now, double insertion_velocity, double roll_velocity, runtime::Nanos until) {
  {
    std::lock_guard lock(mutex_);
    if (until <= now) {  // nothing left of the command: stop rather than start a motor
      client_.stop();
      deadline_.reset();
      return;
    }
    client_.drive(0, insertion_velocity / config_.insertion_full_speed);
    client_.drive(1, roll_velocity / config_.roll_full_speed);
    deadline_ = std::chrono::steady_clock::now() + std::chrono::nanoseconds(until - now);
  }
  wake_.notify_all();
}

void GertbotBackend::stop(runtime::Nanos) {
  std::lock_guard lock(mutex_);
  client_.stop();
  deadline_.reset();
}

void GertbotBackend::emergency_stop(runtime::Nanos) {
  std::lock_guard lock(mutex_);
  client_.emergency_stop();
  deadline_.reset();
}

void GertbotBackend::reset(runtime::Nanos now) {
  std::lock_guard lock(mutex_);
  client_.reconfigure(now);
}

}  // namespace nsteer::nid_driver
