// The real nsteer_steering_controller executable over DDS (component-test harness): IDLE with zero
// commands before START; START without inputs waits in ARMED; with fresh inputs it moves; when
// the inputs stop it stops (latched STOP, the safe-state ladder) on staleness; STOP then RESET at
// once both arrive; a bad parameter stops it at start naming the key.
#include <csignal>
#include <thread>

#include <gtest/gtest.h>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/testing/component.hpp>

namespace nsteer::testing {
namespace {

using runtime::Qos;
using Phase = nsteer::control::Phase;

constexpr const char* kParams = "{tissue: {preset: gelatin_14_9, surface_point: [0, 0, 0.02], surface_normal: [0, 0, 1]}}";

void publish_inputs(Probe& probe) {
  const runtime::Nanos stamp = runtime::wall_clock_now();
  actuation::RobotState robot;
  robot.stamp(stamp);
  robot.mode(actuation::ROBOT_RUNNING);
  robot.X_0_tcp(msgs::to_msg(Eigen::Isometry3d::Identity()));
  actuation::NidState nid;
  nid.stamp(stamp);
  nid.mode(actuation::NID_RUNNING);
  nid.needle_length_outside(0.024);  // tip 4 mm into the tissue
  sensing::Wrench wrench;
  wrench.stamp(stamp);
  wrench.valid(true);
  wrench.frame("needle_base");
  estimation::NeedleEstimate estimate;
  estimate.stamp(stamp);
  estimate.valid(true);
  imaging::Target target;
  target.stamp(stamp);
  target.valid(true);
  target.p_0_target(msgs::to_msg(Eigen::Vector3d(0.002, 0.0, 0.06)));
  probe.publish("actuation/robot_state", Qos::state, robot);
  probe.publish("actuation/nid_state", Qos::state, nid);
  probe.publish("sensing/wrench", Qos::sensor, wrench);
  probe.publish("estimation/needle", Qos::state, estimate);
  probe.publish("imaging/target", Qos::state, target);
}

TEST(SteeringControllerComponent, PhasesAndStalenessOverDds) {
  const int domain = unique_domain();
  LaunchConfig config;
  config.domain = domain;
  config.processes = {{"cell", "local", {{"controller", "steering_controller", "", kParams}}}};
  TempLaunchFile file(config);
  auto proc = start_process("nsteer_steering_controller", file, "cell", domain);
  Probe probe(domain);
  probe.listen<nsteer::control::ControllerStatus>("control/status", Qos::state);
  probe.listen<nsteer::control::RobotTwist>("control/robot_twist", Qos::command);

  auto phase_is = [](Phase p) {
    return std::function<bool(const nsteer::control::ControllerStatus&)>(
        [p](const nsteer::control::ControllerStatus& s) { return s.phase() == p; });
  };
  ASSERT_TRUE(probe.wait_for<nsteer::control::ControllerStatus>("control/status", Qos::state, phase_is(Phase::PHASE_IDLE),
                                                                15s))
      << proc->err();
  const auto twist = probe.wait_for<nsteer::control::RobotTwist>(
      "control/robot_twist", Qos::command, [](const nsteer::control::RobotTwist&) { return true; }, 5s);
  ASSERT_TRUE(twist.has_value());
  EXPECT_GT(twist->valid_for_ns(), 0);
  EXPECT_EQ(msgs::to_eigen(twist->v_0_nid()).norm(), 0.0);

  nsteer::system::Command start;
  start.stamp(runtime::wall_clock_now());
  start.kind(nsteer::system::COMMAND_START);
  start.origin("test");
  probe.publish("system/command", Qos::operator_command, start);
  const auto armed = probe.wait_for<nsteer::control::ControllerStatus>(
      "control/status", Qos::state,
      [](const nsteer::control::ControllerStatus& s) {
        return s.phase() == Phase::PHASE_ARMED && s.reason().find("waiting") != std::string::npos;
      },
      5s);
  ASSERT_TRUE(armed.has_value()) << proc->err();

  // Fresh inputs at ~200 Hz: the controller leaves ARMED and steers.
  std::optional<nsteer::control::ControllerStatus> moving;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!moving && std::chrono::steady_clock::now() < deadline) {
    publish_inputs(probe);
    moving = probe.wait_for<nsteer::control::ControllerStatus>(
        "control/status", Qos::state,
        [](const nsteer::control::ControllerStatus& s) {
          return s.phase() == Phase::PHASE_ALIGN || s.phase() == Phase::PHASE_INSERT;
        },
        5ms);
  }
  ASSERT_TRUE(moving.has_value()) << proc->err();
  EXPECT_EQ(moving->command().size(), 8u);

  // Inputs stop: stale → STOP (latched) naming the topic.
  const auto stopped = probe.wait_for<nsteer::control::ControllerStatus>(
      "control/status", Qos::state,
      [](const nsteer::control::ControllerStatus& s) {
        return s.phase() == Phase::PHASE_STOP && s.reason().find("stale") != std::string::npos;
      },
      3s);
  ASSERT_TRUE(stopped.has_value()) << proc->err();

  proc->signal(SIGTERM);
  EXPECT_EQ(proc->wait_for_exit(5s), std::optional<int>(0));
}

// STOP and, right behind it, RESET (the soak's recovery from a stalled retraction; an operator's
// double click): both reach the controller and both transitions are events, in order —
// "ARMED -> STOP: STOP from test", then "STOP -> IDLE: RESET from test". With system/command on
// the `command` class (keep last 1) the RESET overwrote the STOP in the reader's history before
// the executor took it: RESET refused in ARMED, no STOP at all (checked by flipping the class).
// Repeated, since one pair may happen to be taken apart.
TEST(SteeringControllerComponent, StopThenResetBothArriveOverDds) {
  const int domain = unique_domain();
  LaunchConfig config;
  config.domain = domain;
  config.processes = {{"cell", "local", {{"controller", "steering_controller", "", kParams}}}};
  TempLaunchFile file(config);
  auto proc = start_process("nsteer_steering_controller", file, "cell", domain);
  Probe probe(domain);
  probe.listen<nsteer::control::ControllerStatus>("control/status", Qos::state);
  probe.listen<nsteer::system::Event>("system/event", Qos::event);
  ASSERT_TRUE(probe.wait_for<nsteer::control::ControllerStatus>(
      "control/status", Qos::state,
      [](const nsteer::control::ControllerStatus& s) { return s.phase() == Phase::PHASE_IDLE; }, 15s))
      << proc->err();
  auto command = [](nsteer::system::CommandKind kind, int k) {
    nsteer::system::Command c;
    c.stamp(runtime::wall_clock_now());
    c.kind(kind);
    c.origin("test " + std::to_string(k));
    return c;
  };
  auto event = [&](const std::string& text) {
    return probe.wait_for<nsteer::system::Event>(
        "system/event", Qos::event, [&](const nsteer::system::Event& e) { return e.node() == "controller" && e.text() == text; },
        5s);
  };
  constexpr int kPairs = 10;
  for (int k = 0; k < kPairs; ++k) {
    // START (no inputs: ARMED, waiting), then STOP and RESET back to back.
    const auto start = command(nsteer::system::COMMAND_START, k);
    const std::string armed_text = "IDLE -> ARMED: START from test " + std::to_string(k);
    const auto armed = probe.publish_until<nsteer::system::Command, nsteer::system::Event>(
        "system/command", Qos::operator_command, start, "system/event", Qos::event,
        [&](const nsteer::system::Event& e) { return e.text() == armed_text; }, 5s, 1s);
    ASSERT_TRUE(armed.has_value()) << "pair " << k << ": no ARMED\n" << proc->err();
    ASSERT_TRUE(probe.publish("system/command", Qos::operator_command, command(nsteer::system::COMMAND_STOP, k)));
    ASSERT_TRUE(probe.publish("system/command", Qos::operator_command, command(nsteer::system::COMMAND_RESET, k)));
    const std::string n = std::to_string(k);
    const auto stop = event("ARMED -> STOP: STOP from test " + n);
    const auto idle = event("STOP -> IDLE: RESET from test " + n + "; waiting for START");
    ASSERT_TRUE(stop.has_value()) << "pair " << k << ": the STOP was lost";
    ASSERT_TRUE(idle.has_value()) << "pair " << k << ": the RESET was lost";
    EXPECT_LT(stop->seq(), idle->seq()) << "pair " << k << ": out of order";
  }
  // Nothing refused on the way (a lost STOP shows as "command refused in phase ARMED").
  for (const auto& e : probe.received<nsteer::system::Event>("system/event")) {
    EXPECT_EQ(e.text().find("command refused"), std::string::npos) << e.text();
  }
  proc->signal(SIGTERM);
  EXPECT_EQ(proc->wait_for_exit(5s), std::optional<int>(0));
}

TEST(SteeringControllerComponent, BadParameterStopsAtStartNamingTheKey) {
  const int domain = unique_domain();
  LaunchConfig config;
  config.domain = domain;
  config.processes = {{"cell", "local", {{"controller", "steering_controller", "", "{lambda_sigma: -1}"}}}};
  TempLaunchFile file(config);
  auto proc = start_process("nsteer_steering_controller", file, "cell", domain);
  EXPECT_EQ(proc->wait_for_exit(10s), std::optional<int>(2));
  EXPECT_NE(proc->err().find("lambda_sigma"), std::string::npos) << proc->err();
}

}  // namespace
}  // namespace nsteer::testing
