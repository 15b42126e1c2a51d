#include <nsteer/estimation/target_predictor.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace nsteer::estimation {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Grid points per 1/span of frequency: a residual minimum is ~1/span wide.
constexpr double kGridOversampling = 4.0;
// T/k replaces T when its residual is within this factor (both fit the same sinusoid).
constexpr double kSubharmonicSlack = 1.1;
constexpr int kMaxGoldenIterations = 60;

template <class T>
void require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "TargetPredictorParams." << field << " = " << value << ": " << rule;
  throw std::invalid_argument(s.str());
}

bool positive_finite(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

void TargetPredictorParams::validate() const {
  require(positive_finite(period_min), "period_min", period_min, "must be finite and > 0");
  require(std::isfinite(period_max) && period_max > period_min, "period_max", period_max,
          "must be finite and > period_min");
  require(harmonics >= 1 && harmonics <= 4, "harmonics", harmonics, "must be in 1..4");
  require(std::isfinite(min_coverage_periods) && min_coverage_periods >= 1.0, "min_coverage_periods",
          min_coverage_periods, "must be finite and >= 1");
  require(std::isfinite(window_periods) && window_periods >= min_coverage_periods, "window_periods",
          window_periods, "must be finite and >= min_coverage_periods");
  require(std::isfinite(window_max) && window_max >= min_coverage_periods * period_min, "window_max",
          window_max, "must be finite and >= min_coverage_periods * period_min");
  require(min_samples >= static_cast<std::size_t>(2 + 2 * harmonics) + 1, "min_samples", min_samples,
          "must exceed the number of fitted coefficients (2 + 2 * harmonics)");
  require(positive_finite(max_relative_residual), "max_relative_residual", max_relative_residual,
          "must be finite and > 0");
  require(positive_finite(max_residual_rms), "max_residual_rms", max_residual_rms, "must be finite and > 0");
  require(std::isfinite(static_rms) && static_rms >= 0.0, "static_rms", static_rms,
          "must be finite and >= 0");
  require(positive_finite(validation_window) && validation_window < min_coverage_periods * period_min,
          "validation_window", validation_window,
          "must be finite, > 0 and < min_coverage_periods * period_min");
  require(std::isfinite(max_validation_ratio) && max_validation_ratio >= 1.0, "max_validation_ratio",
          max_validation_ratio, "must be finite and >= 1");
  require(positive_finite(period_agreement) && period_agreement < 1.0, "period_agreement", period_agreement,
          "must be finite and in (0, 1)");
  require(std::isfinite(max_horizon) && max_horizon >= 0.0, "max_horizon", max_horizon,
          "must be finite and >= 0");
  require(positive_finite(period_update_interval), "period_update_interval", period_update_interval,
          "must be finite and > 0");
  require(positive_finite(period_tolerance) && period_tolerance < period_min, "period_tolerance",
          period_tolerance, "must be finite, > 0 and < period_min");
  require(capacity >= min_samples && capacity <= 1000000, "capacity", capacity,
          "must be in min_samples..1e6");
}

TargetPredictor::TargetPredictor(const TargetPredictorParams& params) : params_(params) {
  params_.validate();
  buffer_.resize(params_.capacity);
  reset();
}

void TargetPredictor::reset() {
  head_ = count_ = 0;
  has_origin_ = false;
  t_origin_ = 0.0;
  p_origin_.setZero();
  t_last_ = t_last_search_ = 0.0;
  period_ = 0.0;
  period_settled_ = false;
  beta_.setZero(columns(), 3);
  mean_.setZero();
  residual_rms_ = validation_rms_ = kNan;
  fit_valid_ = static_ = false;
  fit_reason_ = "no measurement yet";
}

bool TargetPredictor::add(double t_meas, const Eigen::Vector3d& p_0_target) {
  if (!std::isfinite(t_meas) || !p_0_target.allFinite() || (has_origin_ && !(t_meas - t_origin_ > t_last_))) {
    ++rejected_;
    return false;
  }
  if (!has_origin_) {
    has_origin_ = true;
    t_origin_ = t_meas;
    p_origin_ = p_0_target;
  }
  const double t = t_meas - t_origin_;
  if (count_ == buffer_.size()) {  // full: the oldest goes
    head_ = (head_ + 1) % buffer_.size();
    --count_;
  }
  buffer_[(head_ + count_) % buffer_.size()] = {t, p_0_target - p_origin_};
  ++count_;
  t_last_ = t;
  while (count_ > 1 && at(0).t < t - params_.window_max) {
    head_ = (head_ + 1) % buffer_.size();
    --count_;
  }
  // Until a period is found every add tries (an early exit while the span is short); then at
  // the configured low rate.
  if (period_ == 0.0 || t - t_last_search_ >= params_.period_update_interval) estimate_period();
  refit();
  return true;
}

std::size_t TargetPredictor::first_at_or_after(double t) const {
  std::size_t lo = 0, hi = count_;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (at(mid).t < t)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

void TargetPredictor::row(double tau, double omega, double* a) const {
  int j = 0;
  a[j++] = 1.0;
  if (params_.trend) a[j++] = tau;
  const double c1 = std::cos(omega * tau), s1 = std::sin(omega * tau);
  double ck = c1, sk = s1;
  for (int k = 1; k <= params_.harmonics; ++k) {
    a[j++] = ck;
    a[j++] = sk;
    const double c_next = ck * c1 - sk * s1;  // cos((k+1)x), sin((k+1)x) by the angle sum
    sk = sk * c1 + ck * s1;
    ck = c_next;
  }
}

double TargetPredictor::fit(double period, std::size_t first, std::size_t end, Coefficients* beta) const {
  const int n = columns();
  const double omega = 2.0 * std::numbers::pi / period;
  Gram M = Gram::Zero(n, n);
  Coefficients B = Coefficients::Zero(n, 3);
  double yy = 0.0;
  double a[kMaxColumns];
  for (std::size_t i = first; i < end; ++i) {
    const Sample& s = at(i);
    row(s.t - t_last_, omega, a);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c <= r; ++c) M(r, c) += a[r] * a[c];
      B.row(r) += a[r] * s.p.transpose();
    }
    yy += s.p.squaredNorm();
  }
  const Eigen::LDLT<Gram> ldlt(M.selfadjointView<Eigen::Lower>());
  const double d_max = ldlt.vectorD().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * d_max)) return kInf;
  const Coefficients X = ldlt.solve(B);
  if (beta) *beta = X;
  // Normal equations: SSR = Σ|y|² − Σ_axes βᵀ(Aᵀy).
  return std::max(yy - X.cwiseProduct(B).sum(), 0.0);
}

void TargetPredictor::estimate_period() {
  t_last_search_ = t_last_;
  if (count_ < params_.min_samples) return;
  // Searched over the whole range even while the window is short: periods longer than the
  // window then fit best (a partial cycle is easy to fit) and fail the coverage test, where a
  // search restricted to covered periods would return a locally good, wrongly extrapolating fit.
  const double span = t_last_ - at(0).t;
  if (span < params_.min_coverage_periods * params_.period_min) return;
  ++searches_;
  const double f_lo = 1.0 / params_.period_max, f_hi = 1.0 / params_.period_min;
  const int points = std::max(3, static_cast<int>(std::ceil((f_hi - f_lo) * span * kGridOversampling)) + 1);
  const double step = (f_hi - f_lo) / (points - 1);
  int best = 0;
  double best_cost = kInf;
  for (int g = 0; g < points; ++g) {
    const double cost = search_cost(f_lo + g * step);
    if (cost < best_cost) {
      best_cost = cost;
      best = g;
    }
  }
  if (!std::isfinite(best_cost)) return;

  // Golden-section search for the minimum in [f − h, f + h] ∩ [f_lo, f_hi].
  auto refine = [&](double f_centre, double& cost_out) {
    double a = std::max(f_lo, f_centre - step), b = std::min(f_hi, f_centre + step);
    constexpr double r = 0.6180339887498949;  // (√5 − 1)/2
    double x1 = b - r * (b - a), x2 = a + r * (b - a);
    double c1 = search_cost(x1), c2 = search_cost(x2);
    for (int it = 0; it < kMaxGoldenIterations && 1.0 / a - 1.0 / b > params_.period_tolerance; ++it) {
      if (c1 < c2) {  // the minimum is in [a, x2]
        b = x2;
        x2 = x1;
        c2 = c1;
        x1 = b - r * (b - a);
        c1 = search_cost(x1);
      } else {  // in [x1, b]
        a = x1;
        x1 = x2;
        c1 = c2;
        x2 = a + r * (b - a);
        c2 = search_cost(x2);
      }
    }
    cost_out = std::min(c1, c2);
    return c1 < c2 ? x1 : x2;
  };
  double cost = 0.0;
  double f_best = refine(f_lo + best * step, cost);
  if (cost > best_cost) {  // the grid point itself was better
    cost = best_cost;
    f_best = f_lo + best * step;
  }
  // T and T/k both hold the sinusoid of period T/k when k ≤ K: prefer the shortest. Residuals
  // below (0.01 × max_residual_rms)² per sample count as equal (noise-free data: round-off).
  const double round_off = static_cast<double>(count_) * std::pow(0.01 * params_.max_residual_rms, 2);
  for (int k = params_.harmonics; k >= 2; --k) {
    if (k * f_best > f_hi) continue;
    double cost_k = 0.0;
    const double f_k = refine(k * f_best, cost_k);
    if (cost_k <= kSubharmonicSlack * cost + round_off) {
      f_best = f_k;
      break;
    }
  }
  // Settled when two successive searches agree: while the window is still short of a cycle the
  // best period jumps between searches (measured: 8.8 s, 30 s, then 19.9 s on T = 20 s).
  const double period = 1.0 / f_best;
  period_settled_ = period_ > 0.0 && std::abs(period - period_) <= params_.period_agreement * period;
  period_ = period;
}

void TargetPredictor::refit() {
  fit_valid_ = static_ = false;
  residual_rms_ = validation_rms_ = kNan;
  if (period_ == 0.0) {
    fit_reason_ = "warming up: no period yet (window shorter than min_coverage_periods x period_min)";
    return;
  }
  const std::size_t first = first_at_or_after(t_last_ - params_.window_periods * period_);
  const std::size_t n = count_ - first;
  fit_reason_ = periodic_fit(first);
  fit_valid_ = fit_reason_.empty();
  if (fit_valid_) {
    fit_reason_ = "periodic fit";
    return;
  }
  // Static target: the window mean, whatever the period search says.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = first; i < count_; ++i) sum += at(i).p;
  mean_ = sum / static_cast<double>(n);
  double spread2 = 0.0;
  for (std::size_t i = first; i < count_; ++i) spread2 += (at(i).p - mean_).squaredNorm();
  if (n >= params_.min_samples && std::sqrt(spread2 / static_cast<double>(n)) <= params_.static_rms) {
    static_ = true;
    fit_reason_ = "static target: window mean";
  }
}

std::string_view TargetPredictor::periodic_fit(std::size_t first) {
  if (!period_settled_) return "period not settled (the last two searches disagree)";
  if (t_last_ - at(first).t < params_.min_coverage_periods * period_) {
    return "window shorter than min_coverage_periods x period";
  }
  // Hold-out check of the extrapolation: the fit without the last validation_window seconds
  // must predict them. A fit that is only locally good (a wrong period on a short window)
  // extrapolates by millimetres within a second while its residual still looks like noise.
  const std::size_t holdout = first_at_or_after(t_last_ - params_.validation_window);
  if (holdout < first || holdout - first < params_.min_samples) {
    return "fewer than min_samples in the fit window (before the hold-out)";
  }
  const double omega = 2.0 * std::numbers::pi / period_;
  double a[kMaxColumns];
  if (!std::isfinite(fit(period_, first, holdout, &beta_))) return "singular least-squares fit";
  double validation2 = 0.0;
  for (std::size_t i = holdout; i < count_; ++i) {
    row(at(i).t - t_last_, omega, a);
    const Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>> a_row(a, columns());
    validation2 += (a_row * beta_ - at(i).p.transpose()).squaredNorm();
  }
  validation_rms_ = std::sqrt(validation2 / static_cast<double>(count_ - holdout));

  const std::size_t n = count_ - first;
  const double ssr = fit(period_, first, count_, &beta_);
  if (!std::isfinite(ssr)) return "singular least-squares fit";
  residual_rms_ = std::sqrt(ssr / static_cast<double>(n));

  // RMS of the fitted motion: everything but the constant (periodic part and drift).
  const int moving = columns() - 1;
  double motion2 = 0.0;
  for (std::size_t i = first; i < count_; ++i) {
    row(at(i).t - t_last_, omega, a);
    const Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>> a_moving(a + 1, moving);
    motion2 += (a_moving * beta_.bottomRows(moving)).squaredNorm();
  }
  const double motion_rms = std::sqrt(motion2 / static_cast<double>(n));
  if (residual_rms_ > params_.max_residual_rms ||
      residual_rms_ > params_.max_relative_residual * motion_rms) {
    return "fit residual too large for the motion (not periodic?)";
  }
  // The hold-out errors are noise plus extrapolation error: compared with the residual (the
  // noise), with a floor of 0.1 × max_residual_rms so that noise-free data do not fail on
  // round-off.
  const double validation_limit =
      std::min(params_.max_residual_rms,
               std::max(params_.max_validation_ratio * residual_rms_, 0.1 * params_.max_residual_rms));
  if (validation_rms_ > validation_limit)
    return "fit does not predict the last validation_window (period not settled?)";
  return {};
}

TargetPrediction TargetPredictor::predict(double t_now) const {
  TargetPrediction out;
  out.period = period_ > 0.0 ? period_ : kNan;
  out.residual_rms = residual_rms_;
  out.validation_rms = validation_rms_;
  if (count_ == 0) {
    out.p_0_target.setConstant(kNan);
    out.horizon = kNan;
    out.reason = "no measurement yet";
    return out;
  }
  out.p_0_target = at(count_ - 1).p + p_origin_;
  const double tau = t_now - t_origin_ - t_last_;
  out.horizon = tau;
  if (!std::isfinite(tau)) {
    out.reason = "non-finite time";
    return out;
  }
  if (!fit_valid_ && !static_) {
    out.reason = fit_reason_;
    return out;
  }
  if (tau > params_.max_horizon) {
    out.reason = "horizon beyond max_horizon (measurements stopped?)";
    return out;
  }
  out.compensated = true;
  out.reason = fit_reason_;
  if (static_) {
    out.p_0_target = mean_ + p_origin_;
    return out;
  }
  double a[kMaxColumns];
  row(tau, 2.0 * std::numbers::pi / period_, a);
  const Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>> a_row(a, columns());
  out.p_0_target = (a_row * beta_).transpose() + p_origin_;
  return out;
}

}  // namespace nsteer::estimation
