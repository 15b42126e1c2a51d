// robot_driver with its sim backend, in virtual time, every message through CDR.
#include <nsteer/robot_driver/robot_driver_node.hpp>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/sim_executor.hpp>
#include <nsteer/sim/cell.hpp>

#include <gtest/gtest.h>

#include <cstdio>

namespace nsteer {
namespace {

constexpr runtime::Nanos kMs = 1'000'000;

runtime::ParamReader no_params() { return runtime::ParamReader(YAML::Node(), "test", "params"); }

TEST(RobotDriverSim, FollowsTwistsAndStopsWhenTheyExpire) {
  runtime::SimExecutor exec({.codecs = &msgs::codecs()});
  auto params = no_params();
  exec.add_component({"robot", "robot_driver", "sim", ""}, params);
  runtime::Context& probe = exec.make_context({"probe", "test", "", ""});
  auto twist_out = probe.writer<control::RobotTwist>("control/robot_twist", runtime::Qos::command);
  std::vector<actuation::RobotState> states;
  probe.subscribe<actuation::RobotState>("actuation/robot_state", runtime::Qos::state,
                                         [&](const actuation::RobotState& s) { states.push_back(s); });
  // 2 mm/s along F0 x for 1 s, each command valid 50 ms.
  probe.every(8 * kMs, [&] {
    if (probe.now() > 1000 * kMs) return;
    control::RobotTwist t;
    t.stamp(probe.now());
    t.v_0_nid(msgs::to_msg(Eigen::Vector3d(0.002, 0, 0)));
    t.w_0_nid(msgs::to_msg(Eigen::Vector3d::Zero()));
    t.valid_for_ns(50 * kMs);
    twist_out.write(t);
  });
  exec.run_until(1500 * kMs);
  ASSERT_GT(states.size(), 150u);
  const Eigen::Vector3d p0 = sim::CellGeometry::default_nid_pose().translation();
  const Eigen::Vector3d p_end = msgs::to_eigen(states.back().X_0_tcp().p());
  // ~1 s at 2 mm/s, plus up to 50 ms of validity after the last command and the watchdog's
  // 50 ms ramp to rest (stop_time_s, 0.05 mm at 2 mm/s).
  EXPECT_NEAR(p_end.x() - p0.x(), 0.002 + 0.05e-3 + 0.025e-3, 0.06e-3);
  // The last twist (stamped 1000 ms) expires at 1050 ms; the measured TCP speed falls below
  // 1 % of the commanded one within stop_time_s (50 ms) + 5 servo time constants (τ = 10 ms): the
  // first-order lag trails the ramp by slope·τ (20 % of the twist at the ramp's end), then decays
  // (measured: 86 ms, the state sampled every 8 ms).
  runtime::Nanos t_slow = -1;
  for (const auto& st : states) {
    if (st.stamp() > 1050 * kMs && t_slow < 0 && msgs::to_eigen(st.v_0_tcp()).norm() < 0.01 * 0.002) t_slow = st.stamp();
  }
  std::printf("measured TCP speed below 1 %% of the command %.0f ms after the expiry\n",
              static_cast<double>(t_slow - 1050 * kMs) / 1e6);
  ASSERT_GT(t_slow, 0);
  EXPECT_LE(t_slow, (1050 + 50 + 50) * kMs);
  EXPECT_NEAR(p_end.y() - p0.y(), 0.0, 1e-9);
  EXPECT_EQ(states.back().mode(), actuation::RobotMode::ROBOT_IDLE);
  EXPECT_NEAR(msgs::to_eigen(states.back().v_0_tcp()).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace nsteer
