#include <nsteer/msgs/names.hpp>

namespace nsteer::msgs {

std::string_view phase_name(nsteer::control::Phase phase) {
  using nsteer::control::Phase;
  switch (phase) {
    case Phase::PHASE_IDLE: return "IDLE";
    case Phase::PHASE_ARMED: return "ARMED";
    case Phase::PHASE_ALIGN: return "ALIGN";
    case Phase::PHASE_INSERT: return "INSERT";
    case Phase::PHASE_REACHED: return "REACHED";
    case Phase::PHASE_RETRACT: return "RETRACT";
    case Phase::PHASE_HOLD: return "HOLD";
    case Phase::PHASE_STOP: return "STOP";
    case Phase::PHASE_FAULT: return "FAULT";
  }
  return "UNKNOWN";
}

}  // namespace nsteer::msgs
