#include <nsteer/estimation/tissue_estimator.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

#include <nsteer/geometry/frames.hpp>

namespace nsteer::estimation {
namespace {

void require_positive(const char* name, double v) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw std::invalid_argument(std::string("tissue_estimator.") + name + " = " + std::to_string(v) +
                                ": must be a finite number > 0");
  }
}

using Meas = TissueEstimator::Measurement;

// y − ŷ: subtraction for force, torque and position; angle-axis from ŷ's direction to y's.
struct Residual {
  Meas operator()(const Meas& a, const Meas& b) const {
    Meas r;
    r.head<9>() = a.head<9>() - b.head<9>();
    r.tail<3>() = geometry::angle_axis_between(b.tail<3>(), a.tail<3>());
    return r;
  }
};

// Weighted mean; the direction part renormalised onto the unit sphere.
struct Mean {
  Meas operator()(const TissueEstimator::Filter::SigmaMeas& Y,
                  const TissueEstimator::Filter::Weights& w) const {
    Meas m = Y * w;
    const double n = m.tail<3>().norm();
    if (n > 1e-12) m.tail<3>() /= n;
    return m;
  }
};

}  // namespace

Eigen::Vector3d tissue_shift_0(const Eigen::Matrix3d& R_0_nid, const Eigen::Vector2d& x, const Eigen::Vector3d& n_0) {
  const Eigen::Vector3d shift = R_0_nid * Eigen::Vector3d(x.x(), x.y(), 0.0);
  return shift - shift.dot(n_0) * n_0;
}

void TissueEstimatorOptions::validate() const {
  require_positive("sigma_force", sigma_force);
  require_positive("sigma_torque", sigma_torque);
  require_positive("sigma_position", sigma_position);
  require_positive("sigma_direction", sigma_direction);
  require_positive("process_noise", process_noise);
  require_positive("initial_sigma", initial_sigma);
  ukf.validate(2);
}

TissueEstimator::TissueEstimator(needle::Model model, const TissueEstimatorOptions& options)
    : model_(std::move(model)),
      options_(options),
      filter_(Eigen::Vector2d::Zero(),
              Eigen::Matrix2d::Identity() * options.initial_sigma * options.initial_sigma, options.ukf) {
  options_.validate();
  Filter::Meas variances;
  variances << Eigen::Vector3d::Constant(options_.sigma_force * options_.sigma_force),
      Eigen::Vector3d::Constant(options_.sigma_torque * options_.sigma_torque),
      Eigen::Vector3d::Constant(options_.sigma_position * options_.sigma_position),
      Eigen::Vector3d::Constant(options_.sigma_direction * options_.sigma_direction);
  R_ = variances.asDiagonal();
  X_0_nid_ = model_.base_pose();
  R_0_nid_filter_ = X_0_nid_.linear();
  length_outside_ = model_.length_outside();
  roll_ = model_.roll();
}

bool TissueEstimator::set_inputs(const Eigen::Isometry3d& X_0_nid, double length_outside, double roll) {
  if (!geometry::is_finite_pose(X_0_nid) || !std::isfinite(roll)) return false;
  const double bevel = model_.needle().bevel_length();
  if (!std::isfinite(length_outside) || length_outside < bevel + 1e-4 ||
      length_outside > model_.needle().length) {
    return false;
  }
  X_0_nid_ = X_0_nid;
  length_outside_ = length_outside;
  roll_ = roll;
  return true;
}

bool TissueEstimator::apply_inputs() {
  // Validated in set_inputs, so these cannot fail.
  return model_.set_base_pose(X_0_nid_) && model_.set_length_outside(length_outside_) &&
         model_.set_roll(roll_);
}

Eigen::Vector3d TissueEstimator::tissue_translation() const {
  return tissue_shift_0(R_0_nid_filter_, filter_.x(), model_.tissue().surface_normal_0);
}

Meas TissueEstimator::pack(const NeedleMeasurement& m) {
  Meas y;
  y << m.force_base, m.torque_base, m.p_0_tip, m.z_0_tip;
  return y;
}

Meas TissueEstimator::predict_measurement(const needle::ModelOutputs& out) {
  Meas y;
  y << out.force_base, out.torque_base, out.X_0_tip.translation(), out.X_0_tip.linear().col(2);
  return y;
}

UpdateStatus TissueEstimator::reject(std::string_view reason) {
  ++rejected_;
  return {false, reason};
}

UpdateStatus TissueEstimator::update(const NeedleMeasurement& m, double dt) {
  if (!(std::isfinite(dt) && dt >= 0.0 && dt < 10.0))
    return reject("time step not finite or out of [0, 10) s");
  const Meas y = pack(m);
  if (!y.allFinite()) return reject("measurement not finite");
  if (std::abs(m.z_0_tip.norm() - 1.0) > 1e-3) return reject("tip direction is not a unit vector");
  if (!apply_inputs()) return reject("needle inputs out of range");

  // Prediction: random walk, re-expressed in the current NID frame if the NID turned.
  const Eigen::Matrix3d R_now = X_0_nid_.linear();
  const Eigen::Matrix3d R_change = R_now.transpose() * R_0_nid_filter_;
  const Eigen::Matrix2d Q =
      Eigen::Matrix2d::Identity() * options_.process_noise * options_.process_noise * dt;
  const Filter saved = filter_;
  if (!R_change.isIdentity(1e-12)) {
    filter_.predict(
        [&](const Eigen::Vector2d& x) {
          return Eigen::Vector2d((R_change * Eigen::Vector3d(x.x(), x.y(), 0.0)).head<2>());
        },
        Q);
  } else {
    filter_.predict_random_walk(Q);
  }
  const Eigen::Matrix3d R_filter_before = R_0_nid_filter_;
  R_0_nid_filter_ = R_now;

  bool model_ok = true;
  const auto h = [&](const Eigen::Vector2d& x, Meas& out) {
    model_ok = model_ok && model_.set_tissue_translation(tissue_shift_0(R_now, x, model_.tissue().surface_normal_0)) &&
               model_.solve();
    out = predict_measurement(model_.outputs());
  };
  if (!filter_.update(y, R_, h, Residual{}, Mean{}) || !model_ok) {
    filter_ = saved;
    R_0_nid_filter_ = R_filter_before;
    return reject(model_ok ? "filter update not finite" : "model solve failed");
  }
  ++updates_;
  advance();
  return {true, {}};
}

bool TissueEstimator::advance() {
  if (!apply_inputs()) return false;
  if (!model_.set_tissue_translation(tissue_translation())) return false;
  return model_.step();
}

}  // namespace nsteer::estimation
