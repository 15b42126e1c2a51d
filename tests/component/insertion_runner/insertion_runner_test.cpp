// insertion_runner in the SimExecutor (virtual time, CDR round trip) against a scripted system:
// heartbeats, controller status and sim/truth written by the test.
#include <nsteer/insertion_runner/insertion_runner_node.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include <nsteer/testing/component_checks.hpp>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/component.hpp>
#include <nsteer/runtime/sim_executor.hpp>

namespace nsteer::insertion_runner {
namespace {

using nsteer::control::Phase;
using runtime::from_seconds;

struct Rig {
  runtime::SimExecutor exec;
  runtime::Context& ctx;
  runtime::Writer<nsteer::system::Heartbeat> hb_out;
  runtime::Writer<nsteer::control::ControllerStatus> status_out;
  runtime::Writer<nsteer::sim::SimTruth> truth_out;
  std::vector<nsteer::system::Command> commands;
  InsertionRunnerNode* runner = nullptr;

  explicit Rig(const YAML::Node& params)
      : exec(runtime::SimExecutor::Options{.codecs = &msgs::codecs()}),
        ctx(exec.make_context({"script", "test", "", "sim"})) {
    hb_out = ctx.writer<nsteer::system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat);
    status_out = ctx.writer<nsteer::control::ControllerStatus>("control/status", runtime::Qos::state);
    truth_out = ctx.writer<nsteer::sim::SimTruth>("sim/truth", runtime::Qos::state);
    ctx.subscribe<nsteer::system::Command>("system/command", runtime::Qos::operator_command,
                                           [this](const nsteer::system::Command& c) { commands.push_back(c); });
    runtime::ParamReader r(params, "<test>", "runner");
    runner = dynamic_cast<InsertionRunnerNode*>(&exec.add_component({"runner", "insertion_runner", "", "sim"}, r));
  }
  void heartbeat(const std::string& node, nsteer::system::NodeState state) {
    nsteer::system::Heartbeat hb;
    hb.stamp(exec.now());
    hb.node(node);
    hb.state(state);
    hb_out.write(hb);
  }
  void status(Phase phase, const std::string& reason = "") {
    nsteer::control::ControllerStatus s;
    s.stamp(exec.now());
    s.phase(phase);
    s.reason(reason);
    status_out.write(s);
  }
  // Tip at (x, 0, 0) along +x, target at `target`, lateral base force f_lat along y.
  void truth(double tip_x, const Eigen::Vector3d& target, double f_lat) {
    nsteer::sim::SimTruth t;
    t.stamp(exec.now());
    t.p_0_tip(msgs::to_msg(Eigen::Vector3d(tip_x, 0.0, 0.0)));
    t.z_0_tip(msgs::to_msg(Eigen::Vector3d::UnitX()));
    t.p_0_target(msgs::to_msg(target));
    t.force_base(msgs::to_msg(Eigen::Vector3d(0.0, f_lat, 0.3)));
    truth_out.write(t);
  }
};

YAML::Node params(const std::string& text) { return YAML::Load(text); }

TEST(InsertionRunner, StartsOnlyWhenRequiredNodesAreOkAndAfterTheDelay) {
  Rig rig(params("{start_after_s: 0.5, required_nodes: [ctrl]}"));
  rig.exec.run_until(from_seconds(1.0));
  EXPECT_TRUE(rig.commands.empty()) << "no heartbeat from ctrl yet";
  rig.heartbeat("ctrl", nsteer::system::NodeState::NODE_STARTING);
  rig.exec.run_until(from_seconds(1.5));
  EXPECT_TRUE(rig.commands.empty()) << "ctrl is not ok yet";
  rig.heartbeat("ctrl", nsteer::system::NodeState::NODE_OK);
  rig.exec.run_until(from_seconds(1.6));
  ASSERT_EQ(rig.commands.size(), 1u);
  EXPECT_EQ(rig.commands[0].kind(), nsteer::system::CommandKind::COMMAND_START);
  EXPECT_NE(rig.commands[0].origin().find("insertion_runner"), std::string::npos);
  bool waited = false;
  for (const auto& e : rig.exec.events()) waited |= e.text.find("waiting for ctrl") != std::string::npos;
  EXPECT_TRUE(waited);
}

TEST(InsertionRunner, ScoresTheTargetingErrorAtReachedAndStops) {
  const auto dir = std::filesystem::temp_directory_path() / ("nsteer_runner_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  Rig rig(params("{start_after_s: 0.2, plots: false, run_dir: '" + dir.string() + "'}"));
  rig.exec.run_until(from_seconds(0.3));
  ASSERT_EQ(rig.commands.size(), 1u);
  rig.status(Phase::PHASE_ALIGN);
  rig.truth(0.01, Eigen::Vector3d(0.05, 0.003, 0.004), 0.010);  // 5 mm off the axis, 10 mN
  rig.exec.run_until(from_seconds(1.0));
  rig.status(Phase::PHASE_INSERT);
  rig.truth(0.05, Eigen::Vector3d(0.05, 0.0006, 0.0008), 0.020);  // 1 mm off the axis, 20 mN
  rig.exec.run_until(from_seconds(2.0));
  EXPECT_FALSE(rig.runner->done());
  rig.status(Phase::PHASE_REACHED, "z_t <= 0");
  rig.exec.run_until(from_seconds(5.0));
  ASSERT_TRUE(rig.runner->done());
  const InsertionResult& r = rig.runner->result();
  EXPECT_TRUE(r.reached);
  EXPECT_TRUE(r.scored);
  EXPECT_NEAR(r.error_mm, 1.0, 1e-9);
  EXPECT_NEAR(r.max_lateral_force_mN, 20.0, 1e-9);
  EXPECT_GT(r.mean_lateral_force_mN, 10.0);
  EXPECT_LT(r.mean_lateral_force_mN, 20.0);
  ASSERT_EQ(r.phases.size(), 3u);
  EXPECT_NE(r.phases[2].find("REACHED (z_t <= 0)"), std::string::npos) << r.phases[2];
  ASSERT_TRUE(rig.exec.stop_request().has_value());
  EXPECT_EQ(rig.exec.stop_request()->exit_code, 0);
  EXPECT_LT(rig.exec.now(), from_seconds(2.1)) << "run_until returns at the stop request";
  std::ifstream json(dir / "result.json");
  std::stringstream s;
  s << json.rdbuf();
  EXPECT_NE(s.str().find("\"reached\":true"), std::string::npos) << s.str();
  EXPECT_NE(s.str().find("\"error_mm\":1"), std::string::npos) << s.str();
  EXPECT_TRUE(std::filesystem::exists(dir / "trial1.dat"));
  bool printed = false;
  for (const auto& e : rig.exec.events()) printed |= e.text == "targeting error: 1.00 mm";
  EXPECT_TRUE(printed);
  std::filesystem::remove_all(dir);
}

TEST(InsertionRunner, ControllerFaultEndsTheRunAsNotReachedWithExitCode3) {
  Rig rig(params("{start_after_s: 0.1}"));
  rig.exec.run_until(from_seconds(0.2));
  rig.status(Phase::PHASE_INSERT);
  rig.exec.run_until(from_seconds(0.5));
  rig.status(Phase::PHASE_FAULT, "imaging/target is stale");
  rig.exec.run_until(from_seconds(1.0));
  const InsertionResult& r = rig.runner->result();
  ASSERT_TRUE(r.finished);
  EXPECT_FALSE(r.reached);
  EXPECT_FALSE(r.scored) << "no sim/truth in this run";
  EXPECT_TRUE(std::isnan(r.error_mm));
  EXPECT_NE(r.reason.find("FAULT: imaging/target is stale"), std::string::npos) << r.reason;
  ASSERT_TRUE(rig.exec.stop_request().has_value());
  EXPECT_EQ(rig.exec.stop_request()->exit_code, kExitNotReached);
}

TEST(InsertionRunner, ARetractionBackToIdleEndsTheRun) {
  Rig rig(params("{start_after_s: 0.1}"));
  rig.exec.run_until(from_seconds(0.2));
  rig.status(Phase::PHASE_INSERT);
  rig.exec.run_until(from_seconds(0.5));
  rig.status(Phase::PHASE_RETRACT, "tracking lost for 1 s");
  rig.exec.run_until(from_seconds(1.0));
  EXPECT_FALSE(rig.runner->done()) << "still retracting";
  rig.status(Phase::PHASE_IDLE, "needle out of the tissue");
  rig.exec.run_until(from_seconds(1.5));
  const InsertionResult& r = rig.runner->result();
  ASSERT_TRUE(r.finished);
  EXPECT_FALSE(r.reached);
  EXPECT_NE(r.reason.find("needle retracted"), std::string::npos) << r.reason;
  ASSERT_TRUE(rig.exec.stop_request().has_value());
  EXPECT_EQ(rig.exec.stop_request()->exit_code, kExitNotReached);
}

TEST(InsertionRunner, TimeoutEndsTheRun) {
  Rig rig(params("{start_after_s: 0.1, timeout_s: 2.0, stop_when_done: false}"));
  rig.exec.run_until(from_seconds(0.2));
  rig.status(Phase::PHASE_INSERT);
  rig.exec.run_until(from_seconds(3.0));
  const InsertionResult& r = rig.runner->result();
  ASSERT_TRUE(r.finished);
  EXPECT_FALSE(r.reached);
  EXPECT_NE(r.reason.find("timeout"), std::string::npos) << r.reason;
  EXPECT_FALSE(rig.exec.stop_request().has_value()) << "stop_when_done: false";
}

TEST(InsertionRunner, BadParametersNameTheKey) {
  nsteer::testing::expect_bad_params_name_the_key("insertion_runner", "", {
      {"{start_after_s: -1}", "start_after_s"},
      {"{timeout_s: .nan}", "timeout_s"},
      {"{trace_rate_hz: 0}", "trace_rate_hz"},
      {"{required_nodes: 3}", "required_nodes"},
      {"{unknown_key: 1}", "unknown_key"}});
}

TEST(InsertionRunner, ReadmeListsTheDeclaredTopics) {
  runtime::SimExecutor exec;
  auto& ctx = exec.make_context({"runner", "insertion_runner", "", "sim"});
  InsertionRunnerNode node(ctx, InsertionRunnerNode::Params{});
  nsteer::testing::expect_readme_lists_topics(NSTEER_IR_README, ctx.declared());
}

}  // namespace
}  // namespace nsteer::insertion_runner
