// The needle insertion device (insertion carriage + needle rotation) as the nid_driver node
// sees it. Backends: `gertbot` (Gertbot PWM board on the Raspberry Pi UART; gertbot_backend.hpp)
// and, later, `sim` (integrates the commands). Backends speak SI: velocities in, positions out.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nsteer/runtime/status.hpp>
#include <nsteer/runtime/time.hpp>

namespace nsteer::nid_driver {

struct BackendEvent {
  runtime::Severity severity;
  std::string text;
};

struct NidReading {
  bool fresh = false;        // new positions since the last read
  bool healthy = false;      // false: the device cannot be trusted to move (reason says why)
  runtime::Nanos stamp = 0;  // ns, measurement time on the node's clock
  double insertion = 0.0;    // m, carriage travel from the encoder zero
  double roll = 0.0;         // rad, needle rotation from the encoder zero
  std::string reason;
  std::vector<BackendEvent> events;
};

class NidBackend {
 public:
  virtual ~NidBackend() = default;
  // All calls return at once and never throw.
  virtual void start(runtime::Nanos now) = 0;
  virtual NidReading read(runtime::Nanos now) = 0;
  // m/s, rad/s until `until` (node clock): the motors stop by themselves then unless a later
  // drive() renews them — the in-band timeout of the watchdog (devices::CommandWatchdog::Output),
  // so a node whose thread is held up (e.g. inside a DDS write) cannot leave the NID running.
  virtual void drive(runtime::Nanos now, double insertion_velocity, double roll_velocity, runtime::Nanos until) = 0;
  virtual void stop(runtime::Nanos now) = 0;            // both motors off
  virtual void emergency_stop(runtime::Nanos now) = 0;  // hard stop; needs reset()
  virtual void reset(runtime::Nanos now) = 0;           // re-arm after an emergency stop or board error
};

}  // namespace nsteer::nid_driver
