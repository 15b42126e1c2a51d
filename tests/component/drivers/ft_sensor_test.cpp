// ft_sensor node: logic against a scripted backend in virtual time, then the ati_netft backend
// against the fake Net F/T box over loopback UDP.
#include <nsteer/ft_sensor/ft_sensor_node.hpp>

#include <nsteer/fakes/fake_netft.hpp>
#include <nsteer/ft_sensor/ati_netft_backend.hpp>

#include "support.hpp"

namespace nsteer::ft_sensor {
namespace {

using drivers_test::Capture;
using nsteer::sensing::Wrench;
constexpr runtime::Nanos kMs = 1'000'000;

// Backend whose readings the test scripts.
class ScriptedBackend final : public FtBackend {
 public:
  struct Log {
    int starts = 0, biases = 0, stops = 0;
  };
  explicit ScriptedBackend(Log& log, FtReading next) : next_(std::move(next)), log_(log) {}
  void start(runtime::Nanos) override { ++log_.starts; }
  FtReading read(runtime::Nanos now) override {
    FtReading r = next_;
    r.stamp = now;
    next_.events.clear();
    return r;
  }
  void bias(runtime::Nanos) override { ++log_.biases; }
  void stop() override { ++log_.stops; }
  FtReading next_;

 private:
  Log& log_;
};

FtSensorNode::Params params() {
  FtSensorNode::Params p;
  p.backend = "ati_netft";
  p.rate = 1000.0;
  return p;
}

TEST(FtSensorNode, DeclaresTheDocumentedTopics) {
  runtime::SimExecutor sim({.codecs = &msgs::codecs()});
  ScriptedBackend::Log log;
  auto& ctx = sim.make_context({"ft", "ft_sensor", "ati_netft", ""});
  FtSensorNode node(ctx, params(), std::make_unique<ScriptedBackend>(log, FtReading{}));
  ASSERT_EQ(ctx.declared().size(), 2u);
  EXPECT_EQ(ctx.declared()[0].topic, "sensing/wrench");
  EXPECT_EQ(ctx.declared()[0].qos, runtime::Qos::sensor);
  EXPECT_EQ(ctx.declared()[1].topic, "system/command");
  drivers_test::expect_readme_lists("ft_sensor", ctx.declared());
}

TEST(FtSensorNode, PublishesFreshReadingsAndInvalidOnesWithTheirReason) {
  runtime::SimExecutor sim({.codecs = &msgs::codecs()});
  Capture<Wrench> out(sim, "sensing/wrench", runtime::Qos::sensor);
  ScriptedBackend::Log log;
  FtReading good;
  good.fresh = true;
  good.valid = true;
  good.force = {1.0, -2.0, 3.0};
  good.torque = {0.1, 0.2, -0.3};
  auto backend = std::make_unique<ScriptedBackend>(log, good);
  auto* b = backend.get();
  sim.add<FtSensorNode>({"ft", "ft_sensor", "ati_netft", ""}, params(), std::move(backend));
  sim.run_for(10 * kMs);
  EXPECT_EQ(log.starts, 1);
  EXPECT_EQ(log.biases, 1);  // bias_on_start
  ASSERT_EQ(out.got.size(), 10u);
  EXPECT_TRUE(out.got.back().valid());
  EXPECT_EQ(out.got.back().force().y(), -2.0);
  EXPECT_EQ(out.got.back().torque().z(), -0.3);
  EXPECT_EQ(out.got.back().frame(), "sensor");
  EXPECT_EQ(out.got.back().stamp(), 10 * kMs);
  EXPECT_EQ(sim.node_state("ft"), runtime::NodeState::ok);

  FtReading silent;
  silent.valid = false;
  silent.force = {99.0, 99.0, 99.0};  // must never be passed on
  silent.reason = "no RDT record for 60 ms";
  silent.events = {{runtime::Severity::error, "Net F/T silent"}};
  b->next_ = silent;
  sim.run_for(5 * kMs);
  ASSERT_EQ(out.got.size(), 15u);
  EXPECT_FALSE(out.got.back().valid());
  EXPECT_EQ(out.got.back().reason(), "no RDT record for 60 ms");
  EXPECT_EQ(out.got.back().force().x(), 0.0);
  EXPECT_EQ(sim.node_state("ft"), runtime::NodeState::fault);
  EXPECT_TRUE(drivers_test::has_event(sim, "Net F/T silent"));

  FtReading idle;  // nothing new, nothing wrong: nothing published
  idle.valid = true;
  b->next_ = idle;
  sim.run_for(5 * kMs);
  EXPECT_EQ(out.got.size(), 15u);
  sim.shutdown();
  EXPECT_EQ(log.stops, 1);
}

TEST(FtSensorNode, BiasOnOperatorCommand) {
  runtime::SimExecutor sim({.codecs = &msgs::codecs()});
  ScriptedBackend::Log log;
  auto p = params();
  p.bias_on_start = false;
  sim.add<FtSensorNode>({"ft", "ft_sensor", "ati_netft", ""}, p, std::make_unique<ScriptedBackend>(log, FtReading{}));
  auto& op = sim.make_context({"op", "test", "", ""});
  auto cmd = op.writer<nsteer::system::Command>("system/command", runtime::Qos::operator_command);
  sim.run_for(kMs);
  EXPECT_EQ(log.biases, 0);
  nsteer::system::Command c;
  c.kind(nsteer::system::CommandKind::COMMAND_RESET);
  c.argument("bias");
  c.target_node("someone_else");
  cmd.write(c);
  sim.run_for(kMs);
  EXPECT_EQ(log.biases, 0);
  c.target_node("ft");
  cmd.write(c);
  sim.run_for(kMs);
  EXPECT_EQ(log.biases, 1);
}

TEST(FtSensorNode, ParamsRejectUnknownKeysAndBadRanges) {
  const auto* def = runtime::ComponentRegistry::global().find("ft_sensor");
  ASSERT_NE(def, nullptr);
  {
    runtime::ParamReader r(YAML::Load("{rate_hz: 1000, ati_netft: {host: 127.0.0.1, counts_per_force: 0}}"), "t.yaml", "p");
    EXPECT_THROW(def->load_checked(r, "ati_netft", "t.yaml"), runtime::ConfigError);
  }
  {
    runtime::ParamReader r(YAML::Load("{rate_hz: 1000, ati_netft: {hots: 127.0.0.1}}"), "t.yaml", "p");
    EXPECT_THROW(def->load_checked(r, "ati_netft", "t.yaml"), runtime::ConfigError);
  }
  {
    runtime::ParamReader r(YAML::Load("{}"), "t.yaml", "p");
    EXPECT_THROW(def->load_checked(r, "bogus", "t.yaml"), runtime::ConfigError);  // no such backend
  }
}

TEST(FtSensorAtiNetFt, EndToEndAgainstTheFakeBoxIncludingSilenceAndGarbage) {
  fakes::FakeNetFt box(1000.0);
  box.set_counts({2000, 0, -4000, 0, 0, 500});
  runtime::SimExecutor sim({.codecs = &msgs::codecs()});
  Capture<Wrench> out(sim, "sensing/wrench", runtime::Qos::sensor);
  auto p = params();
  p.host = "127.0.0.1";
  p.port = box.port();
  p.counts_per_force = 1000.0;
  p.counts_per_torque = 1000.0;
  p.silence_timeout = 0.03;
  p.restart_period = 0.05;
  p.bias_on_start = false;
  sim.add<FtSensorNode>({"ft", "ft_sensor", "ati_netft", ""}, p);
  ASSERT_TRUE(drivers_test::run_realtime_until(sim, [&] { return !out.got.empty() && out.got.back().valid(); }));
  EXPECT_DOUBLE_EQ(out.got.back().force().x(), 2.0);
  EXPECT_DOUBLE_EQ(out.got.back().force().z(), -4.0);
  EXPECT_DOUBLE_EQ(out.got.back().torque().z(), 0.5);

  box.send_raw(std::vector<std::uint8_t>(12, 0xEE));
  box.set_silent(true);
  ASSERT_TRUE(drivers_test::run_realtime_until(sim, [&] { return !out.got.back().valid(); }));
  EXPECT_NE(out.got.back().reason().find("no RDT record"), std::string::npos);
  EXPECT_TRUE(drivers_test::has_event(sim, "malformed RDT datagram"));
  EXPECT_TRUE(drivers_test::has_event(sim, "Net F/T silent"));
  for (const auto& w : out.got) {
    if (w.valid()) {
      EXPECT_DOUBLE_EQ(w.force().x(), 2.0);  // no value from the garbled datagram
    }
  }
  box.set_silent(false);
  ASSERT_TRUE(drivers_test::run_realtime_until(sim, [&] { return out.got.back().valid(); }));
  EXPECT_TRUE(drivers_test::has_event(sim, "RDT stream resumed"));
  sim.shutdown();
  EXPECT_TRUE(drivers_test::run_realtime_until(sim, [&] { return !box.streaming(); }, 500 * kMs));
}

}  // namespace
}  // namespace nsteer::ft_sensor
