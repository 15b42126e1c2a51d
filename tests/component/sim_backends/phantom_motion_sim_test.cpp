// phantom_motion with its sim backend, in virtual time, every message through CDR: the measured
// phantom state follows eq. (19), STOP holds the arm, RESET starts the motion again from rest.
#include <nsteer/phantom_motion/phantom_motion_node.hpp>

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/sim_executor.hpp>
#include <nsteer/testing/component_checks.hpp>

namespace nsteer {
namespace {

using runtime::from_seconds;

// T = 2 s, b = (10, 0, 4) mm, 0.5 s at rest first.
constexpr double kPeriod = 2.0;
constexpr double kDelay = 0.5;
const Eigen::Vector3d kMagnitude(0.010, 0.0, 0.004);

struct Rig {
  runtime::SimExecutor exec{runtime::SimExecutor::Options{.codecs = &msgs::codecs()}};
  runtime::Context& probe = exec.make_context({"probe", "test", "", ""});
  runtime::Writer<system::Command> command_out;
  std::vector<actuation::RobotState> states;

  Rig() {
    YAML::Node params = YAML::Load("{period_s: 2.0, magnitude_m: [0.010, 0.0, 0.004], start_delay_s: 0.5}");
    runtime::ParamReader r(params, "test.yaml", "phantom_motion");
    exec.add_component({"phantom_motion", "phantom_motion", "sim", ""}, r);
    command_out = probe.writer<system::Command>("system/command", runtime::Qos::operator_command);
    probe.subscribe<actuation::RobotState>("actuation/phantom_state", runtime::Qos::state,
                                           [this](const actuation::RobotState& s) { states.push_back(s); });
  }
  void send(system::CommandKind kind) {
    system::Command c;
    c.stamp(exec.now());
    c.kind(kind);
    c.origin("test");
    command_out.write(c);
  }
  Eigen::Vector3d p() const { return msgs::to_eigen(states.back().X_0_tcp().p()); }
  Eigen::Vector3d v() const { return msgs::to_eigen(states.back().v_0_tcp()); }
};

// Eq. (19) with a = 0: m(t) = b cos²(π t / T − π/2).
Eigen::Vector3d eq19(double t) {
  const double c = std::cos(std::numbers::pi * t / kPeriod - std::numbers::pi / 2);
  return kMagnitude * c * c;
}

TEST(PhantomMotionSim, MeasuredStateFollowsEquation19AfterTheStartDelay) {
  Rig rig;
  rig.exec.run_until(from_seconds(0.4));
  ASSERT_FALSE(rig.states.empty());
  EXPECT_LT(rig.p().norm(), 1e-9) << "at rest during start_delay_s";
  // Over one full period: the measured displacement trails the setpoint by the arm's lag
  // (τ = 20 ms, |v| ≤ π b / T = 15.7 mm/s → ≤ 0.35 mm), and matches it at the peak.
  double worst = 0.0;
  bool peak_seen = false;
  for (double t = kDelay + 0.1; t < kDelay + kPeriod; t += 0.05) {
    rig.exec.run_until(from_seconds(t));
    const double t_motion = runtime::to_seconds(rig.states.back().stamp()) - kDelay;
    worst = std::max(worst, (rig.p() - eq19(t_motion)).norm());
    if (!peak_seen && t_motion >= kPeriod / 2) {  // the peak, b
      peak_seen = true;
      EXPECT_NEAR(rig.p().x(), kMagnitude.x(), 0.1e-3);
      EXPECT_NEAR(rig.p().z(), kMagnitude.z(), 0.1e-3);
      EXPECT_NEAR(rig.p().y(), 0.0, 1e-9);
      EXPECT_EQ(rig.states.back().mode(), actuation::RobotMode::ROBOT_RUNNING);
    }
  }
  EXPECT_TRUE(peak_seen);
  EXPECT_LT(worst, 0.5e-3);
  EXPECT_GT(worst, 1e-6) << "a lag-free arm would mean the state echoes the setpoint";
  // 125 Hz state.
  EXPECT_NEAR(static_cast<double>(rig.states.size()) / runtime::to_seconds(rig.exec.now()), 125.0, 2.0);
}

TEST(PhantomMotionSim, StopHoldsTheArmAndResetStartsAgainFromRest) {
  Rig rig;
  rig.exec.run_until(from_seconds(kDelay + 0.5));  // moving fast: quarter period
  ASSERT_GT(rig.v().norm(), 5e-3);
  rig.send(system::CommandKind::COMMAND_STOP);
  rig.exec.run_for(from_seconds(0.5));
  const Eigen::Vector3d held = rig.p();
  EXPECT_LT(rig.v().norm(), 1e-6) << "decelerated within 0.5 s";
  rig.exec.run_for(from_seconds(2.0));
  EXPECT_LT((rig.p() - held).norm(), 1e-9) << "holds while stopped";
  EXPECT_GT(held.norm(), 1e-3) << "held where it stopped, not sent back to rest";
  bool stop_event = false;
  for (const auto& e : rig.exec.events()) stop_event |= e.text == "phantom motion stopped by test";
  EXPECT_TRUE(stop_event);

  rig.send(system::CommandKind::COMMAND_RESET);
  rig.exec.run_for(from_seconds(0.45));  // inside the new start delay: back to rest
  EXPECT_LT(rig.p().norm(), 0.2e-3);
  rig.exec.run_for(from_seconds(0.05 + kPeriod / 2));  // the new peak
  EXPECT_NEAR(rig.p().x(), kMagnitude.x(), 0.2e-3);
}

TEST(PhantomMotionSim, DeclaresTheTopicsItsReadmeLists) {
  runtime::SimExecutor exec;
  YAML::Node params;
  runtime::ParamReader r(params, "test.yaml", "phantom_motion");
  runtime::Context& ctx = exec.make_context({"phantom_motion", "phantom_motion", "sim", ""});
  phantom_motion::PhantomMotionNode node(ctx, phantom_motion::PhantomMotionNode::Params::load(r, "sim"));
  testing::expect_readme_lists_topics(NSTEER_SOURCE_DIR "/components/phantom_motion/README.md", ctx.declared());
}

}  // namespace
}  // namespace nsteer
