#include <nsteer/nid_driver/sim_backend.hpp>

namespace nsteer::nid_driver {

SimNidBackend::SimNidBackend(const sim::NidLimits& limits) : nid_(0.0, 0.0, limits) {}

void SimNidBackend::start(runtime::Nanos now) {
  nid_.advance(now);
  started_ = true;
}

NidReading SimNidBackend::read(runtime::Nanos now) {
  nid_.advance(now);
  NidReading r;
  r.stamp = now;
  r.fresh = started_;
  r.healthy = started_;
  if (!started_) r.reason = "not started";
  r.insertion = nid_.insertion_encoder();
  r.roll = nid_.roll_encoder();
  return r;
}

// The model's command runs out at `until` by itself: a node that stops calling (its thread held
// up, its process frozen) leaves the carriage decelerating from then on, as the gertbot deadman.
void SimNidBackend::drive(runtime::Nanos now, double insertion_velocity, double roll_velocity, runtime::Nanos until) {
  if (!started_) return;
  nid_.command(now, insertion_velocity, roll_velocity, until - now);  // ≤ 0: stop now
}

void SimNidBackend::stop(runtime::Nanos now) { nid_.stop(now); }
void SimNidBackend::emergency_stop(runtime::Nanos now) { nid_.stop(now); }
void SimNidBackend::reset(runtime::Nanos now) { nid_.advance(now); }

}  // namespace nsteer::nid_driver
