// Pure velocity / acceleration limiter applied to v after the control law (DESIGN.md §8).
//
//   1. Non-finite v → 0 (flagged).
//   2. Velocity: v is scaled by one factor α ∈ [0, 1] so that every |v_i| ≤ v_max,i (NID
//      insertion: v_ins,min ≤ v_NID ≤ v_ins,max). One factor keeps the direction of the twist,
//      so the task ratios survive saturation.
//   3. Acceleration: the change Δ = v − v_prev is scaled by one factor β ∈ [0, 1] so that
//      every |Δ_i| ≤ a_max,i·dt.
// The factors are taken per group: the arm's twist with the NID insertion (inputs 0–6) is one
// group, the needle roll the other. The roll serves the bevel (e3) and saturates: σ swung by up
// to 2.8 rad as the target passed near the tip axis in control_needle_control_test's closed loop,
// e3 asks 2 rad/s per rad against a 3 rad/s limit, reversals at 60 rad/s², and Case II traces
// showed the roll bang-bang at 3 rad/s (libs/control/README.md). With one factor for all eight inputs, every such saturation scaled
// the arm's motion compensation (e5, ②, ③) down with it; libs/control/README.md has the
// Case II / III numbers before and after.
// With v_prev inside the velocity box the result is a convex combination of two points of the
// box, so it is inside the box too: the output never exceeds any limit. Stateless: the caller
// keeps v_prev (the last command sent).
#pragma once

#include <string>

#include <nsteer/control/types.hpp>

namespace nsteer::control {

struct LimiterParams {
  double max_linear_velocity = 5e-3;        // m/s, per axis of v_b
  double max_angular_velocity = 0.2;        // rad/s, per axis of ω_b
  double max_linear_acceleration = 0.05;    // m/s², per axis
  double max_angular_acceleration = 2.0;    // rad/s², per axis
  double min_insertion_velocity = -5e-3;    // m/s, NID (negative = retracting)
  double max_insertion_velocity = 5e-3;     // m/s
  double max_insertion_acceleration = 0.05;  // m/s²
  double max_roll_velocity = 3.0;           // rad/s, NID needle rotation (stops in 50 ms at 60 rad/s²: a fault stops the needle within 100 ms)
  double max_roll_acceleration = 60.0;      // rad/s²

  // Empty when valid, else "key = value: what is wrong" for the first bad field.
  std::string invalid_reason() const;
};

struct LimiterResult {
  Vector8d v = Vector8d::Zero();
  bool non_finite = false;       // the input had a NaN / Inf (or dt was bad): v = 0
  bool velocity_limited = false;
  bool acceleration_limited = false;
};

// v_prev must be inside the velocity limits (it is, when it is the last output).
// dt: s since v_prev was sent (> 0).
LimiterResult limit(const Vector8d& v_desired, const Vector8d& v_prev, double dt, const LimiterParams& p);

}  // namespace nsteer::control
