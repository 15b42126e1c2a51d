#include <nsteer/control/phase_machine.hpp>

#include <sstream>

namespace nsteer::control {

std::string_view phase_name(ControllerPhase p) {
  switch (p) {
    case ControllerPhase::idle: return "IDLE";
    case ControllerPhase::armed: return "ARMED";
    case ControllerPhase::align: return "ALIGN";
    case ControllerPhase::insert: return "INSERT";
    case ControllerPhase::reached: return "REACHED";
    case ControllerPhase::retract: return "RETRACT";
    case ControllerPhase::hold: return "HOLD";
    case ControllerPhase::stop: return "STOP";
    case ControllerPhase::fault: return "FAULT";
  }
  return "?";
}

void PhaseMachine::enter(ControllerPhase p, std::string reason, double t) {
  phase_ = p;
  reason_ = std::move(reason);
  phase_start_ = t;
  latched_ = false;
  retract_after_stop_ = false;
}

void PhaseMachine::safety_stop(std::string reason, bool retract, double t) {
  enter(ControllerPhase::stop, std::move(reason) + (retract ? ": stopping, then retracting" : ": stopped, RESET to clear"),
        t);
  latched_ = true;
  retract_after_stop_ = retract;
  stop_cause_ = reason_.substr(0, reason_.find(": stop"));
}

bool PhaseMachine::moving() const {
  return phase_ == ControllerPhase::align || phase_ == ControllerPhase::insert || phase_ == ControllerPhase::reached || phase_ == ControllerPhase::hold ||
         phase_ == ControllerPhase::retract;
}

Goal PhaseMachine::goal() const {
  switch (phase_) {
    case ControllerPhase::align: return Goal::align;
    case ControllerPhase::insert: return Goal::insert;
    case ControllerPhase::retract: return Goal::retract;
    default: return Goal::hold;
  }
}

bool PhaseMachine::command(Command c, std::string_view origin) {
  const std::string by = origin.empty() ? std::string() : " from " + std::string(origin);
  switch (c) {
    case Command::start:
      if (latched()) {
        if (reason_.find("(START refused: RESET first)") == std::string::npos) reason_ += " (START refused: RESET first)";
        return false;
      }
      if (phase_ == ControllerPhase::idle || phase_ == ControllerPhase::stop) {
        enter(ControllerPhase::armed, "START" + by, -1.0);
        return true;
      }
      return false;  // already running: nothing to do
    case Command::stop: {
      if (phase_ == ControllerPhase::fault || phase_ == ControllerPhase::idle) return false;
      const bool was_latched = latched_;  // the operator's STOP cancels a pending retraction, not the latch
      enter(ControllerPhase::stop, "STOP" + by, -1.0);
      latched_ = was_latched;
      return true;
    }
    case Command::retract:
      if (phase_ == ControllerPhase::align || phase_ == ControllerPhase::insert || phase_ == ControllerPhase::reached || phase_ == ControllerPhase::hold ||
          phase_ == ControllerPhase::stop) {
        enter(ControllerPhase::retract, "RETRACT" + by, -1.0);
        return true;
      }
      return false;
    case Command::reset:
      if (phase_ == ControllerPhase::fault || phase_ == ControllerPhase::stop) {
        enter(ControllerPhase::idle, "RESET" + by + "; waiting for START", -1.0);
        return true;
      }
      return false;
  }
  return false;
}

void PhaseMachine::update(const PhaseObservation& obs, double t) {
  if (phase_start_ < 0.0) phase_start_ = t;
  switch (phase_) {
    case ControllerPhase::idle:
    case ControllerPhase::fault: return;
    case ControllerPhase::stop:
      if (!retract_after_stop_ || t - phase_start_ < times_.stop_dwell) return;
      if (!obs.invalid.empty() || !obs.missing.empty()) {
        reason_ = "retraction waiting: " + std::string(!obs.invalid.empty() ? obs.invalid : obs.missing);
        return;
      }
      return enter(ControllerPhase::retract, "retracting after STOP (" + stop_cause_ + ")", t);
    case ControllerPhase::armed:
      if (!obs.invalid.empty()) return enter(ControllerPhase::fault, std::string(obs.invalid), t);
      if (!obs.missing.empty()) {
        reason_ = "armed, waiting: " + std::string(obs.missing);
        return;
      }
      if (!obs.target_valid) {
        reason_ = "armed, waiting: target not tracked";
        return;
      }
      if (times_.align_timeout > 0.0) return enter(ControllerPhase::align, "aligning the bevel", t);
      return enter(ControllerPhase::insert, "inserting", t);
    default: break;
  }
  // Moving phases.
  if (!obs.invalid.empty()) return enter(ControllerPhase::fault, std::string(obs.invalid), t);
  if (!obs.missing.empty()) return safety_stop(std::string(obs.missing), false, t);
  if (!obs.limit.empty() && phase_ != ControllerPhase::retract) return safety_stop(std::string(obs.limit), true, t);
  const std::string lost = obs.target_lost.empty() ? std::string("target lost") : std::string(obs.target_lost);
  switch (phase_) {
    case ControllerPhase::align:
    case ControllerPhase::insert:
      if (!obs.target_valid) {
        resume_ = phase_;
        return enter(ControllerPhase::hold, lost + ": holding with compensation", t);
      }
      if (obs.target_reached) return enter(ControllerPhase::reached, "target reached (z_t <= 0)", t);
      if (phase_ == ControllerPhase::align && (obs.aligned || t - phase_start_ >= times_.align_timeout)) {
        return enter(ControllerPhase::insert, obs.aligned ? "aligned: inserting" : "alignment timeout: inserting", t);
      }
      return;
    case ControllerPhase::hold:
      if (obs.target_valid) return enter(resume_, "target found again", t);
      if (t - phase_start_ >= times_.tracking_lost_timeout) {
        std::ostringstream s;
        s << lost << " for " << times_.tracking_lost_timeout << " s (tracking_lost_timeout_s): retracting";
        return enter(ControllerPhase::retract, s.str(), t);
      }
      return;
    case ControllerPhase::retract:
      if (obs.needle_out) return enter(ControllerPhase::idle, "retracted; waiting for START", t);
      return;
    default: return;
  }
}

}  // namespace nsteer::control
