// Limiter properties: sine sweeps far beyond the limits never exceed them, one scale factor
// keeps the direction of the base-and-insertion group, the roll is limited on its own, non-finite
// input gives zero.
#include <nsteer/control/limiter.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace nsteer::control {
namespace {

struct Bounds {
  Vector8d hi, lo, acc;
};

Bounds bounds(const LimiterParams& p) {
  Bounds b;
  b.hi << Eigen::Vector3d::Constant(p.max_linear_velocity), Eigen::Vector3d::Constant(p.max_angular_velocity),
      p.max_insertion_velocity, p.max_roll_velocity;
  b.lo = -b.hi;
  b.lo(kInsert) = p.min_insertion_velocity;
  b.acc << Eigen::Vector3d::Constant(p.max_linear_acceleration), Eigen::Vector3d::Constant(p.max_angular_acceleration),
      p.max_insertion_acceleration, p.max_roll_acceleration;
  return b;
}

TEST(Limiter, SineSweepsFarBeyondTheLimitsNeverExceedThem) {
  LimiterParams p;
  p.min_insertion_velocity = -1e-3;  // asymmetric NID range
  const Bounds b = bounds(p);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  const double dt = 1.0 / 125.0;
  for (double amplitude_factor : {1.5, 10.0, 1000.0}) {
    for (double f0 : {0.05, 1.0, 20.0, 62.5}) {  // up to Nyquist of the 125 Hz loop
      Vector8d ph;
      for (int i = 0; i < kInputs; ++i) ph(i) = phase(rng);
      Vector8d v_prev = Vector8d::Zero();
      int velocity_hits = 0, acceleration_hits = 0;
      for (int k = 0; k < 2000; ++k) {
        const double t = k * dt;
        const double f = f0 * (1.0 + 2.0 * t / 16.0);  // linear chirp
        Vector8d v_d;
        for (int i = 0; i < kInputs; ++i) {
          v_d(i) = amplitude_factor * b.hi(i) * std::sin(2.0 * std::numbers::pi * f * t * (1.0 + 0.1 * i) + ph(i));
        }
        const LimiterResult r = limit(v_d, v_prev, dt, p);
        ASSERT_FALSE(r.non_finite);
        for (int i = 0; i < kInputs; ++i) {
          ASSERT_LE(r.v(i), b.hi(i)) << "axis " << i << " step " << k;
          ASSERT_GE(r.v(i), b.lo(i)) << "axis " << i << " step " << k;
          ASSERT_LE(std::abs(r.v(i) - v_prev(i)), b.acc(i) * dt * (1.0 + 1e-12)) << "axis " << i << " step " << k;
        }
        velocity_hits += r.velocity_limited;
        acceleration_hits += r.acceleration_limited;
        v_prev = r.v;
      }
      EXPECT_GT(velocity_hits + acceleration_hits, 0) << "the sweep must reach the limits";
    }
  }
}

TEST(Limiter, InsideTheLimitsIsIdentity) {
  LimiterParams p;
  Vector8d v;
  v << 1e-3, -1e-3, 2e-3, 0.01, -0.02, 0.0, 1e-3, 0.5;
  const LimiterResult r = limit(v, v * 0.999, 0.008, p);
  EXPECT_LT((r.v - v).norm(), 1e-15);
  EXPECT_FALSE(r.velocity_limited);
  EXPECT_FALSE(r.acceleration_limited);
}

TEST(Limiter, OneFactorKeepsTheDirection) {
  LimiterParams p;
  p.max_linear_acceleration = p.max_angular_acceleration = 1e9;
  p.max_insertion_acceleration = p.max_roll_acceleration = 1e9;
  Vector8d v = Vector8d::Zero();
  v(kVx) = 4.0 * p.max_linear_velocity;
  v(kVy) = 1.0 * p.max_linear_velocity;
  const LimiterResult r = limit(v, Vector8d::Zero(), 0.008, p);
  EXPECT_TRUE(r.velocity_limited);
  EXPECT_NEAR(r.v(kVx), p.max_linear_velocity, 1e-15);
  EXPECT_NEAR(r.v(kVy), 0.25 * p.max_linear_velocity, 1e-15);
}

TEST(Limiter, TheRollSaturatesWithoutSlowingTheBase) {
  LimiterParams p;
  const double dt = 0.008;
  Vector8d v_prev = Vector8d::Zero();
  v_prev(kVx) = 2e-3;
  v_prev(kInsert) = 2e-3;
  v_prev(kRoll) = -p.max_roll_velocity;
  Vector8d v = v_prev;
  v(kVx) = 2.1e-3;                          // inside both boxes
  v(kRoll) = 4.0 * p.max_roll_velocity;     // roll reversal: beyond its velocity and acceleration
  const LimiterResult r = limit(v, v_prev, dt, p);
  EXPECT_TRUE(r.velocity_limited);
  EXPECT_TRUE(r.acceleration_limited);
  EXPECT_NEAR(r.v(kRoll), -p.max_roll_velocity + p.max_roll_acceleration * dt, 1e-12);
  EXPECT_NEAR(r.v(kVx), 2.1e-3, 1e-15);     // one factor for all eight would have given ≈ 2.0e-3
  EXPECT_NEAR(r.v(kInsert), 2e-3, 1e-15);

  // And the base group keeps its own direction when it saturates, whatever the roll does.
  v = Vector8d::Zero();
  v(kVx) = 4.0 * p.max_linear_velocity;
  v(kWz) = 0.5 * p.max_angular_velocity;
  v(kRoll) = 0.1;
  p.max_linear_acceleration = p.max_angular_acceleration = 1e9;
  const LimiterResult s = limit(v, Vector8d::Zero(), dt, p);
  EXPECT_NEAR(s.v(kVx), p.max_linear_velocity, 1e-15);
  EXPECT_NEAR(s.v(kWz), 0.125 * p.max_angular_velocity, 1e-15);
  EXPECT_NEAR(s.v(kRoll), 0.1, 1e-15);
}

TEST(Limiter, NonFiniteInputOrBadDtGivesZero) {
  LimiterParams p;
  Vector8d v = Vector8d::Constant(1e-3);
  v(3) = NAN;
  LimiterResult r = limit(v, Vector8d::Zero(), 0.008, p);
  EXPECT_TRUE(r.non_finite);
  EXPECT_EQ(r.v.norm(), 0.0);
  r = limit(Vector8d::Zero(), Vector8d::Zero(), 0.0, p);
  EXPECT_TRUE(r.non_finite);
  r = limit(Vector8d::Constant(INFINITY), Vector8d::Zero(), 0.008, p);
  EXPECT_TRUE(r.non_finite);
}

TEST(LimiterParams, NamesTheBadKey) {
  LimiterParams p;
  EXPECT_TRUE(p.invalid_reason().empty());
  p.max_roll_velocity = -1.0;
  EXPECT_NE(p.invalid_reason().find("max_roll_velocity"), std::string::npos);
  p = {};
  p.min_insertion_velocity = 1e-3;
  EXPECT_NE(p.invalid_reason().find("min_insertion_velocity"), std::string::npos);
  p = {};
  p.max_linear_acceleration = NAN;
  EXPECT_NE(p.invalid_reason().find("max_linear_acceleration"), std::string::npos);
}

}  // namespace
}  // namespace nsteer::control
