// Tissue-motion estimator (DESIGN.md §7; paper §II-D eqs. 16–18): a UKF on the lateral tissue
// translation x ∈ R² (m, in the x–y plane of the current NID tip frame), random walk
// x(k+1) = x(k) + w, measuring
//   y = [f (3, N, base frame), m (3, N·m, base frame), p_tip (3, m, F0), z_tip (3, unit, F0)] ∈ R¹²
// with h(x) = the needle model solved with the tissue translated by tissue_shift_0(R_0_nid, x, n)
// = R_0_nid·[x; 0] without its component along the surface normal n (2n+1 = 5 solves per
// update): the tissue slides within its surface plane, so a tilted NID never moves the model's
// surface (and the depth, and method ③'s insertion point) along n. The tip-direction innovation is the angle-axis vector from the predicted to
// the measured direction. Between updates the model follows the NID pose, the needle length
// outside the NID and the roll; after each update the model is solved at the new estimate and its
// rest path grows from there (so one update = 6 solves).
//
// Force convention: f, m as the model's ModelOutputs::force_base / torque_base (what the base
// applies to the needle, base frame); a sensor that reports what the needle applies to it is
// negated by the caller.
#pragma once

#include <string_view>

#include <Eigen/Geometry>

#include <nsteer/estimation/ukf.hpp>
#include <nsteer/needle/model.hpp>

namespace nsteer::estimation {

struct TissueEstimatorOptions {
  double sigma_force = 1.95e-3;                   // N, per axis (ATI Nano43 resolution)
  double sigma_torque = 25e-6;                    // N·m, per axis (Nano43: 25 mN·mm)
  double sigma_position = 0.7e-3;                 // m, per axis (EM tracker RMS)
  double sigma_direction = 3.490658503988659e-3;  // rad (0.2°)
  double process_noise = 2e-3;                    // m/√s: random-walk intensity, Q = q²·dt·I
  double initial_sigma = 5e-3;                    // m, prior standard deviation of each offset axis
  UkfOptions ukf;
  void validate() const;  // throws std::invalid_argument naming the option and value
};

struct NeedleMeasurement {
  Eigen::Vector3d force_base = Eigen::Vector3d::Zero();   // N, base frame
  Eigen::Vector3d torque_base = Eigen::Vector3d::Zero();  // N·m, base frame
  Eigen::Vector3d p_0_tip = Eigen::Vector3d::Zero();      // m, F0
  Eigen::Vector3d z_0_tip = Eigen::Vector3d::UnitZ();     // unit, F0
};

struct UpdateStatus {
  bool accepted = false;
  std::string_view reason;  // static text, empty when accepted
};

// The tissue translation (F0) for a lateral offset x in the x–y plane of the NID tip frame
// R_0_nid: R_0_nid·[x; 0] minus its component along the unit surface normal n_0. With the NID
// axis along n_0 this is R_0_nid·[x; 0] itself. The estimator and the steering controller both
// map estimation/needle's tissue_offset to their models with it.
Eigen::Vector3d tissue_shift_0(const Eigen::Matrix3d& R_0_nid, const Eigen::Vector2d& x, const Eigen::Vector3d& n_0);

class TissueEstimator {
 public:
  using Filter = Ukf<2, 12>;
  using Measurement = Filter::Meas;

  // The model carries the needle, the tissue, the segment length and its current rest path.
  TissueEstimator(needle::Model model, const TissueEstimatorOptions& options = {});

  // The NID pose (base of the needle, F0), needle length outside and roll; applied at the next
  // update or advance(). False (nothing changed) for non-finite or out-of-range values.
  [[nodiscard]] bool set_inputs(const Eigen::Isometry3d& X_0_nid, double length_outside, double roll);

  // Prediction over dt (s) then the UKF update with y. On rejection the estimate is unchanged.
  // Never throws.
  UpdateStatus update(const NeedleMeasurement& y, double dt);
  // Moves the model to the current inputs at the current estimate (solve + grow the rest path)
  // without a measurement, e.g. while a sensor is stale. False when the solve failed.
  bool advance();

  Eigen::Vector2d offset() const { return filter_.x(); }
  Eigen::Matrix2d covariance() const { return filter_.P(); }
  // Tissue translation in F0 implied by the estimate (tissue_shift_0 in the filter's NID frame).
  Eigen::Vector3d tissue_translation() const;
  const needle::Model& model() const { return model_; }
  const Filter& filter() const { return filter_; }
  // residual(y, ŷ) of the last accepted update: f, m, p (subtracted), direction (angle-axis).
  const Measurement& innovation() const { return filter_.innovation(); }
  long updates() const { return updates_; }
  long rejected() const { return rejected_; }
  const TissueEstimatorOptions& options() const { return options_; }

  static Measurement pack(const NeedleMeasurement& m);
  static Measurement predict_measurement(const needle::ModelOutputs& out);

 private:
  UpdateStatus reject(std::string_view reason);
  bool apply_inputs();

  needle::Model model_;
  TissueEstimatorOptions options_;
  Filter filter_;
  Filter::MeasCov R_;
  Eigen::Isometry3d X_0_nid_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_0_nid_filter_ = Eigen::Matrix3d::Identity();  // frame the filter state is in
  double length_outside_ = 0.0;
  double roll_ = 0.0;
  long updates_ = 0;
  long rejected_ = 0;
};

}  // namespace nsteer::estimation
