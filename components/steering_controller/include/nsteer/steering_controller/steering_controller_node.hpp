// steering_controller: the hybrid task controller of the paper's §II-B (libs/control) at 125 Hz.
//
// Topics
//   reads  imaging/target        nsteer::imaging::Target            ~9 Hz   QoS state    p_0_target (m, F0)
//          estimation/needle     nsteer::estimation::NeedleEstimate 20 Hz   QoS state    tissue_offset (m, NID frame x, y)
//          actuation/robot_state nsteer::actuation::RobotState      125 Hz  QoS state    X_0_tcp = NID tip frame in F0
//          actuation/nid_state   nsteer::actuation::NidState        125 Hz  QoS state    needle_length_outside (m), roll (rad)
//          sensing/wrench        nsteer::sensing::Wrench            500 Hz  QoS sensor   force (N, needle base frame)
//          system/command        nsteer::system::Command            on demand QoS operator_command START / STOP / RETRACT / RESET
//   writes control/robot_twist   nsteer::control::RobotTwist        125 Hz  QoS command  v_0_nid (m/s), w_0_nid (rad/s), F0
//          control/nid_command   nsteer::control::NidCommand        125 Hz  QoS command  insertion (m/s), roll (rad/s)
//          control/status        nsteer::control::ControllerStatus  125 Hz  QoS state
//
// Each cycle the node's own needle model (libs/needle) follows the measured NID pose, needle length
// and roll, with the tissue translation of the latest estimate, so its rest path grows as the real
// one does; the controller probes copies of it for the task Jacobians. Nothing moves before START;
// faults follow the safe-state ladder HOLD → STOP → RETRACT (control::PhaseMachine; the mapping of
// each fault to its state is the README's table): a lost or stale target holds, then retracts
// after tracking_lost_timeout_s; a stale input stops; a limit (lateral force, depth) stops, then
// retracts; a non-finite input latches FAULT. Every transition is an event with its reason.
// Parameters: Params::load (README.md).
//
// Ultrasound delay compensation: every valid imaging/target (stamped at acquisition, 350–450 ms
// late) feeds a periodic motion model (estimation::TargetPredictor); with delay_compensation on,
// each cycle steers to the target predicted to the executor's now when the model is trusted,
// else to the latest measurement. The model is kept across target losses (same tissue); an info
// event reports when compensation becomes active or inactive.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nsteer/control/controller.hpp>
#include <nsteer/control/needle_model.hpp>
#include <nsteer/control/phase_machine.hpp>
#include <nsteer/estimation/target_predictor.hpp>
#include <nsteer/runtime/node.hpp>
#include <nsteer/runtime/params.hpp>

#include "actuation.h"
#include "control.h"
#include "estimation.h"
#include "imaging.h"
#include "sensing.h"
#include "system.h"

namespace nsteer::steering_controller {

// control/status.lateral_distance in a cycle without a tracked target ("no value": a distance is
// never negative; z_t, theta and sigma are then 0). Never NaN: nothing non-finite is published.
constexpr double kNoTarget = -1.0;

class SteeringControllerNode : public runtime::Node {
 public:
  struct Params {
    double rate = 125.0;               // Hz
    double command_validity = 0.024;   // s, valid_for_ns of each command (3 periods at 125 Hz)
    double target_max_age = 1.0;       // s (US latency is 350–450 ms)
    double estimate_max_age = 0.5;     // s
    double robot_state_max_age = 0.05; // s
    double nid_state_max_age = 0.05;   // s
    double wrench_max_age = 0.05;      // s
    double align_timeout = 5.0;        // s in ALIGN before inserting anyway (0: no ALIGN)
    double tracking_lost_timeout = 1.0;  // s in HOLD (target lost or stale) before RETRACT
    double stop_dwell = 0.5;           // s in STOP after a limit before RETRACT
    double max_lateral_force = 1.0;    // N, |f_lat| above it: STOP then RETRACT
    double max_depth = 0.1;            // m, insertion depth beyond it: STOP then RETRACT
    double retract_clearance = 5e-4;   // m, RETRACT ends once the model's tip is this far out of the tissue
    double nid_stroke_end = 1e-4;      // m, NID insertion at or below which RETRACT backs out with the arm
    double align_tolerance = 0.1;      // rad, |σ| that ends ALIGN
    double align_theta_tolerance = 0.02;  // rad, and θ (tip axis to target) that ends ALIGN
    bool use_measured_force = true;    // e5 rate from sensing/wrench (else from the model)
    double wrench_sign = -1.0;         // +1: sensing/wrench is the force on the needle; -1: on the sensor (as needle_estimator)
    bool delay_compensation = true;    // steer to imaging/target predicted to the present (libs/estimation)
    // EM tip correction: the model's tip is corrected across the tip axis by the low-passed
    // difference between the EM-measured tip (sensing/tip_pose) and the model's tip.
    bool tip_correction = true;
    double tip_correction_time_constant = 0.5;  // s, first-order low-pass of the difference
    double tip_correction_max = 5e-3;           // m, larger differences are rejected (event)
    // While the tip is out of the tissue and still, the model's tip is exact (a straight needle
    // on the measured NID pose): EM − model there is the EM registration residual, learnt as a
    // running mean of up to this many samples and removed from every in-tissue difference.
    bool tip_correction_air_bias = true;
    int tip_correction_air_samples = 200;
    estimation::TargetPredictorParams target_prediction;
    control::ControllerParams control;
    needle::NeedleParams needle = needle::NeedleParams::biopsy_23g();
    needle::TissueParams tissue = needle::TissueParams::gelatin_14_9();
    needle::ModelOptions model;

    static Params load(runtime::ParamReader& r, std::string_view backend = {});
  };

  SteeringControllerNode(runtime::Context& ctx, const Params& params);

  void on_shutdown() override;

  control::ControllerPhase phase() const { return machine_.phase(); }
  const control::NeedleSteeringModel& model() const { return model_; }

 private:
  template <class T>
  struct Latest {
    std::optional<T> msg;
    std::string invalid;  // why the last sample was rejected as malformed (empty: fine)
  };

  void on_command(const nsteer::system::Command& c);
  // An event (and the node state) when the phase or its reason changed since the last report.
  void report_phase();
  void tick();
  // First problem among the inputs required in the current phase (empty strings: none); the
  // target is not among them: a stale one counts as lost (target_lost says why).
  void check_inputs(runtime::Nanos now, std::string& invalid, std::string& missing, std::string& target_lost) const;
  // A safety limit exceeded this cycle (lateral force, depth), else empty.
  std::string check_limits(const control::Measurements& meas) const;
  bool sync_model();
  void publish(runtime::Nanos now, const control::Vector8d& v, bool with_cycle, bool has_target, double cycle_time);
  // p_0_target to steer to this cycle (the measurement or its prediction to now).
  Eigen::Vector3d target_now(runtime::Nanos now);

  runtime::Context& ctx_;
  Params params_;
  control::NeedleSteeringModel model_;
  control::SteeringController controller_;
  control::PhaseMachine machine_;
  control::CycleResult cycle_;
  control::Vector8d v_prev_ = control::Vector8d::Zero();
  bool model_synced_ = false;
  std::string last_reason_;
  control::ControllerPhase last_phase_ = control::ControllerPhase::idle;  // as last reported

  Latest<nsteer::imaging::Target> target_;
  estimation::TargetPredictor predictor_;
  bool compensating_ = false;  // the last cycle used a prediction
  void on_tip_pose(const nsteer::sensing::TipPose& m);
  Eigen::Vector3d tip_offset_0_ = Eigen::Vector3d::Zero();  // m, F0: EM tip − model tip, across the tip axis
  runtime::Nanos tip_offset_stamp_ = -1;
  long tip_rejected_ = 0;
  void learn_air_bias(const Eigen::Vector3d& p_0_em, const Eigen::Vector3d& p_0_model);
  Eigen::Vector3d em_bias_0_ = Eigen::Vector3d::Zero();  // m, F0: EM − model tip learnt in air
  int em_bias_n_ = 0;                                    // samples in em_bias_0_ (≤ air_samples)
  Eigen::Vector3d last_air_tip_0_ = Eigen::Vector3d::Zero();
  bool have_air_tip_ = false;  // last_air_tip_0_ holds the model tip at the previous air sample
  bool in_tissue_reported_ = false;
  Latest<nsteer::estimation::NeedleEstimate> estimate_;
  Latest<nsteer::actuation::RobotState> robot_;
  Latest<nsteer::actuation::NidState> nid_;
  Latest<nsteer::sensing::Wrench> wrench_;

  runtime::Writer<nsteer::control::RobotTwist> twist_out_;
  runtime::Writer<nsteer::control::NidCommand> nid_out_;
  runtime::Writer<nsteer::control::ControllerStatus> status_out_;
};

// IDL Phase of a control::Phase.
nsteer::control::Phase to_msg(control::ControllerPhase phase);

}  // namespace nsteer::steering_controller
