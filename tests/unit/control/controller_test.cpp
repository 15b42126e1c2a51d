// The control law on the rigid-needle stand-in: the tasks it solves exactly, the task sets per
// goal, e2 dropped past its depth, and bad-J / bad-input safety.
#include <nsteer/control/controller.hpp>

#include <cmath>

#include <gtest/gtest.h>

#include "rigid_needle_model.hpp"

namespace nsteer::control {
namespace {

using testing::RigidNeedleModel;

RigidNeedleModel make_model(double length = 0.03) {
  RigidNeedleModel m;
  m.spring = 20.0;
  m.p_0_anchor = Eigen::Vector3d(0.001, 0.0, 0.03);
  ModelInputs in;
  in.length_outside = length;
  m.set(in);
  return m;
}

std::vector<std::string> names(const CycleResult& r) {
  std::vector<std::string> out;
  for (int i = 0; i < r.task_count; ++i) out.push_back(r.tasks[static_cast<std::size_t>(i)]->name());
  return out;
}

TEST(SteeringController, InsertSolvesEveryTaskWithinLimits) {
  RigidNeedleModel model = make_model();
  ControllerParams p;
  p.limits.max_linear_acceleration = p.limits.max_angular_acceleration = 1e3;
  p.limits.max_insertion_acceleration = p.limits.max_roll_acceleration = 1e3;
  p.limits.max_roll_velocity = 100.0;
  p.limits.max_angular_velocity = 10.0;
  p.lambda_force = 2.0;  // a rate the velocity box holds: this test is about the solve, not the limiter
  SteeringController c(p, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.001, 0.002, 0.08);
  CycleResult r;
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e2_theta", "e3_sigma", "e4_nid_spin",
                                                "e5_lateral_force"}));
  EXPECT_EQ(r.rank, 6);
  EXPECT_FALSE(r.limiter.velocity_limited);
  // J v = ė_d up to the damping.
  EXPECT_LT((r.J * r.v - r.rate).norm(), 1e-4 * r.rate.norm());
  EXPECT_NEAR(r.rate(0), p.v_tip, 1e-15);
  EXPECT_NEAR(r.v(kWz), 0.0, 1e-9);  // e4: the robot does not spin the needle
}

TEST(SteeringController, GoalsSelectTheirTasks) {
  RigidNeedleModel model = make_model();
  ControllerParams p;
  p.method = Method::remote_centre;
  SteeringController c(p, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.001, 0.002, 0.08);
  CycleResult r;
  c.cycle(model, m, Goal::hold, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e4_nid_spin", "e5_lateral_force",
                                                "rcm_insertion_point"}));
  EXPECT_EQ(r.rate(0), 0.0);
  c.cycle(model, m, Goal::retract, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(r.rate(0), -p.v_retract);
  m.compensation = false;
  p.method = Method::nid_at_insertion;
  SteeringController c3(p, model);
  c3.cycle(model, m, Goal::align, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e2_theta", "e3_sigma", "e4_nid_spin",
                                                "nid_at_insertion_point"}));
  EXPECT_EQ(r.rate(0), 0.0);
}

TEST(SteeringController, ThetaTaskDroppedPastConfiguredDepth) {
  RigidNeedleModel model = make_model(0.03);  // depth = 0.03 − 0.01 = 0.02
  ControllerParams p;
  p.e2_max_depth = 0.025;
  SteeringController c(p, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.001, 0.002, 0.08);
  CycleResult r;
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r)[1], "e2_theta");
  RigidNeedleModel deeper = make_model(0.04);  // depth 0.03 > 0.025
  c.cycle(deeper, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r)[1], "e3_sigma");
}

TEST(SteeringController, BevelTaskDroppedNearTheTipAxis) {
  RigidNeedleModel model = make_model();
  ControllerParams p;
  p.sigma_min_distance = 1e-4;
  SteeringController c(p, model);
  Measurements m;
  const Eigen::Vector3d p_tip = model.view().X_0_tip.translation();
  m.p_0_target = p_tip + Eigen::Vector3d(0.5e-4, 0.0, 0.04);
  CycleResult r;
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e2_theta", "e4_nid_spin", "e5_lateral_force"}));
  m.p_0_target = p_tip + Eigen::Vector3d(2e-4, 0.0, 0.04);
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r)[2], "e3_sigma");
}

TEST(SteeringController, InputScaleMakesAnInputExpensive) {
  // Insertion by the NID (scale 2e-3) rather than by the arm's axial translation (1e-4).
  RigidNeedleModel model = make_model();
  model.spring = 0.0;
  SteeringController c(ControllerParams{}, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.0, 0.0, 0.08);
  CycleResult r;
  Vector8d v_prev = Vector8d::Zero();
  for (int k = 0; k < 100; ++k) {  // past the acceleration ramp
    c.cycle(model, m, Goal::insert, v_prev, 0.008, r);
    v_prev = r.v;
  }
  EXPECT_NEAR(r.v(kVz) + r.v(kInsert), c.params().v_tip, 1e-6);
  EXPECT_GT(r.v(kInsert), 100.0 * std::abs(r.v(kVz)));
}

// RETRACT with the NID carriage at the retracted end of its stroke: v_NID is off and ③'s task
// (NID tip held on the insertion point) dropped, so the arm backs the needle out along the NID
// axis at v_retract; without the flag the same cycle retracts with the NID (the expensive arm
// axis barely moves) and keeps ③.
TEST(SteeringController, RetractAtTheStrokeEndBacksOutWithTheArm) {
  RigidNeedleModel model = make_model();
  model.spring = 0.0;
  model.p_0_insertion = model.view().X_0_nid.translation();  // ③'s task satisfied: NID tip on the surface
  model.update();
  ControllerParams p;
  p.method = Method::nid_at_insertion;
  SteeringController c(p, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.0, 0.0, 0.08);
  CycleResult r;
  Vector8d v_prev = Vector8d::Zero();
  for (int k = 0; k < 100; ++k) {  // past the acceleration ramp
    c.cycle(model, m, Goal::retract, v_prev, 0.008, r);
    v_prev = r.v;
  }
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e4_nid_spin", "e5_lateral_force",
                                                "nid_at_insertion_point"}));
  EXPECT_LT(r.v(kInsert), -0.5 * p.v_retract);  // the carriage retracts
  EXPECT_LT(std::abs(r.v(kVz)), 0.1 * p.v_retract);

  m.nid_stroke_end = true;
  v_prev.setZero();
  for (int k = 0; k < 100; ++k) {
    c.cycle(model, m, Goal::retract, v_prev, 0.008, r);
    v_prev = r.v;
  }
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(names(r), (std::vector<std::string>{"e1_tip_velocity", "e4_nid_spin", "e5_lateral_force"}));
  EXPECT_EQ(r.v(kInsert), 0.0);
  // The rigid needle's tip moves with the NID frame: v_z (NID frame) = −v_retract, nothing else
  // (less 1 %: the damping 1e-5 on J·S, whose v_z column is s_z = 1e-4, scales by s²/(s² + d²)).
  EXPECT_NEAR(r.v(kVz), -p.v_retract / (1.0 + 1e-10 / 1e-8), 1e-9);
  EXPECT_LT((r.v - r.v(kVz) * Vector8d::Unit(kVz)).norm(), 1e-6);
  // The flag only matters when retracting: inserting, ③ and v_NID stay.
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_EQ(names(r).back(), "nid_at_insertion_point");
  EXPECT_NE(r.J.col(kInsert).norm(), 0.0);
}

TEST(SteeringController, InsertionStopsWhenTargetNotAhead) {
  RigidNeedleModel model = make_model(0.05);
  SteeringController c(ControllerParams{}, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.001, 0.0, 0.049);  // behind the tip (z_t < 0)
  CycleResult r;
  c.cycle(model, m, Goal::insert, Vector8d::Zero(), 0.008, r);
  EXPECT_FALSE(r.target_ahead);
  EXPECT_EQ(r.rate(0), 0.0);
}

TEST(SteeringController, MeasuredForceDrivesCompensation) {
  RigidNeedleModel model = make_model();
  SteeringController c(ControllerParams{}, model);
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.0, 0.002, 0.08);
  m.has_force = true;
  m.f_nid_lat = Eigen::Vector2d(0.01, -0.02);
  CycleResult r;
  c.cycle(model, m, Goal::hold, Vector8d::Zero(), 0.008, r);
  EXPECT_NEAR(r.f_lat, m.f_nid_lat.norm(), 1e-15);
  EXPECT_NEAR(r.rate(2), -c.params().lambda_force * 0.01, 1e-15);
  EXPECT_NEAR(r.rate(3), c.params().lambda_force * 0.02, 1e-15);
  m.f_nid_lat.x() = NAN;
  c.cycle(model, m, Goal::hold, Vector8d::Zero(), 0.008, r);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.v.norm(), 0.0);
}

TEST(SteeringController, RemoteCentreUsesItsOwnForceGain) {
  // e5's rate is −λ·f with λ = lambda_force_remote_centre for ②, lambda_force for ① and ③.
  RigidNeedleModel model = make_model();
  Measurements m;
  m.p_0_target = Eigen::Vector3d(0.0, 0.002, 0.08);
  m.has_force = true;
  m.f_nid_lat = Eigen::Vector2d(0.01, -0.02);
  ControllerParams p;
  p.lambda_force = 7.0;
  p.lambda_force_remote_centre = 30.0;
  for (const Method method : {Method::free_base, Method::remote_centre, Method::nid_at_insertion}) {
    p.method = method;
    SteeringController c(p, model);
    CycleResult r;
    c.cycle(model, m, Goal::hold, Vector8d::Zero(), 0.008, r);
    ASSERT_TRUE(r.ok);
    ASSERT_EQ(r.tasks[2]->name(), std::string("e5_lateral_force"));
    const double gain = method == Method::remote_centre ? 30.0 : 7.0;
    EXPECT_NEAR(r.rate(2), -gain * 0.01, 1e-15) << static_cast<int>(method);
    EXPECT_NEAR(r.rate(3), gain * 0.02, 1e-15) << static_cast<int>(method);
  }
}

TEST(SteeringController, SingularJacobianNeverExceedsLimits) {
  // Target on the tip axis makes θ's and σ's rows degenerate; σ is then undefined, θ kinked.
  RigidNeedleModel model = make_model();
  model.spring = 0.0;
  ControllerParams p;
  p.pinv.damping = 0.0;
  p.pinv.rank_tolerance = 0.0;
  p.pinv.absolute_tolerance = 0.0;
  SteeringController c(p, model);
  Measurements m;
  m.p_0_target = model.view().X_0_tip.translation() + Eigen::Vector3d(1e-12, 0.0, 0.05);
  Vector8d v_prev = Vector8d::Zero();
  CycleResult r;
  for (int k = 0; k < 200; ++k) {
    c.cycle(model, m, Goal::insert, v_prev, 0.008, r);
    ASSERT_TRUE(r.v.allFinite());
    EXPECT_LE(r.v.segment<3>(0).cwiseAbs().maxCoeff(), p.limits.max_linear_velocity);
    EXPECT_LE(r.v.segment<3>(3).cwiseAbs().maxCoeff(), p.limits.max_angular_velocity);
    EXPECT_LE(std::abs(r.v(kRoll)), p.limits.max_roll_velocity);
    v_prev = r.v;
  }
}

TEST(ControllerParams, NamesTheBadKey) {
  ControllerParams p;
  EXPECT_TRUE(p.invalid_reason().empty());
  p.lambda_sigma = 0.0;
  EXPECT_NE(p.invalid_reason().find("lambda_sigma"), std::string::npos);
  p = {};
  p.lambda_force_remote_centre = -1.0;
  EXPECT_NE(p.invalid_reason().find("lambda_force_remote_centre"), std::string::npos);
  p = {};
  p.damping_remote_centre = -1e-4;
  EXPECT_NE(p.invalid_reason().find("damping_remote_centre"), std::string::npos);
  p.damping_remote_centre = std::nan("");
  EXPECT_NE(p.invalid_reason().find("damping_remote_centre"), std::string::npos);
  p = {};
  p.fd.linear = -1.0;
  EXPECT_NE(p.invalid_reason().find("fd_step_linear"), std::string::npos);
  p = {};
  p.limits.max_angular_velocity = 0.0;
  EXPECT_NE(p.invalid_reason().find("max_angular_velocity"), std::string::npos);
  p = {};
  p.input_scale[kRoll] = 0.0;
  EXPECT_NE(p.invalid_reason().find("input_scale[7] (roll)"), std::string::npos);
  p = {};
  p.e2_max_depth = NAN;
  RigidNeedleModel model = make_model();
  EXPECT_THROW(SteeringController(p, model), std::invalid_argument);
}

}  // namespace
}  // namespace nsteer::control
