// The hybrid task controller of the paper's §II-B (DESIGN.md §8): one cycle is
//
//   tasks for the goal → e, J by finite differences (jacobian.hpp) → ė_d →
//   v = J⁺ ė_d (damped, rank-aware; pseudo_inverse.hpp) → limiter (limiter.hpp).
//
// Task set per goal (method task: none for ①, RemoteCentreTask for ②, NidAtInsertionTask for ③):
//   insert:  e1 (v_tip while z_t > 0, else 0), e2 (while depth < e2_max_depth and z_t ≥ e2_min_z_t),
//            e3, e4, e5, method
//   align:   e1 (0), e2 (same condition), e3, e4, e5, method
//   hold:    e1 (0), e4, e5, method                 (target reached or lost; compensation on)
//   retract: e1 (−v_retract), e4, e5, method        (back out along the path; compensation on)
//   retract with Measurements::nid_stroke_end: e1, e4, e5, and ② (not ③), v_NID off
//            (the NID carriage is at the retracted end of its stroke: the arm backs the needle out
//            along the NID axis; ③ is dropped because it holds the NID tip on the insertion point,
//            which is exactly what has to give way. Without this, a needle whose base the arm had
//            moved forward during the insertion stayed in the tissue with RETRACT stalled.)
// e5 is dropped when disabled (params or Measurements::compensation); its gain is
// lambda_force_remote_centre with ②, lambda_force otherwise; the pseudo-inverse's damping is
// damping_remote_centre while ② and e5 are both active, pinv.damping otherwise. ė5_d uses the measured
// lateral force when one is given, else the model's. e3 is dropped while the target is within
// sigma_min_distance of the tip axis: σ is undefined on the axis and its Jacobian grows as 1/r.
// e2 is dropped while the target is less than e2_min_z_t ahead: θ = atan2(r, z_t) is singular at
// z_t → 0, where inserting further raises θ for any lateral offset, so e2 would stop e1 short of
// a shallow target.
//
// Weighted least norm: the inputs mix m/s and rad/s, so v = S (J S)⁺ ė_d with S = diag(input_scale),
// i.e. the solution minimises Σ (v_i / s_i)² among those that best fit the tasks. A small s_i
// makes input i expensive (default: the arm's axial translation, so the NID inserts).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <nsteer/control/jacobian.hpp>
#include <nsteer/control/limiter.hpp>
#include <nsteer/control/pseudo_inverse.hpp>
#include <nsteer/control/steering_model.hpp>
#include <nsteer/control/tasks.hpp>

namespace nsteer::control {

enum class Method { free_base = 1, remote_centre = 2, nid_at_insertion = 3 };  // paper Case II ①②③

enum class Goal { align, insert, hold, retract };

struct ControllerParams {
  Method method = Method::free_base;
  double v_tip = 2e-3;            // m/s, e1 insertion speed (DESIGN §10)
  double v_retract = 2e-3;        // m/s, e1 speed when retracting (> 0)
  double lambda_theta = 1.0;      // 1/s, e2 gain
  double lambda_sigma = 2.0;      // 1/s, e3 gain
  double lambda_force = 20.0;     // 1/s, e5 gain with ① and ③ (closed-loop Case III: mean lateral force 12–22 mN at 20/s, 70–180 mN at 2/s)
  // 1/s, e5 gain with ②. ② keeps only the NID axis through the insertion point, so the NID tip
  // may follow the force; with ③ a stiffer e5 pulls the NID tip off the insertion point ③ holds.
  // 30: at 38–40 the ② + e5 stack diverged under 10 mm of lateral tissue motion at damping 1e-5
  // (now damping_remote_centre: none up to 100/s); in Case II ②'s max gets worse than at 30
  // between 50 and 60/s (libs/control/README.md).
  double lambda_force_remote_centre = 30.0;
  double lambda_method = 5.0;     // 1/s, gain of the ② / ③ task (③ follows the moving insertion point)
  double e2_max_depth = 0.02;     // m, e2 dropped past this insertion depth
  double e2_min_z_t = 0.005;      // m, e2 dropped while the target is less than this far ahead
  bool lateral_force_task = true; // e5 on
  double sigma_min_distance = 1e-4;  // m, e3 dropped while the target is closer to the tip axis
  // Characteristic speed of each input (m/s or rad/s), see above.
  std::array<double, kInputs> input_scale = {1e-3, 1e-3, 1e-4, 0.02, 0.02, 0.02, 2e-3, 1.0};
  PseudoInverseOptions pinv{.damping = 1e-5, .rank_tolerance = 1e-6, .absolute_tolerance = 1e-12};  // on J·S
  // Damping while ② and e5 are both active (replaces pinv.damping then). Their rows are nearly
  // dependent (the base's lateral force is relieved by moving the NID sideways, which moves its
  // axis off the insertion point): at 1e-5 the solution grew to 10 rad/s, the velocity box scaled
  // the whole twist, e5's achieved rate collapsed and the force ran away (38/s in gelatin, 26/s in
  // liver, under 10 mm of lateral tissue motion; libs/control/README.md). 2e-4: stable to 100/s
  // in both (5e-5: liver 100/s ran away). Not used without e5: 1e-4 loosened ②'s axis task
  // (0.026 → 0.48 mm in the closed loop).
  double damping_remote_centre = 2e-4;
  FiniteDifferenceSteps fd;
  LimiterParams limits;
  std::array<bool, kInputs> inputs_enabled = {true, true, true, true, true, true, true, true};

  std::string invalid_reason() const;  // empty when valid, else "key = value: why"
};

// What the controller is told every cycle besides the model.
struct Measurements {
  Eigen::Vector3d p_0_target = Eigen::Vector3d::Zero();  // m, F0
  bool has_force = false;
  Eigen::Vector2d f_nid_lat = Eigen::Vector2d::Zero();  // N, measured lateral base force, NID frame
  bool compensation = true;  // e5 may be switched off per cycle (e.g. no force sensor)
  bool nid_stroke_end = false;  // the NID carriage is at the retracted end of its stroke (see above)
};

struct CycleResult {
  bool ok = false;                 // false: J could not be computed; v = 0 after the limiter
  Vector8d v_raw = Vector8d::Zero();  // J⁺ ė_d before the limiter
  Vector8d v = Vector8d::Zero();      // after the limiter
  LimiterResult limiter;
  int rank = 0;
  TargetInTip target;              // from the model's tip pose
  double depth = 0.0;              // m
  double f_lat = 0.0;              // N, |lateral base force| used by e5 (measured or model)
  bool target_ahead = false;       // z_t > 0
  // Active tasks of this cycle (names into task_names, values stacked in e).
  int task_count = 0;
  std::array<const Task*, 8> tasks{};
  TaskVector e;
  TaskVector rate;
  TaskJacobian J;
};

class SteeringController {
 public:
  // Throws std::invalid_argument with params.invalid_reason() when the parameters are bad.
  SteeringController(const ControllerParams& params, const SteeringModel& prototype);

  // One control cycle at the model's current state. v_prev: the last command sent; dt: s since.
  // Never throws; allocates nothing after the first call.
  void cycle(const SteeringModel& model, const Measurements& m, Goal goal, const Vector8d& v_prev, double dt,
             CycleResult& out);

  const ControllerParams& params() const { return params_; }
  FiniteDifferenceJacobian& jacobian() { return jacobian_; }

  // The tasks the controller would stack for a goal at the model's state (for tests / status).
  const std::vector<const Task*>& select_tasks(const ModelView& view, const Measurements& m, Goal goal);

 private:
  ControllerParams params_;
  FiniteDifferenceJacobian jacobian_;
  TipAxialVelocityTask e1_;
  TargetAngleTask e2_;
  BevelAngleTask e3_;
  NidSpinTask e4_;
  LateralForceTask e5_;
  RemoteCentreTask rcm_;
  NidAtInsertionTask nid_at_insertion_;
  std::vector<const Task*> active_;
  TaskJacobian J_scaled_;
};

}  // namespace nsteer::control
