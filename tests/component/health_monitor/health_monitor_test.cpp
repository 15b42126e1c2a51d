// health_monitor in the SimExecutor (virtual time, CDR round trip): heartbeats written by the
// test; the events and the node state are what the README promises, at the times it promises.
#include <nsteer/health_monitor/health_monitor_node.hpp>

#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/sim_executor.hpp>
#include <nsteer/testing/component_checks.hpp>

namespace nsteer::health_monitor {
namespace {

using runtime::from_seconds;
using nsteer::system::NodeState;

struct Rig {
  runtime::SimExecutor exec{runtime::SimExecutor::Options{.codecs = &msgs::codecs()}};
  runtime::Context& probe = exec.make_context({"probe", "test", "", ""});
  runtime::Writer<nsteer::system::Heartbeat> hb_out;
  HealthMonitorNode* monitor = nullptr;
  std::set<std::string> silent;  // nodes whose heartbeats the test holds back
  NodeState b_state = NodeState::NODE_OK;

  explicit Rig(const std::string& params_yaml) {
    hb_out = probe.writer<nsteer::system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat);
    YAML::Node params = YAML::Load(params_yaml);
    runtime::ParamReader r(params, "test.yaml", "health");
    monitor = dynamic_cast<HealthMonitorNode*>(&exec.add_component({"health", "health_monitor", "", ""}, r));
    // Nodes a and b beat at 2 Hz, as every node does.
    probe.every(from_seconds(0.5), [this] {
      beat("a", NodeState::NODE_OK, "");
      beat("b", b_state, b_state == NodeState::NODE_FAULT ? "encoder lost" : "");
    });
  }
  void beat(const std::string& node, NodeState state, const std::string& detail) {
    if (silent.contains(node)) return;
    nsteer::system::Heartbeat hb;
    hb.stamp(exec.now());
    hb.node(node);
    hb.component_name("comp_" + node);
    hb.host("host1");
    hb.state(state);
    hb.detail(detail);
    hb_out.write(hb);
  }
  // Time of the first event with this exact text, or -1.
  runtime::Nanos event_time(const std::string& text) const {
    for (const auto& e : exec.events()) {
      if (e.node == "health" && e.text.starts_with(text)) return e.stamp;
    }
    return -1;
  }
};

TEST(HealthMonitor, StaleAfterStaleAfterSecondsThenBackAndTheStateFollows) {
  Rig rig("{stale_after_s: 1.5, check_rate_hz: 10}");
  rig.exec.run_until(from_seconds(3.0));
  EXPECT_GE(rig.event_time("node 'a' (comp_a) up on host1"), 0);
  EXPECT_EQ(rig.exec.node_state("health"), runtime::NodeState::ok);
  ASSERT_TRUE(rig.monitor->nodes().contains("a"));
  EXPECT_NEAR(rig.monitor->nodes().at("a").rate_hz, 2.0, 0.01);

  // a's last heartbeat: t = 3.0 s (the beat at 3.0 ran before the silence began at 3.0 + ε).
  rig.exec.run_until(from_seconds(3.01));
  const runtime::Nanos last = rig.monitor->nodes().at("a").last_seen;
  rig.silent.insert("a");
  rig.exec.run_until(from_seconds(6.0));
  const runtime::Nanos stale = rig.event_time("node 'a' is stale");
  ASSERT_GE(stale, 0);
  // Checked at 10 Hz: within one check period after stale_after_s.
  EXPECT_GT(stale - last, from_seconds(1.5));
  EXPECT_LE(stale - last, from_seconds(1.5 + 0.1) + 1);
  EXPECT_EQ(rig.exec.node_state("health"), runtime::NodeState::degraded);
  EXPECT_LT(rig.event_time("node 'b' is stale"), 0) << "b kept beating";

  rig.silent.clear();
  rig.exec.run_until(from_seconds(7.0));
  EXPECT_GT(rig.event_time("node 'a' is back"), stale);
  EXPECT_EQ(rig.exec.node_state("health"), runtime::NodeState::ok);
}

TEST(HealthMonitor, FaultIsReportedOnceAndDegradesTheMonitor) {
  Rig rig("{}");
  rig.exec.run_until(from_seconds(1.2));
  rig.b_state = NodeState::NODE_FAULT;
  rig.exec.run_until(from_seconds(3.0));
  std::size_t reports = 0;
  for (const auto& e : rig.exec.events()) {
    if (e.text == "node 'b' reports fault: encoder lost") {
      ++reports;
      EXPECT_EQ(e.severity, runtime::Severity::error);
    }
  }
  EXPECT_EQ(reports, 1u) << "on the change, not on every heartbeat";
  EXPECT_EQ(rig.exec.node_state("health"), runtime::NodeState::degraded);
  rig.b_state = NodeState::NODE_OK;
  rig.exec.run_until(from_seconds(4.0));
  EXPECT_EQ(rig.exec.node_state("health"), runtime::NodeState::ok);
}

TEST(HealthMonitor, MissingRequiredNodeIsReportedOnceAfterStaleAfter) {
  Rig rig("{stale_after_s: 1.0, required_nodes: [a, b, c]}");
  rig.exec.run_until(from_seconds(5.0));
  const runtime::Nanos t = rig.event_time("required node 'c' never sent a heartbeat");
  ASSERT_GE(t, 0);
  // Counted from the monitor's first check (one period, 0.1 s, after it starts).
  EXPECT_GT(t, from_seconds(1.0 + 0.1));
  EXPECT_LE(t, from_seconds(1.0 + 0.2) + 1);
  EXPECT_LT(rig.event_time("required node 'a'"), 0);
  std::size_t n = 0;
  for (const auto& e : rig.exec.events()) n += e.text.starts_with("required node");
  EXPECT_EQ(n, 1u);
}

TEST(HealthMonitor, IgnoresItsOwnAndNamelessHeartbeats) {
  Rig rig("{}");
  rig.beat("health", NodeState::NODE_OK, "");
  rig.beat("", NodeState::NODE_OK, "");
  rig.exec.run_until(from_seconds(0.1));
  EXPECT_FALSE(rig.monitor->nodes().contains("health"));
  EXPECT_FALSE(rig.monitor->nodes().contains(""));
}

TEST(HealthMonitor, DeclaresTheTopicsItsReadmeLists) {
  runtime::SimExecutor exec;
  runtime::Context& ctx = exec.make_context({"health", "health_monitor", "", ""});
  HealthMonitorNode node(ctx, HealthMonitorNode::Params{});
  testing::expect_readme_lists_topics(NSTEER_SOURCE_DIR "/components/health_monitor/README.md", ctx.declared());
}

}  // namespace
}  // namespace nsteer::health_monitor
