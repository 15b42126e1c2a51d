// `sim` backend: the NID's insertion carriage and needle rotation as sim::NidModel — velocity
// commands followed with a motor lag under velocity / acceleration limits, stroke limits, and
// encoder-quantised positions. It starts at insertion 0, roll 0: the state sim_world starts from.
#pragma once

#include <nsteer/nid_driver/backend.hpp>
#include <nsteer/sim/actuators.hpp>

namespace nsteer::nid_driver {

class SimNidBackend final : public NidBackend {
 public:
  explicit SimNidBackend(const sim::NidLimits& limits);
  void start(runtime::Nanos now) override;
  NidReading read(runtime::Nanos now) override;
  void drive(runtime::Nanos now, double insertion_velocity, double roll_velocity, runtime::Nanos until) override;
  void stop(runtime::Nanos now) override;
  void emergency_stop(runtime::Nanos now) override;
  void reset(runtime::Nanos now) override;

 private:
  sim::NidModel nid_;
  bool started_ = false;
};

}  // namespace nsteer::nid_driver
