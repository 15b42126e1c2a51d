// The console node's logic in virtual time (SimExecutor, CDR round trip): what it reads, what
// the state document says, how commands reach system/command, and its configuration checks.
#include <nsteer/console/console_node.hpp>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/sim_executor.hpp>

namespace nsteer::console {
namespace {

using nlohmann::json;
using nsteer::system::CommandKind;
using runtime::from_seconds;
using runtime::Nanos;

constexpr Nanos kMs = 1'000'000;
constexpr Nanos kSnapshot = 50 * kMs;  // 1 / state_rate_hz (20 Hz): control/status and estimation/needle are polled then

runtime::SimExecutor make_sim() { return runtime::SimExecutor({.seed = 1, .codecs = &nsteer::msgs::codecs()}); }

ConsoleNode::Params test_params() {
  ConsoleNode::Params p;
  p.port = 0;
  return p;
}

ConsoleNode::Params load(const std::string& yaml) {
  runtime::ParamReader r(YAML::Load(yaml), "test.yaml", "params");
  auto p = ConsoleNode::Params::load(r, "");
  r.finish();
  return p;
}

// A context with no node: injects the console's inputs and records system/command.
struct Rig {
  runtime::SimExecutor sim = make_sim();
  ConsoleNode* console = nullptr;
  runtime::Context* probe = nullptr;
  runtime::Writer<nsteer::control::ControllerStatus> status;
  runtime::Writer<nsteer::system::Heartbeat> heartbeat;
  runtime::Writer<nsteer::sensing::Wrench> wrench;
  runtime::Writer<nsteer::imaging::UsImage> image;
  runtime::Writer<nsteer::imaging::Target> target;
  runtime::Writer<nsteer::estimation::NeedleEstimate> estimate;
  runtime::Writer<nsteer::system::Event> event;
  std::vector<nsteer::system::Command> commands;

  explicit Rig(ConsoleNode::Params p = test_params()) {
    console = &sim.add<ConsoleNode>({"console", "console", "", "test"}, p);
    probe = &sim.make_context({"probe", "test", "", "test"});
    status = probe->writer<nsteer::control::ControllerStatus>("control/status", runtime::Qos::state);
    heartbeat = probe->writer<nsteer::system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat);
    wrench = probe->writer<nsteer::sensing::Wrench>("sensing/wrench", runtime::Qos::sensor);
    image = probe->writer<nsteer::imaging::UsImage>("imaging/us_image", runtime::Qos::image);
    target = probe->writer<nsteer::imaging::Target>("imaging/target", runtime::Qos::state);
    estimate = probe->writer<nsteer::estimation::NeedleEstimate>("estimation/needle", runtime::Qos::state);
    event = probe->writer<nsteer::system::Event>("system/event", runtime::Qos::event);
    probe->subscribe<nsteer::system::Command>("system/command", runtime::Qos::operator_command,
                                              [this](const nsteer::system::Command& c) { commands.push_back(c); });
  }

  json state() {
    // The node publishes its snapshot at state_rate; the model is what it serializes.
    return json::parse(console->model().state_json(sim.now(), false, 0, 0));
  }

  GateResult submit(const std::string& body, const std::string& auth = {}) {
    CommandRequest r;
    r.body = body;
    r.content_type = "application/json";
    r.authorization = auth;
    r.host = "127.0.0.1:8080";
    r.remote = "127.0.0.1:40000";
    return console->gate().check_and_submit(r);
  }

  void beat(const std::string& node, nsteer::system::NodeState state = nsteer::system::NodeState::NODE_OK) {
    nsteer::system::Heartbeat h;
    h.stamp(sim.now());
    h.node(node);
    h.component_name("comp_" + node);
    h.host("host_" + node);
    h.state(state);
    heartbeat.write(h);
  }
};

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ConsoleNode, DeclaresExactlyTheTopicsItsReadmeLists) {
  const char* src = std::getenv("NSTEER_SOURCE_DIR");
  ASSERT_NE(src, nullptr) << "NSTEER_SOURCE_DIR is set by ctest";
  const std::string readme = read_file(std::string(src) + "/components/console/README.md");
  ASSERT_FALSE(readme.empty());
  // Rows of the topics table: | `topic` | type | read/write | rate | QoS |
  const std::regex row(R"(\|\s*`([a-z_]+/[a-z_]+)`\s*\|[^|]*\|\s*(read|write)\s*\|[^|]*\|\s*([a-z_]+)\s*\|)");
  std::set<std::string> documented;
  for (auto it = std::sregex_iterator(readme.begin(), readme.end(), row); it != std::sregex_iterator(); ++it) {
    documented.insert((*it)[1].str() + " " + (*it)[2].str() + " " + (*it)[3].str());
  }
  runtime::SimExecutor sim;
  runtime::Context& ctx = sim.make_context({"console", "console", "", "test"});
  ConsoleNode node(ctx, test_params());
  std::set<std::string> declared;
  for (const auto& d : ctx.declared()) {
    declared.insert(d.topic + " " + (d.direction == runtime::Direction::read ? "read" : "write") + " " +
                    std::string(runtime::to_string(d.qos)));
  }
  EXPECT_EQ(declared, documented);
  EXPECT_EQ(declared.size(), 8u);
}

TEST(ConsoleNode, StateShowsPhaseTasksAndDistanceToTarget) {
  Rig rig;
  nsteer::control::ControllerStatus s;
  s.phase(nsteer::control::Phase::PHASE_INSERT);
  s.reason("inserting");
  s.z_t(0.031);
  s.lateral_distance(0.0012);
  s.task_names({"e1_tip_velocity", "e2_theta"});
  s.task_values({0.002, 0.04});
  rig.status.write(s);
  nsteer::imaging::Target t;
  t.valid(true);
  t.p_0_target().x(0.05);
  t.p_0_target().y(0.01);
  rig.target.write(t);
  nsteer::estimation::NeedleEstimate e;
  e.valid(true);
  e.p_0_tip().x(0.02);
  e.p_0_tip().y(0.05);
  rig.estimate.write(e);
  rig.sim.run_for(kSnapshot - kMs);
  EXPECT_TRUE(rig.state()["status"].is_null()) << "status is polled at the snapshot, not taken on arrival";
  rig.sim.run_for(kMs);
  const json st = rig.state();
  EXPECT_EQ(st["status"]["phase"], "INSERT");
  EXPECT_EQ(st["status"]["reason"], "inserting");
  EXPECT_DOUBLE_EQ(st["status"]["z_t"].get<double>(), 0.031);
  ASSERT_EQ(st["status"]["tasks"].size(), 2u);
  EXPECT_EQ(st["status"]["tasks"][1][0], "e2_theta");
  EXPECT_DOUBLE_EQ(st["status"]["tasks"][1][1].get<double>(), 0.04);
  // |(0.05, 0.01, 0) − (0.02, 0.05, 0)| = 0.05 (a 3-4-5 triangle).
  EXPECT_NEAR(st["estimate"]["distance_to_target"].get<double>(), 0.05, 1e-12);

  t.valid(false);  // lost: no distance, not a stale guess
  rig.target.write(t);
  rig.sim.run_for(kSnapshot);
  EXPECT_TRUE(rig.state()["estimate"]["distance_to_target"].is_null());

  // A status without a target (lateral_distance = -1, z_t = θ = σ = 0): its target fields are null.
  s.z_t(0.0);
  s.lateral_distance(-1.0);
  rig.status.write(s);
  rig.sim.run_for(kSnapshot);
  const json none = rig.state();
  for (const char* f : {"z_t", "theta", "sigma", "lateral_distance"}) EXPECT_TRUE(none["status"][f].is_null()) << f;
  EXPECT_FALSE(none["status"]["depth"].is_null());
}

TEST(ConsoleNode, NodeIsStaleExactlyAfterStaleAfterWithoutHeartbeat) {
  Rig rig;  // stale_after 1.5 s
  rig.beat("tracker");
  rig.beat("controller", nsteer::system::NodeState::NODE_FAULT);
  rig.sim.run_until(from_seconds(1.0));
  rig.beat("controller", nsteer::system::NodeState::NODE_FAULT);
  rig.sim.run_until(from_seconds(1.49));
  auto rows = rig.state()["health"];
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["node"], "controller");
  EXPECT_EQ(rows[0]["state"], "fault");
  EXPECT_EQ(rows[0]["host"], "host_controller");
  EXPECT_FALSE(rows[1]["stale"].get<bool>());
  rig.sim.run_until(from_seconds(1.51));
  rows = rig.state()["health"];
  EXPECT_TRUE(rows[1]["stale"].get<bool>()) << "tracker: last beat at 0 s";
  EXPECT_FALSE(rows[0]["stale"].get<bool>()) << "controller: last beat at 1 s";
  EXPECT_NEAR(rows[1]["last_seen_s"].get<double>(), 1.51, 1e-9);
}

TEST(ConsoleNode, HeartbeatRateIsMeasured) {
  Rig rig;
  for (int i = 0; i < 10; ++i) {
    rig.beat("imager");
    rig.sim.run_for(500 * kMs);
  }
  EXPECT_NEAR(rig.state()["health"][0]["rate_hz"].get<double>(), 2.0, 1e-9);
}

TEST(ConsoleNode, LateralForcePlotIsTheMeanMagnitudePerBin) {
  Rig rig;  // plot every 100 ms
  for (int i = 0; i < 50; ++i) {  // 500 Hz for 100 ms: (3, 4) mN and (6, 8) mN alternating
    nsteer::sensing::Wrench w;
    w.valid(true);
    w.force().x(i % 2 ? 0.003 : 0.006);
    w.force().y(i % 2 ? 0.004 : 0.008);
    rig.wrench.write(w);
    rig.sim.run_for(2 * kMs);
  }
  nsteer::sensing::Wrench bad;  // invalid samples are not plotted
  bad.valid(false);
  bad.force().x(100.0);
  rig.wrench.write(bad);
  rig.sim.run_for(kMs);
  const auto series = rig.console->model().f_lat_series();
  ASSERT_FALSE(series.empty());
  EXPECT_NEAR(series.front().value, 0.0075, 1e-12);  // mean of 5 mN and 10 mN
}

// lateral_force_source: status — the plot from control/status.f_lat, and no sensing/wrench
// subscription at all (1 kHz over DDS is most of the console's cost).
TEST(ConsoleNode, LateralForcePlotFromControllerStatusWithoutWrench) {
  ConsoleNode::Params p = load("{lateral_force_source: status}");
  EXPECT_TRUE(p.force_from_status);
  p.port = 0;
  {
    runtime::SimExecutor sim;
    runtime::Context& ctx = sim.make_context({"console", "console", "", "test"});
    ConsoleNode node(ctx, p);
    for (const auto& d : ctx.declared()) EXPECT_NE(d.topic, "sensing/wrench");
    EXPECT_EQ(ctx.declared().size(), 7u);
  }
  Rig rig(p);
  for (int i = 0; i < 12; ++i) {  // 125 Hz for 96 ms: 5 mN and 10 mN alternating
    nsteer::control::ControllerStatus s;
    s.f_lat(i % 2 ? 0.005 : 0.010);
    rig.status.write(s);
    nsteer::sensing::Wrench w;  // not read
    w.valid(true);
    w.force().x(1.0);
    rig.wrench.write(w);
    rig.sim.run_for(8 * kMs);
  }
  rig.sim.run_for(10 * kMs);
  const auto series = rig.console->model().f_lat_series();
  ASSERT_FALSE(series.empty());
  // control/status is polled at each snapshot (50 ms), the plot point made after the poll: the
  // first bin (to 100 ms) holds the samples taken at 50 ms (written at 48 ms: 10 mN) and 100 ms
  // (88 ms: 5 mN). The plot shows the status as sampled at state_rate_hz.
  EXPECT_NEAR(series.front().value, 0.0075, 1e-12);
  EXPECT_EQ(rig.state()["series"]["f_lat_source"], "control/status");
  EXPECT_TRUE(rig.state()["wrench"].is_null());
  EXPECT_THROW(load("{lateral_force_source: both}"), runtime::ConfigError);
}

nsteer::imaging::UsImage image_at(std::uint32_t seq, Nanos stamp) {
  nsteer::imaging::UsImage m;
  m.seq(seq);
  m.stamp(stamp);
  m.width(2);
  m.height(2);
  m.encoding(nsteer::imaging::PixelEncoding::ENCODING_MONO8);
  m.data(std::vector<std::uint8_t>(4, static_cast<std::uint8_t>(seq)));
  return m;
}

nsteer::imaging::Target target_at(std::uint32_t seq, Nanos stamp) {
  nsteer::imaging::Target t;
  t.seq(seq);
  t.stamp(stamp);
  t.valid(true);
  t.center_px().u(10.0 + seq);
  return t;
}

// The overlay is drawn over the frame it was found in (Target.stamp == UsImage.stamp), not over
// the newest frame; when no kept frame matches, the state says by how much they differ.
TEST(ConsoleModel, OverlayIsPairedWithTheFrameWhoseStampItCarries) {
  ConsoleModel m(ModelOptions{});  // 8 frames kept, 0.5 s lag at most
  const Nanos T = 110 * kMs;       // imaging period
  const Nanos t0 = 1'000 * kMs;
  auto shown = [&] { return json::parse(m.state_json(t0 + 10 * T, false, 0, 0)); };

  EXPECT_TRUE(shown()["image"].is_null());
  ASSERT_TRUE(m.on_image(image_at(0, t0), t0 + 10 * kMs, nullptr));
  EXPECT_EQ(shown()["image"]["seq"], 0) << "no target: the newest frame";
  EXPECT_TRUE(shown()["target"].is_null());

  // The tracker is one frame behind: frame 1 is newest, the target of frame 0 just came.
  ASSERT_TRUE(m.on_image(image_at(1, t0 + T), t0 + T + 10 * kMs, nullptr));
  m.on_target(target_at(0, t0), t0 + T + 20 * kMs);
  json s = shown();
  EXPECT_EQ(s["image"]["seq"], 0) << "the frame the target was found in";
  EXPECT_EQ(s["image"]["newest_seq"], 1);
  EXPECT_EQ(s["target"]["seq"], 0);
  EXPECT_TRUE(s["target"]["same_frame"].get<bool>());
  EXPECT_EQ(s["target"]["frame_offset_s"].get<double>(), 0.0);
  EXPECT_EQ(m.frame()->seq, 0u);
  EXPECT_EQ(m.frames().size(), 2u);

  // A target that arrives before its frame is kept until the frame comes.
  m.on_target(target_at(2, t0 + 2 * T), t0 + 2 * T + 5 * kMs);
  EXPECT_EQ(shown()["image"]["seq"], 0) << "target 2's frame not here yet: still the last pair";
  ASSERT_TRUE(m.on_image(image_at(2, t0 + 2 * T), t0 + 2 * T + 10 * kMs, nullptr));
  s = shown();
  EXPECT_EQ(s["image"]["seq"], 2);
  EXPECT_EQ(s["target"]["seq"], 2);
  EXPECT_TRUE(s["target"]["same_frame"].get<bool>());

  // The tracker stops: frames 3..6 (up to 4T = 0.44 s newer) still show the last pair, frame 7
  // (0.55 s newer) is shown with the old target, which then says it is 550 ms older.
  for (std::uint32_t k = 3; k <= 6; ++k) {
    ASSERT_TRUE(m.on_image(image_at(k, t0 + k * T), t0 + k * T + 10 * kMs, nullptr));
    EXPECT_EQ(shown()["image"]["seq"], 2) << "frame " << k;
  }
  ASSERT_TRUE(m.on_image(image_at(7, t0 + 7 * T), t0 + 7 * T + 10 * kMs, nullptr));
  s = shown();
  EXPECT_EQ(s["image"]["seq"], 7);
  EXPECT_EQ(s["target"]["seq"], 2);
  EXPECT_FALSE(s["target"]["same_frame"].get<bool>());
  EXPECT_NEAR(s["target"]["frame_offset_s"].get<double>(), -0.55, 1e-12);
  EXPECT_EQ(s["target"]["latest_seq"], 2);

  // Only the last 8 frames are kept; the tracker resumes on frame 8.
  ASSERT_TRUE(m.on_image(image_at(8, t0 + 8 * T), t0 + 8 * T + 10 * kMs, nullptr));
  EXPECT_EQ(m.frames().size(), 8u);
  EXPECT_EQ(m.frames().front()->seq, 1u);
  m.on_target(target_at(8, t0 + 8 * T), t0 + 8 * T + 30 * kMs);
  s = shown();
  EXPECT_EQ(s["image"]["seq"], 8);
  EXPECT_TRUE(s["target"]["same_frame"].get<bool>());
  EXPECT_EQ(s["target"]["center_px"][0], 18.0) << "the target of that frame, not an older one";
}

TEST(ConsoleNode, ImageWithWrongSizeIsNotShownAndReported) {
  Rig rig;
  nsteer::imaging::UsImage m;
  m.width(4);
  m.height(3);
  m.encoding(nsteer::imaging::PixelEncoding::ENCODING_MONO8);
  m.data(std::vector<std::uint8_t>(11, 0));
  rig.image.write(m);
  rig.sim.run_for(10 * kMs);
  EXPECT_EQ(rig.console->model().frame(), nullptr);
  bool reported = false;
  for (const auto& e : rig.sim.events()) reported |= e.text.find("11 bytes") != std::string::npos;
  EXPECT_TRUE(reported);

  m.encoding(nsteer::imaging::PixelEncoding::ENCODING_MONO16);  // 16 bit: high byte shown
  std::vector<std::uint8_t> data(24);
  for (std::size_t i = 0; i < 12; ++i) {
    data[2 * i] = 0xff;
    data[2 * i + 1] = static_cast<std::uint8_t>(i);
  }
  m.data(data);
  rig.image.write(m);
  rig.sim.run_for(10 * kMs);
  ASSERT_NE(rig.console->model().frame(), nullptr);
  EXPECT_EQ(rig.console->model().frame()->mono8[5], 5);
}

TEST(ConsoleNode, StopReachesSystemCommandWithinOneDrainPeriodAndIsLogged) {
  Rig rig;
  rig.sim.run_for(kMs);
  ASSERT_EQ(rig.submit(R"({"command":"STOP"})").status, 202);
  // No input at all: the drain timer sends it.
  rig.sim.run_for(ConsoleNode::kDrainPeriod);
  ASSERT_EQ(rig.commands.size(), 1u);
  EXPECT_EQ(rig.commands[0].kind(), CommandKind::COMMAND_STOP);
  EXPECT_EQ(rig.commands[0].origin(), "console 127.0.0.1:40000");
  EXPECT_LE(rig.commands[0].stamp(), ConsoleNode::kDrainPeriod + kMs);
  bool logged = false;
  for (const auto& e : rig.sim.events()) {
    logged |= e.text == "operator command STOP from console 127.0.0.1:40000" && e.severity == runtime::Severity::warn;
  }
  EXPECT_TRUE(logged);
}

TEST(ConsoleNode, StopLeavesWithTheNextSampleTaken) {
  Rig rig;
  rig.sim.run_for(kMs);
  const Nanos submitted = rig.sim.now();
  ASSERT_EQ(rig.submit(R"({"command":"STOP"})").status, 202);
  rig.sim.run_for(2 * kMs);
  EXPECT_TRUE(rig.commands.empty()) << "nothing came in, the drain timer is not due";
  nsteer::imaging::Target t;  // the tracker's next target (control/status is polled: it drains nothing)
  rig.target.write(t);
  rig.sim.run_for(kMs);
  ASSERT_EQ(rig.commands.size(), 1u);
  EXPECT_EQ(rig.commands[0].kind(), CommandKind::COMMAND_STOP);
  EXPECT_LE(rig.commands[0].stamp() - submitted, 4 * kMs) << "well before the drain timer (25 ms)";
}

TEST(ConsoleNode, StopSupersedesCommandsQueuedBeforeIt) {
  Rig rig;
  rig.sim.run_for(kMs);
  ASSERT_EQ(rig.submit(R"({"command":"START"})").status, 202);
  ASSERT_EQ(rig.submit(R"({"command":"STOP"})").status, 202);
  ASSERT_EQ(rig.submit(R"({"command":"RECORD_START","argument":"run_1"})").status, 202);
  rig.sim.run_for(ConsoleNode::kDrainPeriod + kMs);
  ASSERT_EQ(rig.commands.size(), 2u);
  EXPECT_EQ(rig.commands[0].kind(), CommandKind::COMMAND_STOP);
  EXPECT_EQ(rig.commands[1].kind(), CommandKind::COMMAND_RECORD_START);
  EXPECT_EQ(rig.commands[1].argument(), "run_1");
  bool dropped = false;
  for (const auto& e : rig.sim.events()) dropped |= e.text.find("START from console 127.0.0.1:40000 dropped") != std::string::npos;
  EXPECT_TRUE(dropped);
}

TEST(ConsoleNode, BadRequestsNeverReachTheController) {
  Rig rig;
  rig.sim.run_for(kMs);
  EXPECT_EQ(rig.submit("not json").status, 400);
  EXPECT_EQ(rig.submit("[1,2]").status, 400);
  EXPECT_EQ(rig.submit(R"({"command":"LAUNCH"})").status, 400);
  EXPECT_EQ(rig.submit(R"({"command":"stop"})").status, 400) << "names are exact";
  EXPECT_EQ(rig.submit(R"({"command":5})").status, 400);
  EXPECT_EQ(rig.submit(R"({"command":"STOP","extra":"x"})").status, 400);
  EXPECT_EQ(rig.submit(R"({"command":"START","argument":"x"})").status, 400);
  EXPECT_EQ(rig.submit(R"({"command":"RECORD_START","argument":"../etc"})").status, 400);
  EXPECT_EQ(rig.submit(R"({})").status, 400);
  CommandRequest form;
  form.body = "command=STOP";
  form.content_type = "application/x-www-form-urlencoded";
  EXPECT_EQ(rig.console->gate().check_and_submit(form).status, 415);
  CommandRequest cross;
  cross.body = R"({"command":"START"})";
  cross.content_type = "application/json";
  cross.origin = "http://evil.example";
  cross.host = "127.0.0.1:8080";
  EXPECT_EQ(rig.console->gate().check_and_submit(cross).status, 403);
  rig.sim.run_for(from_seconds(1.1));
  EXPECT_TRUE(rig.commands.empty());
  EXPECT_EQ(rig.console->gate().refused(), 11u);
  bool reported = false;
  for (const auto& e : rig.sim.events()) reported |= e.text.find("console refused a command") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(ConsoleNode, TokenIsNeededForEveryCommandWhenSet) {
  auto p = test_params();
  p.token = "s3cret-token-0123";
  Rig rig(p);
  rig.sim.run_for(kMs);
  EXPECT_EQ(rig.submit(R"({"command":"STOP"})").status, 401);
  EXPECT_EQ(rig.submit(R"({"command":"STOP"})", "Bearer wrong").status, 403);
  EXPECT_EQ(rig.submit(R"({"command":"STOP"})", "Bearer s3cret-token-012").status, 403) << "a prefix is not the token";
  EXPECT_EQ(rig.submit(R"({"command":"STOP"})", "s3cret-token-0123").status, 403) << "needs the Bearer scheme";
  rig.sim.run_for(ConsoleNode::kDrainPeriod + kMs);
  EXPECT_TRUE(rig.commands.empty());
  EXPECT_EQ(rig.submit(R"({"command":"STOP"})", "Bearer s3cret-token-0123").status, 202);
  rig.sim.run_for(ConsoleNode::kDrainPeriod + kMs);
  EXPECT_EQ(rig.commands.size(), 1u);
}

TEST(ConsoleNode, NonStopCommandsAreRateLimitedButStopNever) {
  auto p = test_params();
  p.command_rate = 5.0;
  Rig rig(p);
  int accepted = 0, limited = 0;
  for (int i = 0; i < 12; ++i) {
    const int s = rig.submit(R"({"command":"RESET"})").status;
    accepted += s == 202;
    limited += s == 429;
  }
  EXPECT_EQ(accepted, 5);
  EXPECT_EQ(limited, 7);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(rig.submit(R"({"command":"STOP"})").status, 202);
  rig.sim.run_for(ConsoleNode::kDrainPeriod + kMs);
  ASSERT_EQ(rig.commands.size(), 1u) << "STOPs before one drain are one STOP; the RESETs were superseded";
  EXPECT_EQ(rig.commands[0].kind(), CommandKind::COMMAND_STOP);
}

TEST(ConsoleNode, EventsAreLoggedWithIds) {
  Rig rig;
  for (int i = 0; i < 3; ++i) {
    nsteer::system::Event e;
    e.severity(nsteer::common::Severity::SEVERITY_WARN);
    e.node("tracker");
    e.text("lost " + std::to_string(i) + " \xff");  // invalid UTF-8 must not break the JSON
    rig.event.write(e);
  }
  rig.sim.run_for(100 * kMs);
  EXPECT_EQ(rig.console->model().last_event_id(), 3u);
  const std::string doc = events_to_json(rig.console->model().events(), 1, 3);
  const json j = json::parse(doc);
  ASSERT_EQ(j["events"].size(), 2u);
  EXPECT_EQ(j["events"][0]["id"], 2);
  EXPECT_EQ(j["events"][0]["severity"], "warn");
  EXPECT_NO_THROW(json::parse(rig.console->model().state_json(rig.sim.now(), false, 0, 0)));
}

TEST(ConsoleParams, NonLoopbackNeedsAllowRemoteAndAToken) {
  EXPECT_EQ(load("{}").bind_address, "127.0.0.1");
  EXPECT_NO_THROW(load("{bind_address: '::1'}"));
  try {
    load("{bind_address: 0.0.0.0}");
    FAIL() << "0.0.0.0 without allow_remote";
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bind_address"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("allow_remote"), std::string::npos) << e.what();
  }
  try {
    load("{bind_address: 0.0.0.0, allow_remote: true, token: short}");
    FAIL() << "short token";
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("token"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load("{bind_address: lab-pc, allow_remote: true, token: 0123456789abcdef}"), runtime::ConfigError);
  EXPECT_EQ(load("{bind_address: 0.0.0.0, allow_remote: true, token: 0123456789abcdef}").token, "0123456789abcdef");
  EXPECT_THROW(load("{port: 70000}"), runtime::ConfigError);
  EXPECT_THROW(load("{max_clients: 0}"), runtime::ConfigError);
  EXPECT_THROW(load("{token: a, token_file: b}"), runtime::ConfigError);
  EXPECT_THROW(load("{token_file: /nonexistent/token}"), runtime::ConfigError);
  EXPECT_THROW(load("{colour: red}"), runtime::ConfigError) << "unknown key";
}

TEST(ConsoleParams, TokenFileIsReadAndTrimmed) {
  const std::string path = ::testing::TempDir() + "console_token.txt";
  std::ofstream(path) << "  abcdefghijklmnop-42 \n";
  EXPECT_EQ(load("{token_file: '" + path + "'}").token, "abcdefghijklmnop-42");
  std::ofstream(path) << "\n";
  EXPECT_THROW(load("{token_file: '" + path + "'}"), runtime::ConfigError);
}

TEST(ConsoleParams, IsLoopback) {
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("127.3.2.1"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_TRUE(is_loopback("localhost"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_FALSE(is_loopback("128.0.0.1"));
  EXPECT_FALSE(is_loopback("192.168.1.10"));
  EXPECT_FALSE(is_loopback("::"));
  EXPECT_FALSE(is_loopback("localhost.evil"));
}

TEST(CommandGate, ConstantTimeCompare) {
  EXPECT_TRUE(equal_constant_time("abc", "abc"));
  EXPECT_FALSE(equal_constant_time("abc", "abd"));
  EXPECT_FALSE(equal_constant_time("abc", "ab"));
  EXPECT_FALSE(equal_constant_time("", "a"));
  EXPECT_TRUE(equal_constant_time("", ""));
  for (const char* n : {"START", "STOP", "RETRACT", "RESET", "RECORD_START", "RECORD_STOP"}) {
    ASSERT_TRUE(command_from_name(n).has_value()) << n;
    EXPECT_EQ(command_name(*command_from_name(n)), n);
  }
}

}  // namespace
}  // namespace nsteer::console
