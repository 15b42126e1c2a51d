#include <nsteer/control/limiter.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace nsteer::control {
namespace {

std::string bad(const char* key, double value, const char* why) {
  std::ostringstream s;
  s << key << " = " << value << ": " << why;
  return s.str();
}

}  // namespace

std::string LimiterParams::invalid_reason() const {
  const struct {
    const char* key;
    double value;
  } positive[] = {{"max_linear_velocity", max_linear_velocity},
                  {"max_angular_velocity", max_angular_velocity},
                  {"max_linear_acceleration", max_linear_acceleration},
                  {"max_angular_acceleration", max_angular_acceleration},
                  {"max_insertion_velocity", max_insertion_velocity},
                  {"max_insertion_acceleration", max_insertion_acceleration},
                  {"max_roll_velocity", max_roll_velocity},
                  {"max_roll_acceleration", max_roll_acceleration}};
  for (const auto& f : positive) {
    if (!(std::isfinite(f.value) && f.value > 0.0)) return bad(f.key, f.value, "must be finite and > 0");
  }
  if (!(std::isfinite(min_insertion_velocity) && min_insertion_velocity <= 0.0)) {
    return bad("min_insertion_velocity", min_insertion_velocity, "must be finite and <= 0");
  }
  return {};
}

LimiterResult limit(const Vector8d& v_desired, const Vector8d& v_prev, double dt, const LimiterParams& p) {
  LimiterResult out;
  if (!v_desired.allFinite() || !v_prev.allFinite() || !(dt > 0.0) || !std::isfinite(dt)) {
    out.non_finite = true;
    return out;  // v = 0
  }
  Vector8d hi, lo, acc;
  hi << Eigen::Vector3d::Constant(p.max_linear_velocity), Eigen::Vector3d::Constant(p.max_angular_velocity),
      p.max_insertion_velocity, p.max_roll_velocity;
  lo = -hi;
  lo(kInsert) = p.min_insertion_velocity;
  acc << Eigen::Vector3d::Constant(p.max_linear_acceleration), Eigen::Vector3d::Constant(p.max_angular_acceleration),
      p.max_insertion_acceleration, p.max_roll_acceleration;

  // Two groups, each with its own factors (limiter.hpp): the base and insertion [0, kRoll), the roll.
  constexpr int kGroups[2][2] = {{0, kRoll}, {kRoll, kInputs}};
  Vector8d delta;
  for (const auto& g : kGroups) {
    // Velocity: largest α ∈ [0, 1] with lo ≤ α·v ≤ hi (lo ≤ 0 ≤ hi, so α = 0 always fits).
    double alpha = 1.0;
    for (int i = g[0]; i < g[1]; ++i) {
      const double vi = v_desired(i);
      if (vi > hi(i)) alpha = std::min(alpha, hi(i) / vi);
      if (vi < lo(i)) alpha = std::min(alpha, lo(i) / vi);
    }
    out.velocity_limited = out.velocity_limited || alpha < 1.0;
    const auto n = g[1] - g[0];
    delta.segment(g[0], n) = alpha * v_desired.segment(g[0], n) - v_prev.segment(g[0], n);
    // Acceleration: largest β ∈ [0, 1] with |β·Δ_i| ≤ a_i·dt.
    double beta = 1.0;
    for (int i = g[0]; i < g[1]; ++i) {
      const double step = acc(i) * dt;
      if (std::abs(delta(i)) > step) beta = std::min(beta, step / std::abs(delta(i)));
    }
    out.acceleration_limited = out.acceleration_limited || beta < 1.0;
    out.v.segment(g[0], n) = v_prev.segment(g[0], n) + beta * delta.segment(g[0], n);
  }
  // Rounding of the convex combination may land an ulp outside: clamp (never changes the
  // direction by more than rounding).
  out.v = out.v.cwiseMin(hi).cwiseMax(lo);
  return out;
}

}  // namespace nsteer::control
