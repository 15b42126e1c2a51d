#include <nsteer/steering_controller/steering_controller_node.hpp>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <nsteer/estimation/tissue_estimator.hpp>
#include <nsteer/msgs/eigen.hpp>
#include <nsteer/runtime/component.hpp>

namespace nsteer::steering_controller {

using runtime::Range;
using control::ControllerPhase;

namespace {

control::Method method_from(const std::string& s) {
  if (s == "remote_centre") return control::Method::remote_centre;
  if (s == "nid_at_insertion") return control::Method::nid_at_insertion;
  return control::Method::free_base;
}

bool finite(double x) { return std::isfinite(x); }

std::string age_problem(const char* topic, runtime::Nanos now, runtime::Nanos stamp, double max_age) {
  // In double: a bad sample's stamp may be anything (INT64_MIN included).
  const double age = 1e-9 * (static_cast<double>(now) - static_cast<double>(stamp));
  std::ostringstream s;
  if (age < -max_age) {
    // A stamp from the future would never go stale: the age check defeated.
    s << topic << " stamped " << -age << " s in the future (limit " << max_age << " s)";
    return s.str();
  }
  if (age <= max_age) return {};
  s << topic << " stale: " << age << " s old (limit " << max_age << " s)";
  return s.str();
}

}  // namespace

SteeringControllerNode::Params SteeringControllerNode::Params::load(runtime::ParamReader& r, std::string_view) {
  Params p;
  p.rate = r.optional("rate_hz", p.rate, "Hz", "control rate", Range{1.0, 1000.0});
  p.command_validity = r.optional("command_validity_s", p.command_validity, "s",
                                  "valid_for_ns of each command; the drivers stop by themselves past it", Range{1e-3, 1.0});
  p.target_max_age = r.optional("target_max_age_s", p.target_max_age, "s", "imaging/target age limit", Range{1e-3, 10.0});
  p.estimate_max_age =
      r.optional("estimate_max_age_s", p.estimate_max_age, "s", "estimation/needle age limit", Range{1e-3, 10.0});
  p.robot_state_max_age = r.optional("robot_state_max_age_s", p.robot_state_max_age, "s",
                                     "actuation/robot_state age limit", Range{1e-3, 1.0});
  p.nid_state_max_age =
      r.optional("nid_state_max_age_s", p.nid_state_max_age, "s", "actuation/nid_state age limit", Range{1e-3, 1.0});
  p.wrench_max_age = r.optional("wrench_max_age_s", p.wrench_max_age, "s", "sensing/wrench age limit", Range{1e-3, 1.0});
  p.align_timeout = r.optional("align_timeout_s", p.align_timeout, "s", "time in ALIGN before inserting anyway (0: no ALIGN)",
                               Range{0.0, 60.0});
  p.tracking_lost_timeout = r.optional("tracking_lost_timeout_s", p.tracking_lost_timeout, "s",
                                       "time in HOLD with the target lost or stale before RETRACT", Range{0.0, 60.0});
  p.stop_dwell = r.optional("stop_dwell_s", p.stop_dwell, "s", "time in STOP after a limit before RETRACT", Range{0.0, 10.0});
  p.max_lateral_force = r.optional("max_lateral_force_n", p.max_lateral_force, "N",
                                   "lateral base force |f_lat| above this: STOP, then RETRACT", Range{1e-3, 10.0});
  p.max_depth = r.optional("max_depth_m", p.max_depth, "m", "insertion depth beyond this: STOP, then RETRACT",
                           Range{1e-3, 0.3});
  p.retract_clearance = r.optional("retract_clearance_m", p.retract_clearance, "m",
                                   "RETRACT ends once the model's tip is this far out of the tissue", Range{0.0, 0.01});
  p.nid_stroke_end = r.optional("nid_stroke_end_m", p.nid_stroke_end, "m",
                                "NID insertion at or below which RETRACT backs the needle out with the arm",
                                Range{0.0, 0.01});
  p.align_tolerance = r.optional("align_tolerance_rad", p.align_tolerance, "rad", "|sigma| that ends ALIGN", Range{1e-4, 3.2});
  p.align_theta_tolerance = r.optional("align_theta_tolerance_rad", p.align_theta_tolerance, "rad",
                                       "and theta (tip axis to target) that ends ALIGN (pi: sigma only)", Range{1e-4, 3.2});
  p.use_measured_force = r.optional("use_measured_force", p.use_measured_force, "",
                                    "e5 rate from sensing/wrench (false: from the model)");
  p.wrench_sign = r.optional("wrench_sign", p.wrench_sign, "", "+1: sensing/wrench is the force on the needle, -1: on the sensor",
                             Range{-1.0, 1.0});
  if (p.wrench_sign != 1.0 && p.wrench_sign != -1.0) r.fail("wrench_sign", "must be +1 or -1");

  control::ControllerParams& c = p.control;
  c.method = method_from(r.choice("method", "free_base", {"free_base", "remote_centre", "nid_at_insertion"},
                                  "paper Case II steering method (1, 2 or 3)"));
  c.v_tip = r.optional("v_tip_mps", c.v_tip, "m/s", "e1 insertion speed", Range{1e-5, 0.05});
  c.v_retract = r.optional("v_retract_mps", c.v_retract, "m/s", "e1 speed when retracting", Range{1e-5, 0.05});
  c.lambda_theta = r.optional("lambda_theta", c.lambda_theta, "1/s", "e2 gain", Range{1e-3, 100.0});
  c.lambda_sigma = r.optional("lambda_sigma", c.lambda_sigma, "1/s", "e3 gain", Range{1e-3, 100.0});
  c.lambda_force = r.optional("lambda_force", c.lambda_force, "1/s", "e5 gain with free_base and nid_at_insertion",
                              Range{1e-3, 100.0});
  c.lambda_force_remote_centre = r.optional("lambda_force_remote_centre", c.lambda_force_remote_centre, "1/s",
                                            "e5 gain with remote_centre", Range{1e-3, 100.0});
  c.lambda_method = r.optional("lambda_method", c.lambda_method, "1/s", "gain of the method 2 / 3 task", Range{1e-3, 100.0});
  c.e2_max_depth = r.optional("e2_max_depth_m", c.e2_max_depth, "m", "e2 dropped past this insertion depth", Range{0.0, 0.3});
  c.e2_min_z_t = r.optional("e2_min_z_t_m", c.e2_min_z_t, "m", "e2 dropped while the target is less than this far ahead",
                            Range{0.0, 0.1});
  c.lateral_force_task = r.optional("lateral_force_task", c.lateral_force_task, "", "e5 (motion compensation) on");
  c.sigma_min_distance = r.optional("sigma_min_distance_m", c.sigma_min_distance, "m",
                                    "e3 dropped while the target is closer to the tip axis", Range{0.0, 0.01});
  c.pinv.damping = r.optional("damping", c.pinv.damping, "", "pseudo-inverse damping (on J·S)", Range{0.0, 1.0});
  c.damping_remote_centre = r.optional("damping_remote_centre", c.damping_remote_centre, "",
                                       "pseudo-inverse damping (on J·S) with remote_centre", Range{0.0, 1.0});
  c.pinv.rank_tolerance =
      r.optional("rank_tolerance", c.pinv.rank_tolerance, "", "singular values below this × the largest are dropped",
                 Range{0.0, 0.5});
  c.fd.linear = r.optional("fd_step_linear_m", c.fd.linear, "m", "finite-difference step of v_b and v_NID", Range{1e-7, 1e-2});
  c.fd.angular =
      r.optional("fd_step_angular_rad", c.fd.angular, "rad", "finite-difference step of w_b and w_NID", Range{1e-6, 0.1});
  {
    const std::vector<double> scale = r.optional<std::vector<double>>(
        "input_scale", std::vector<double>(c.input_scale.begin(), c.input_scale.end()), "m/s | rad/s",
        "characteristic speed of v_x v_y v_z w_x w_y w_z insertion roll (weighted least norm)", Range{1e-9, 100.0});
    if (scale.size() != c.input_scale.size()) {
      r.fail("input_scale", "needs 8 values (v_x v_y v_z w_x w_y w_z insertion roll), got " + std::to_string(scale.size()));
    }
    std::copy(scale.begin(), scale.end(), c.input_scale.begin());
  }
  {
    runtime::ParamReader l = r.child("limits");
    control::LimiterParams& m = c.limits;
    m.max_linear_velocity = l.optional("max_linear_velocity_mps", m.max_linear_velocity, "m/s", "per axis of v_b", Range{1e-5, 0.25});
    m.max_angular_velocity =
        l.optional("max_angular_velocity_radps", m.max_angular_velocity, "rad/s", "per axis of w_b", Range{1e-4, 3.0});
    m.max_linear_acceleration = l.optional("max_linear_acceleration_mps2", m.max_linear_acceleration, "m/s²", "per axis",
                                           Range{1e-4, 10.0});
    m.max_angular_acceleration = l.optional("max_angular_acceleration_radps2", m.max_angular_acceleration, "rad/s²",
                                            "per axis", Range{1e-3, 50.0});
    m.min_insertion_velocity = l.optional("min_insertion_velocity_mps", m.min_insertion_velocity, "m/s",
                                          "NID, negative = retracting", Range{-0.05, 0.0});
    m.max_insertion_velocity =
        l.optional("max_insertion_velocity_mps", m.max_insertion_velocity, "m/s", "NID", Range{1e-5, 0.05});
    m.max_insertion_acceleration = l.optional("max_insertion_acceleration_mps2", m.max_insertion_acceleration, "m/s²",
                                              "NID", Range{1e-4, 10.0});
    m.max_roll_velocity = l.optional("max_roll_velocity_radps", m.max_roll_velocity, "rad/s", "NID roll", Range{1e-3, 50.0});
    m.max_roll_acceleration =
        l.optional("max_roll_acceleration_radps2", m.max_roll_acceleration, "rad/s²", "NID roll", Range{1e-3, 1000.0});
    l.finish();
  }
  if (const std::string why = c.invalid_reason(); !why.empty()) r.fail(why.substr(0, why.find(' ')), why);
  {
    runtime::ParamReader d = r.child("delay_compensation");
    estimation::TargetPredictorParams& tp = p.target_prediction;
    p.delay_compensation = d.optional("enabled", p.delay_compensation, "",
                                      "steer to imaging/target predicted to the present (periodic motion model)");
    tp.max_horizon = d.optional("max_horizon_s", tp.max_horizon, "s",
                                "longest prediction past the last measurement's stamp (else the measurement)",
                                Range{0.0, 10.0});
    tp.period_min = d.optional("period_min_s", tp.period_min, "s", "shortest breathing period searched", Range{1.0, 60.0});
    tp.period_max = d.optional("period_max_s", tp.period_max, "s", "longest breathing period searched", Range{1.0, 120.0});
    tp.window_max = d.optional("window_max_s", tp.window_max, "s", "measurements kept for the period search",
                               Range{5.0, 600.0});
    tp.max_residual_rms = d.optional("max_residual_rms_m", tp.max_residual_rms, "m",
                                     "largest fit / hold-out residual RMS that still compensates", Range{1e-5, 0.01});
    d.finish();
    if (tp.period_max <= tp.period_min) d.fail("period_max_s", "must be greater than period_min_s");
    if (tp.window_max < tp.min_coverage_periods * tp.period_min) {
      d.fail("window_max_s", "must cover min_coverage_periods (1.2) x period_min_s");
    }
    try {
      tp.validate();
    } catch (const std::invalid_argument& e) {
      d.fail("delay_compensation", e.what());
    }
  }
  {
    runtime::ParamReader t = r.child("tip_correction");
    p.tip_correction = t.optional("enabled", p.tip_correction, "",
                                  "correct the model's tip across its axis with the EM tip (sensing/tip_pose)");
    p.tip_correction_time_constant = t.optional("time_constant_s", p.tip_correction_time_constant, "s",
                                                "low-pass of EM tip − model tip", Range{0.01, 60.0});
    p.tip_correction_max = t.optional("max_m", p.tip_correction_max, "m",
                                      "larger EM − model differences are rejected", Range{1e-4, 0.05});
    p.tip_correction_air_bias = t.optional("air_bias", p.tip_correction_air_bias, "",
                                           "learn EM − model while the tip is in air and still; remove it in tissue");
    p.tip_correction_air_samples = t.optional("air_samples", p.tip_correction_air_samples, "",
                                              "EM samples averaged for the in-air offset", Range{1, 100000});
    t.finish();
  }
  {
    runtime::ParamReader n = r.child("needle");
    p.needle = needle::load_needle(n);
    runtime::ParamReader t = r.child("tissue");
    p.tissue = needle::load_tissue(t);
    runtime::ParamReader o = r.child("model");
    p.model = needle::load_model_options(o);
  }
  return p;
}

nsteer::control::Phase to_msg(ControllerPhase phase) {
  using P = nsteer::control::Phase;
  switch (phase) {
    case ControllerPhase::idle: return P::PHASE_IDLE;
    case ControllerPhase::armed: return P::PHASE_ARMED;
    case ControllerPhase::align: return P::PHASE_ALIGN;
    case ControllerPhase::insert: return P::PHASE_INSERT;
    case ControllerPhase::reached: return P::PHASE_REACHED;
    case ControllerPhase::retract: return P::PHASE_RETRACT;
    case ControllerPhase::hold: return P::PHASE_HOLD;
    case ControllerPhase::stop: return P::PHASE_STOP;
    case ControllerPhase::fault: return P::PHASE_FAULT;
  }
  return P::PHASE_FAULT;
}

SteeringControllerNode::SteeringControllerNode(runtime::Context& ctx, const Params& params)
    : ctx_(ctx),
      params_(params),
      model_(needle::Model(params.needle, params.tissue, params.model)),
      controller_(params.control, model_),
      machine_(control::PhaseTimes{.align_timeout = params.align_timeout,
                                   .tracking_lost_timeout = params.tracking_lost_timeout,
                                   .stop_dwell = params.stop_dwell}),
      predictor_(params.target_prediction) {
  twist_out_ = ctx.writer<nsteer::control::RobotTwist>("control/robot_twist", runtime::Qos::command);
  nid_out_ = ctx.writer<nsteer::control::NidCommand>("control/nid_command", runtime::Qos::command);
  status_out_ = ctx.writer<nsteer::control::ControllerStatus>("control/status", runtime::Qos::state);

  ctx.subscribe<nsteer::imaging::Target>("imaging/target", runtime::Qos::state, [this](const nsteer::imaging::Target& m) {
    target_.invalid = m.valid() && !msgs::is_finite(m.p_0_target()) ? "imaging/target: non-finite p_0_target" : "";
    target_.msg = m;
    // Every valid sample, in every phase: the model is warm by START. A repeated or older stamp
    // is refused by the predictor (counted), never used.
    if (m.valid() && target_.invalid.empty()) {
      (void)predictor_.add(runtime::to_seconds(m.stamp()), msgs::to_eigen(m.p_0_target()));
    }
  });
  ctx.subscribe<nsteer::estimation::NeedleEstimate>(
      "estimation/needle", runtime::Qos::state, [this](const nsteer::estimation::NeedleEstimate& m) {
        const bool ok = finite(m.tissue_offset()[0]) && finite(m.tissue_offset()[1]);
        estimate_.invalid = m.valid() && !ok ? "estimation/needle: non-finite tissue_offset" : "";
        estimate_.msg = m;
      });
  ctx.subscribe<nsteer::actuation::RobotState>(
      "actuation/robot_state", runtime::Qos::state, [this](const nsteer::actuation::RobotState& m) {
        // Finite but absurd (1e300 m) poses poison the needle model as surely as NaN does.
        const bool ok = msgs::is_finite(m.X_0_tcp()) && msgs::to_eigen(m.X_0_tcp().p()).norm() <= 10.0;
        robot_.invalid = ok ? "" : "actuation/robot_state: X_0_tcp non-finite, non-unit or farther than 10 m";
        robot_.msg = m;
      });
  ctx.subscribe<nsteer::actuation::NidState>("actuation/nid_state", runtime::Qos::state,
                                             [this](const nsteer::actuation::NidState& m) {
                                               const bool ok = finite(m.needle_length_outside()) && finite(m.roll()) &&
                                                               finite(m.insertion());
                                               nid_.invalid = ok ? "" : "actuation/nid_state: non-finite insertion, length or roll";
                                               nid_.msg = m;
                                             });
  ctx.subscribe<nsteer::sensing::Wrench>("sensing/wrench", runtime::Qos::sensor, [this](const nsteer::sensing::Wrench& m) {
    wrench_.invalid = m.valid() && !msgs::is_finite(m.force()) ? "sensing/wrench: non-finite force" : "";
    wrench_.msg = m;
  });
  if (params_.tip_correction) {
    ctx.subscribe<nsteer::sensing::TipPose>("sensing/tip_pose", runtime::Qos::sensor,
                                            [this](const nsteer::sensing::TipPose& m) { on_tip_pose(m); });
  }
  ctx.subscribe<nsteer::system::Command>("system/command", runtime::Qos::operator_command,
                                         [this](const nsteer::system::Command& c) { on_command(c); });
  ctx.every(runtime::from_seconds(1.0 / params_.rate), [this] { tick(); });
}

void SteeringControllerNode::on_command(const nsteer::system::Command& c) {
  if (!c.target_node().empty() && c.target_node() != ctx_.info().name) return;
  using K = nsteer::system::CommandKind;
  std::optional<control::Command> cmd;
  switch (c.kind()) {
    case K::COMMAND_START: cmd = control::Command::start; break;
    case K::COMMAND_STOP: cmd = control::Command::stop; break;
    case K::COMMAND_RETRACT: cmd = control::Command::retract; break;
    case K::COMMAND_RESET: cmd = control::Command::reset; break;
    default: return;  // recording commands are not ours
  }
  if (!machine_.command(*cmd, c.origin())) {
    ctx_.event(runtime::Severity::warn, "command refused in phase " + std::string(control::phase_name(machine_.phase())) +
                                            ": " + machine_.reason());
    return;
  }
  // At once, not at the next cycle: two commands between cycles (STOP, then RESET at once) are
  // two transitions, each its own event.
  report_phase();
}

void SteeringControllerNode::report_phase() {
  if (machine_.phase() == last_phase_ && machine_.reason() == last_reason_) return;
  // Against the phase last reported: operator commands change it between cycles too.
  const bool fault = machine_.phase() == ControllerPhase::fault;
  const std::string from = machine_.phase() != last_phase_ ? std::string(control::phase_name(last_phase_)) + " -> " : "";
  ctx_.event(fault ? runtime::Severity::error : machine_.latched() ? runtime::Severity::warn : runtime::Severity::info,
             from + std::string(control::phase_name(machine_.phase())) + ": " + machine_.reason());
  ctx_.set_state(fault ? runtime::NodeState::fault : runtime::NodeState::ok, machine_.reason());
  last_reason_ = machine_.reason();
  last_phase_ = machine_.phase();
}

void SteeringControllerNode::check_inputs(runtime::Nanos now, std::string& invalid, std::string& missing,
                                          std::string& target_lost) const {
  invalid.clear();
  missing.clear();
  target_lost.clear();
  const ControllerPhase ph = machine_.phase();
  const bool needs_target = ph == ControllerPhase::armed || ph == ControllerPhase::align ||
                            ph == ControllerPhase::insert || ph == ControllerPhase::hold;
  const bool needs_wrench = params_.use_measured_force && params_.control.lateral_force_task;
  auto check = [&](const auto& latest, const char* topic, double max_age, bool required) {
    if (!required || !invalid.empty()) return;
    if (!latest.invalid.empty()) {
      invalid = latest.invalid;
      return;
    }
    if (!missing.empty()) return;
    if (!latest.msg) {
      missing = std::string("no ") + topic + " yet";
      return;
    }
    missing = age_problem(topic, now, latest.msg->stamp(), max_age);
  };
  check(robot_, "actuation/robot_state", params_.robot_state_max_age, true);
  check(nid_, "actuation/nid_state", params_.nid_state_max_age, true);
  check(estimate_, "estimation/needle", params_.estimate_max_age, true);
  check(wrench_, "sensing/wrench", params_.wrench_max_age, needs_wrench);
  if (needs_target && invalid.empty() && !target_.invalid.empty()) invalid = target_.invalid;
  if (!target_.msg) {
    target_lost = "no imaging/target yet";
  } else if (!target_.msg->valid()) {
    target_lost = "target lost by the tracker";
  } else {
    target_lost = age_problem("imaging/target", now, target_.msg->stamp(), params_.target_max_age);
  }
  if (invalid.empty() && missing.empty()) {
    if (!estimate_.msg->valid()) missing = "estimation/needle not valid: " + estimate_.msg->reason();
    else if (needs_wrench && !wrench_.msg->valid()) missing = "sensing/wrench not valid: " + wrench_.msg->reason();
  }
  if (invalid.empty() && robot_.msg) {
    using M = nsteer::actuation::RobotMode;
    const M mode = robot_.msg->mode();
    if (mode == M::ROBOT_PROTECTIVE_STOP || mode == M::ROBOT_EMERGENCY_STOP || mode == M::ROBOT_FAULT) {
      invalid = "actuation/robot_state: arm stopped or faulted: " + robot_.msg->reason();
    }
  }
}

std::string SteeringControllerNode::check_limits(const control::Measurements& meas) const {
  const double f_lat = meas.has_force ? meas.f_nid_lat.norm()
                                      : std::hypot(model_.view().f_nid_base.x(), model_.view().f_nid_base.y());
  std::ostringstream s;
  if (f_lat > params_.max_lateral_force) {
    s << "lateral force " << f_lat << " N above max_lateral_force_n (" << params_.max_lateral_force << " N)";
  } else if (model_.view().depth > params_.max_depth) {
    s << "insertion depth " << model_.view().depth * 1e3 << " mm past max_depth_m (" << params_.max_depth * 1e3 << " mm)";
  }
  return s.str();
}

bool SteeringControllerNode::sync_model() {
  if (!robot_.msg || !nid_.msg || !robot_.invalid.empty() || !nid_.invalid.empty()) return false;
  control::ModelInputs in;
  in.X_0_nid = msgs::to_eigen(robot_.msg->X_0_tcp());
  in.length_outside = nid_.msg->needle_length_outside();
  in.roll = nid_.msg->roll();
  if (estimate_.msg && estimate_.msg->valid() && estimate_.invalid.empty()) {
    // As the estimator maps it (estimation::tissue_shift_0): within the surface plane only. The
    // whole R_0_nid·[x; 0] moved the surface along its normal once the NID was tilted, and
    // method ③ then held the NID tip on a false insertion point (issue 9, the soak).
    const Eigen::Vector2d offset(estimate_.msg->tissue_offset()[0], estimate_.msg->tissue_offset()[1]);
    (void)model_.set_tissue_translation(
        estimation::tissue_shift_0(in.X_0_nid.rotation(), offset, params_.tissue.surface_normal_0));
  }
  model_synced_ = model_.step(in);
  return model_synced_;
}

void SteeringControllerNode::tick() {
  const runtime::Nanos now = ctx_.now();
  const auto t0 = std::chrono::steady_clock::now();
  std::string invalid, missing, target_lost;
  check_inputs(now, invalid, missing, target_lost);
  const bool synced = sync_model();
  if (invalid.empty() && missing.empty() && !synced && machine_.phase() != ControllerPhase::idle) {
    invalid = "needle model refused the measured NID pose / needle length";
  }

  control::Measurements meas;
  const bool target_ok = target_lost.empty() && target_.invalid.empty();
  if (target_ok) {
    // The model steers its tip axis to the target; where the EM tip says the true tip is off
    // the model's, aim the model at the target shifted back by that offset.
    meas.p_0_target = target_now(now) - (params_.tip_correction ? tip_offset_0_ : Eigen::Vector3d::Zero());
  } else {
    meas.p_0_target = model_.view().X_0_tip * Eigen::Vector3d(0.0, 0.0, 1.0);  // unused: no targeting then
  }
  // The carriage at the retracted end of its stroke: RETRACT goes on with the arm (controller.hpp).
  meas.nid_stroke_end = nid_.msg && nid_.invalid.empty() && nid_.msg->insertion() <= params_.nid_stroke_end;
  if (params_.use_measured_force && wrench_.msg && wrench_.msg->valid()) {
    meas.has_force = true;
    meas.f_nid_lat = params_.wrench_sign * Eigen::Vector2d(wrench_.msg->force().x(), wrench_.msg->force().y());
  }

  control::PhaseObservation obs;
  obs.invalid = invalid;
  obs.missing = missing;
  const std::string limit = model_synced_ ? check_limits(meas) : std::string();
  obs.limit = limit;
  obs.target_valid = target_ok;
  obs.target_lost = target_lost;
  const control::TargetInTip t = control::target_in_tip(model_.view().X_0_tip, meas.p_0_target);
  obs.target_reached = obs.target_valid && t.p_tip_target.z() <= 0.0;
  obs.aligned = std::abs(t.sigma) <= params_.align_tolerance && t.theta <= params_.align_theta_tolerance;
  obs.needle_out = model_.view().depth <= -params_.retract_clearance;
  machine_.update(obs, runtime::to_seconds(now));

  control::Vector8d v = control::Vector8d::Zero();
  bool cycled = false;
  if (machine_.moving()) {
    const double dt = 1.0 / params_.rate;
    controller_.cycle(model_, meas, machine_.goal(), v_prev_, dt, cycle_);
    cycled = true;
    if (cycle_.ok) {
      v = cycle_.v;
    } else {
      machine_.command(control::Command::stop, "controller");
      ctx_.event(runtime::Severity::error, "task Jacobian failed: stopping");
    }
  }
  v_prev_ = v;

  report_phase();
  // Computation time (diagnostic only; the control itself reads time from ctx_.now()).
  const double cycle_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  publish(now, v, cycled && cycle_.ok, cycled && cycle_.ok && target_ok, cycle_time);
}

void SteeringControllerNode::on_tip_pose(const nsteer::sensing::TipPose& m) {
  if (!m.valid() || !msgs::is_finite(m.p_0_tip())) return;
  const ControllerPhase ph = machine_.phase();
  const Eigen::Isometry3d& X_0_tip = model_.view().X_0_tip;
  const Eigen::Vector3d p_0_em = msgs::to_eigen(m.p_0_tip());
  // Only while the needle is in the tissue and steered: outside, there is nothing to correct.
  if (model_.view().depth <= 0.0 || ph == ControllerPhase::idle || ph == ControllerPhase::fault) {
    tip_offset_0_.setZero();
    tip_offset_stamp_ = -1;
    if (model_.view().depth <= 0.0 && model_synced_ && params_.tip_correction_air_bias) {
      learn_air_bias(p_0_em, X_0_tip.translation());
    } else {
      have_air_tip_ = false;
    }
    return;
  }
  have_air_tip_ = false;
  if (!in_tissue_reported_) {
    in_tissue_reported_ = true;
    std::ostringstream s;
    s.precision(3);
    if (em_bias_n_ > 0) {
      s << "tip correction: EM − model tip offset learnt in air, " << em_bias_0_.norm() * 1e3 << " mm from "
        << em_bias_n_ << " samples, removed in tissue";
    } else {
      s << "tip correction: no EM sample in air (needle not still before entering the tissue); EM used as is";
    }
    ctx_.event(runtime::Severity::info, s.str());
  }
  const Eigen::Vector3d z = X_0_tip.linear().col(2);
  Eigen::Vector3d d = p_0_em - em_bias_0_ - X_0_tip.translation();
  d -= d.dot(z) * z;  // across the axis only: along it, the EM stamp lag would dominate
  if (!d.allFinite() || d.norm() > params_.tip_correction_max) {
    if (tip_rejected_++ % 100 == 0) {
      ctx_.event(runtime::Severity::warn, "tip correction: EM tip " + std::to_string(d.norm() * 1e3) +
                                              " mm from the model's, above tip_correction.max_m; ignored");
    }
    return;
  }
  const runtime::Nanos stamp = m.stamp();
  if (tip_offset_stamp_ < 0) {
    tip_offset_0_ = d;
  } else if (stamp > tip_offset_stamp_) {
    const double a = std::min(1.0, runtime::to_seconds(stamp - tip_offset_stamp_) / params_.tip_correction_time_constant);
    tip_offset_0_ += a * (d - tip_offset_0_);
  }
  tip_offset_stamp_ = std::max(tip_offset_stamp_, stamp);
}

void SteeringControllerNode::learn_air_bias(const Eigen::Vector3d& p_0_em, const Eigen::Vector3d& p_0_model) {
  // Still = the model tip moved < 50 µm since the previous EM sample (< 1 mm/s at 20 Hz): then
  // the EM stamp lag cannot show up as an offset.
  const bool still = have_air_tip_ && (p_0_model - last_air_tip_0_).norm() < 5e-5;
  last_air_tip_0_ = p_0_model;
  have_air_tip_ = true;
  in_tissue_reported_ = false;
  const Eigen::Vector3d diff = p_0_em - p_0_model;
  if (!still || !diff.allFinite() || diff.norm() > params_.tip_correction_max) return;
  em_bias_n_ = std::min(em_bias_n_ + 1, params_.tip_correction_air_samples);
  em_bias_0_ += (diff - em_bias_0_) / static_cast<double>(em_bias_n_);
}

Eigen::Vector3d SteeringControllerNode::target_now(runtime::Nanos now) {
  const Eigen::Vector3d p_0_measured = msgs::to_eigen(target_.msg->p_0_target());
  if (!params_.delay_compensation) return p_0_measured;
  const estimation::TargetPrediction pr = predictor_.predict(runtime::to_seconds(now));
  if (pr.compensated != compensating_) {
    compensating_ = pr.compensated;
    std::ostringstream s;
    s.precision(3);
    if (pr.compensated) {
      s << "delay compensation active (" << pr.reason << "): period " << pr.period << " s, residual "
        << pr.residual_rms * 1e3 << " mm, horizon " << pr.horizon << " s";
    } else {
      s << "delay compensation inactive: " << pr.reason << " (horizon " << pr.horizon << " s)";
    }
    ctx_.event(runtime::Severity::info, s.str());
  }
  return pr.compensated ? pr.p_0_target : p_0_measured;
}

void SteeringControllerNode::publish(runtime::Nanos now, const control::Vector8d& v, bool with_cycle, bool has_target,
                                     double cycle_time) {
  const runtime::Nanos validity = runtime::from_seconds(params_.command_validity);
  const Eigen::Matrix3d R_0_nid = model_.view().X_0_nid.rotation();

  nsteer::control::RobotTwist twist;
  twist.stamp(now);
  twist.v_0_nid(msgs::to_msg(Eigen::Vector3d(R_0_nid * v.segment<3>(control::kVx))));
  twist.w_0_nid(msgs::to_msg(Eigen::Vector3d(R_0_nid * v.segment<3>(control::kWx))));
  twist.valid_for_ns(validity);
  twist_out_.write(std::move(twist));

  nsteer::control::NidCommand nid;
  nid.stamp(now);
  nid.insertion_velocity(v(control::kInsert));
  nid.roll_velocity(v(control::kRoll));
  nid.valid_for_ns(validity);
  nid_out_.write(std::move(nid));

  nsteer::control::ControllerStatus s;
  s.stamp(now);
  s.phase(to_msg(machine_.phase()));
  s.reason(machine_.reason());
  // Target fields only when this cycle steered toward a tracked target (has_target). Without
  // one: "no value", never a non-finite number — lateral_distance = kNoTarget (a distance is
  // never negative), z_t = θ = σ = 0 (README "control/status without a target").
  const control::TargetInTip& t = cycle_.target;
  const bool target_finite = has_target && std::isfinite(t.p_tip_target.z()) && std::isfinite(t.theta) &&
                             std::isfinite(t.sigma) && std::isfinite(t.lateral_distance);
  s.z_t(target_finite ? t.p_tip_target.z() : 0.0);
  s.theta(target_finite ? t.theta : 0.0);
  s.sigma(target_finite ? t.sigma : 0.0);
  s.lateral_distance(target_finite ? t.lateral_distance : kNoTarget);
  s.f_lat(with_cycle ? cycle_.f_lat : std::hypot(model_.view().f_nid_base.x(), model_.view().f_nid_base.y()));
  s.depth(model_.view().depth);
  if (with_cycle) {
    int row = 0;
    for (int i = 0; i < cycle_.task_count; ++i) {
      const control::Task* task = cycle_.tasks[static_cast<std::size_t>(i)];
      for (int r = 0; r < task->rows(); ++r, ++row) {
        s.task_names().push_back(task->rows() == 1 ? task->name() : task->name() + "[" + std::to_string(r) + "]");
        s.task_values().push_back(cycle_.e(row));
      }
    }
  }
  s.command().assign(v.data(), v.data() + control::kInputs);
  s.cycle_time(cycle_time);
  status_out_.write(std::move(s));
}

void SteeringControllerNode::on_shutdown() {
  machine_.command(control::Command::stop, "shutdown");
  v_prev_.setZero();
  publish(ctx_.now(), control::Vector8d::Zero(), false, false, 0.0);
}

NSTEER_REGISTER_COMPONENT(SteeringControllerNode, "steering_controller", {},
                          "hybrid task controller (paper II-B): robot twist and NID commands at 125 Hz");

}  // namespace nsteer::steering_controller
