#include <nsteer/control/controller.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace nsteer::control {
namespace {

bool positive(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

std::string ControllerParams::invalid_reason() const {
  std::ostringstream s;
  const struct {
    const char* key;
    double value;
  } gains[] = {{"v_tip", v_tip},
               {"v_retract", v_retract},
               {"lambda_theta", lambda_theta},
               {"lambda_sigma", lambda_sigma},
               {"lambda_force", lambda_force},
               {"lambda_force_remote_centre", lambda_force_remote_centre},
               {"lambda_method", lambda_method}};
  for (const auto& g : gains) {
    if (!positive(g.value)) {
      s << g.key << " = " << g.value << ": must be finite and > 0";
      return s.str();
    }
  }
  if (!(std::isfinite(e2_max_depth) && e2_max_depth >= 0.0)) {
    s << "e2_max_depth = " << e2_max_depth << ": must be finite and >= 0";
    return s.str();
  }
  if (!(std::isfinite(e2_min_z_t) && e2_min_z_t >= 0.0)) {
    s << "e2_min_z_t = " << e2_min_z_t << ": must be finite and >= 0";
    return s.str();
  }
  if (!(std::isfinite(pinv.damping) && pinv.damping >= 0.0)) {
    s << "damping = " << pinv.damping << ": must be finite and >= 0";
    return s.str();
  }
  if (!(std::isfinite(damping_remote_centre) && damping_remote_centre >= 0.0)) {
    s << "damping_remote_centre = " << damping_remote_centre << ": must be finite and >= 0";
    return s.str();
  }
  if (!(std::isfinite(pinv.rank_tolerance) && pinv.rank_tolerance >= 0.0 && pinv.rank_tolerance < 1.0)) {
    s << "rank_tolerance = " << pinv.rank_tolerance << ": must be in [0, 1)";
    return s.str();
  }
  if (!(std::isfinite(sigma_min_distance) && sigma_min_distance >= 0.0)) {
    s << "sigma_min_distance = " << sigma_min_distance << ": must be finite and >= 0";
    return s.str();
  }
  for (std::size_t i = 0; i < input_scale.size(); ++i) {
    if (!positive(input_scale[i])) {
      s << "input_scale[" << i << "] (" << kInputNames[i] << ") = " << input_scale[i] << ": must be finite and > 0";
      return s.str();
    }
  }
  if (const std::string r = fd.invalid_reason(); !r.empty()) return "fd_step_" + r;
  if (const std::string r = limits.invalid_reason(); !r.empty()) return r;
  if (v_tip > limits.max_insertion_velocity && v_tip > limits.max_linear_velocity) {
    s << "v_tip = " << v_tip << ": above both max_insertion_velocity and max_linear_velocity";
    return s.str();
  }
  return {};
}

SteeringController::SteeringController(const ControllerParams& params, const SteeringModel& prototype)
    : params_(params),
      jacobian_(prototype, params.fd),
      e2_(params.lambda_theta),
      e3_(params.lambda_sigma),
      e5_(params.method == Method::remote_centre ? params.lambda_force_remote_centre : params.lambda_force),
      rcm_(params.lambda_method),
      nid_at_insertion_(params.lambda_method) {
  if (const std::string r = params.invalid_reason(); !r.empty()) throw std::invalid_argument(r);
  active_.reserve(8);
}

const std::vector<const Task*>& SteeringController::select_tasks(const ModelView& view, const Measurements& m,
                                                                 Goal goal) {
  active_.clear();
  active_.push_back(&e1_);
  if (goal == Goal::insert || goal == Goal::align) {
    const TargetInTip t = target_in_tip(view.X_0_tip, m.p_0_target);
    if (view.depth < params_.e2_max_depth && t.p_tip_target.z() >= params_.e2_min_z_t) active_.push_back(&e2_);
    if (t.lateral_distance >= params_.sigma_min_distance) {
      active_.push_back(&e3_);
    }
  }
  active_.push_back(&e4_);
  if (params_.lateral_force_task && m.compensation) active_.push_back(&e5_);
  if (params_.method == Method::remote_centre) active_.push_back(&rcm_);
  const bool arm_retract = goal == Goal::retract && m.nid_stroke_end;  // the arm backs out: NID tip off the surface
  if (params_.method == Method::nid_at_insertion && !arm_retract) active_.push_back(&nid_at_insertion_);
  return active_;
}

void SteeringController::cycle(const SteeringModel& model, const Measurements& m, Goal goal, const Vector8d& v_prev,
                               double dt, CycleResult& out) {
  const ModelView& view = model.view();
  out.target = target_in_tip(view.X_0_tip, m.p_0_target);
  out.depth = view.depth;
  out.target_ahead = out.target.p_tip_target.z() > 0.0;

  switch (goal) {
    case Goal::insert: e1_.set_speed(out.target_ahead ? params_.v_tip : 0.0); break;
    case Goal::retract: e1_.set_speed(-params_.v_retract); break;
    default: e1_.set_speed(0.0); break;
  }
  const std::vector<const Task*>& tasks = select_tasks(view, m, goal);
  out.task_count = static_cast<int>(tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) out.tasks[i] = tasks[i];

  std::array<bool, kInputs> enabled = params_.inputs_enabled;
  if (goal == Goal::retract && m.nid_stroke_end) enabled[kInsert] = false;  // the carriage cannot retract further
  out.ok = m.p_0_target.allFinite() && (!m.has_force || m.f_nid_lat.allFinite()) &&
           jacobian_.compute(model, tasks, m.p_0_target, enabled, out.e, out.J);
  out.f_lat = std::hypot(view.f_nid_base.x(), view.f_nid_base.y());
  if (!out.ok) {
    out.v_raw.setZero();
    out.rank = 0;
    out.limiter = limit(Vector8d::Zero(), v_prev, dt, params_.limits);  // decelerate within limits
    out.v = out.limiter.v;
    return;
  }

  // Desired rates from the current values; e5 from the measured force when there is one.
  out.rate.resize(out.e.rows());
  int row = 0;
  for (const Task* t : tasks) {
    if (t == &e5_ && m.has_force) {
      out.e(row) = m.f_nid_lat.x();
      out.e(row + 1) = m.f_nid_lat.y();
      out.f_lat = m.f_nid_lat.norm();
    }
    t->desired_rate(out.e.data() + row, out.rate.data() + row);
    row += t->rows();
  }

  const Eigen::Map<const Vector8d> scale(params_.input_scale.data());
  J_scaled_ = out.J * scale.asDiagonal();
  // ② with e5: its own damping (controller.hpp, damping_remote_centre).
  PseudoInverseOptions pinv = params_.pinv;
  if (params_.method == Method::remote_centre && std::find(tasks.begin(), tasks.end(), &e5_) != tasks.end()) {
    pinv.damping = params_.damping_remote_centre;
  }
  const PseudoInverseResult sol = damped_pseudo_inverse_solve(J_scaled_, out.rate, pinv);
  out.v_raw = scale.cwiseProduct(sol.v);
  out.rank = sol.rank;
  out.limiter = limit(out.v_raw, v_prev, dt, params_.limits);
  out.v = out.limiter.v;
}

}  // namespace nsteer::control
