#include <nsteer/console/console_node.hpp>

#include <arpa/inet.h>

#include <fstream>
#include <sstream>

#include <nsteer/runtime/component.hpp>

#include "control.h"
#include "estimation.h"
#include "imaging.h"
#include "sensing.h"

namespace nsteer::console {

using runtime::Nanos;
using runtime::Qos;
using runtime::Range;
using runtime::Severity;

namespace {

constexpr runtime::Nanos kRefusalPeriod = 1'000'000'000;  // refused requests are reported once a second
constexpr std::size_t kRefusalEventsPerPeriod = 5;
constexpr std::size_t kMinRemoteTokenLength = 16;

std::string trim(std::string s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

}  // namespace

bool is_loopback(const std::string& address) {
  if (address == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

ConsoleNode::Params ConsoleNode::Params::load(runtime::ParamReader& r, std::string_view /*backend*/) {
  Params p;
  p.bind_address = r.optional<std::string>("bind_address", p.bind_address, "",
                                           "IP address to listen on; anything but loopback needs allow_remote and a token");
  p.port = r.optional("port", p.port, "", "TCP port; 0 picks a free one", Range{0, 65535});
  p.free_port_if_in_use = r.choice("port_in_use", "error", {"error", "free_port"},
                                   "when `port` is taken: error (a ConfigError) or free_port (listen on any "
                                   "free port, reported in an event)") == "free_port";
  p.allow_remote = r.optional("allow_remote", p.allow_remote, "",
                              "allow listening on a non-loopback address (lab network); needs a token");
  const std::string token = r.optional<std::string>("token", "", "", "secret every command must carry; prefer token_file");
  const std::string token_file = r.optional<std::string>("token_file", "", "", "file holding the token (first line)");
  p.force_from_status = r.choice("lateral_force_source", "wrench", {"wrench", "status"},
                                 "lateral-force plot from sensing/wrench (every sample, ~1 kHz) or from "
                                 "control/status.f_lat (125 Hz, the controller's |f_lat|; no wrench subscription)") ==
                        "status";
  p.stale_after = r.optional("stale_after_s", p.stale_after, "s", "a node without a heartbeat for this long is stale",
                             Range{0.1, 60.0});
  p.state_rate = r.optional("state_rate_hz", p.state_rate, "Hz", "state snapshot rate for the page", Range{1.0, 100.0});
  p.plot_window = r.optional("plot_window_s", p.plot_window, "s", "time span of the plots", Range{1.0, 600.0});
  p.plot_rate = r.optional("plot_rate_hz", p.plot_rate, "Hz", "points per second in the plots", Range{0.5, 50.0});
  p.max_clients = r.optional("max_clients", p.max_clients, "", "viewers served at once; more get 503", Range{1, 64});
  p.max_body_bytes = r.optional("max_body_bytes", p.max_body_bytes, "B", "longest command body; longer get 413",
                                Range{64, 65536});
  p.command_rate = r.optional("command_rate_hz", p.command_rate, "Hz",
                              "non-STOP commands accepted per second; more get 429", Range{1.0, 100.0});
  p.jpeg_quality = r.optional("jpeg_quality", p.jpeg_quality, "", "JPEG quality of the image stream", Range{10, 100});
  p.web_root = r.optional<std::string>("web_root", "", "", "serve the page from this folder (development)");

  if (!token.empty() && !token_file.empty()) r.fail("token_file", "give either token or token_file, not both");
  p.token = token;
  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in) r.fail("token_file", "cannot read '" + token_file + "'");
    std::string line;
    std::getline(in, line);
    p.token = trim(line);
    if (p.token.empty()) r.fail("token_file", "'" + token_file + "' holds no token");
  }
  if (p.token.find_first_of(" \t\r\n") != std::string::npos) r.fail("token", "token must not contain whitespace");
  if (!is_loopback(p.bind_address)) {
    in_addr v4{};
    in6_addr v6{};
    if (inet_pton(AF_INET, p.bind_address.c_str(), &v4) != 1 && inet_pton(AF_INET6, p.bind_address.c_str(), &v6) != 1) {
      r.fail("bind_address", "'" + p.bind_address + "' is not an IP address (or 'localhost')");
    }
    if (!p.allow_remote) {
      r.fail("bind_address", "'" + p.bind_address + "' is not loopback: set allow_remote: true and a token to listen there");
    }
    if (p.token.size() < kMinRemoteTokenLength) {
      r.fail(token_file.empty() ? "token" : "token_file",
             "listening on '" + p.bind_address + "' needs a token of at least " + std::to_string(kMinRemoteTokenLength) +
                 " characters");
    }
  }
  return p;
}

ConsoleNode::ConsoleNode(runtime::Context& ctx, const Params& params)
    : ctx_(ctx),
      params_(params),
      model_(ModelOptions{params.stale_after, params.plot_window, 1.0 / params.plot_rate, 200, 8, 0.5,
                          params.force_from_status}),
      gate_(GateOptions{params.token, 16, params.command_rate}) {
  using namespace nsteer;
  ctx.subscribe<imaging::UsImage>("imaging/us_image", Qos::image, [this](const imaging::UsImage& m) {
    std::string why;
    drain_commands();
    if (!model_.on_image(m, ctx_.now(), &why)) {
      // One event for the first bad frame and then every 100th: a broken imager must not flood the log.
      if (bad_images_++ % 100 == 0) {
        ctx_.event(Severity::warn, "image seq " + std::to_string(m.seq()) + " not shown: " + why + " (" +
                                       std::to_string(bad_images_) + " so far)");
      }
    }
  });
  // The 125 Hz / 20 Hz / 9 Hz state topics are read best effort (class `sensor`: keep last 1,
  // volatile), which a reliable `state` writer serves too: the console is a display that shows
  // the newest value, so it sends no ACKNACKs and its writers send it no heartbeats (README.md,
  // "Measured": the reliable readers' ACKNACKs were a third of its DDS event thread).
  ctx.subscribe<imaging::Target>("imaging/target", Qos::sensor,
                                 [this](const imaging::Target& m) {
                                   model_.on_target(m, ctx_.now());
                                   drain_commands();
                                 });
  // control/status (125 Hz) and estimation/needle (20 Hz) only feed the page, which shows their
  // newest value: polled (Context::poll) when the snapshot is made, at state_rate_hz, instead of
  // a wake-up of this thread per sample (README.md, "Measured"). imaging/target stays a
  // subscription: every target is kept to draw it over its own frame.
  status_in_ = ctx.poll<control::ControllerStatus>("control/status", Qos::sensor);
  estimate_in_ = ctx.poll<estimation::NeedleEstimate>("estimation/needle", Qos::sensor);
  if (!params_.force_from_status) {
    ctx.subscribe<sensing::Wrench>("sensing/wrench", Qos::sensor,
                                   [this](const sensing::Wrench& m) {
                                     model_.on_wrench(m, ctx_.now());
                                     drain_commands();
                                   });
  }
  ctx.subscribe<system::Heartbeat>("system/heartbeat", Qos::heartbeat,
                                   [this](const system::Heartbeat& m) {
                                     model_.on_heartbeat(m, ctx_.now());
                                     drain_commands();
                                   });
  ctx.subscribe<system::Event>("system/event", Qos::event, [this](const system::Event& m) { model_.on_event(m); });
  command_out_ = ctx.writer<system::Command>("system/command", Qos::operator_command);

  // One timer does the page's work at state_rate_hz: take the polled inputs, send the queued
  // commands, add the plot points when due, publish the snapshot. Commands also leave after
  // every sample the node takes (images, targets, heartbeats). A timer of their own (every
  // kDrainPeriod) only when snapshots are rarer than that, and one for the plots only when
  // their period is not a whole number of snapshot periods: every timer is a wake-up, and
  // wake-ups are most of this node's cost (README.md, "Measured").
  const Nanos snapshot_period = runtime::from_seconds(1.0 / params_.state_rate);
  const Nanos plot_period = runtime::from_seconds(1.0 / params_.plot_rate);
  plots_per_snapshot_ = plot_period % snapshot_period == 0 ? static_cast<int>(plot_period / snapshot_period) : 0;
  ctx.every(snapshot_period, [this] {
    take_polled();
    drain_commands();
    if (plots_per_snapshot_ > 0 && ++snapshots_since_plot_ == plots_per_snapshot_) {
      snapshots_since_plot_ = 0;
      model_.sample_plots(ctx_.now());
    }
    publish_snapshot();
  });
  if (snapshot_period > kDrainPeriod) ctx.every(kDrainPeriod, [this] { drain_commands(); });
  if (plots_per_snapshot_ == 0) ctx.every(plot_period, [this] { model_.sample_plots(ctx_.now()); });
  ctx.every(kRefusalPeriod, [this] { report_refusals(); });

  HttpOptions http;
  http.bind_address = params_.bind_address;
  http.port = params_.port;
  http.free_port_if_in_use = params_.free_port_if_in_use;
  http.max_clients = static_cast<std::size_t>(params_.max_clients);
  http.max_body_bytes = static_cast<std::size_t>(params_.max_body_bytes);
  http.jpeg_quality = params_.jpeg_quality;
  http.web_root = params_.web_root;
  try {
    http_ = std::make_unique<HttpServer>(http, snapshot_, gate_);
  } catch (const std::exception& e) {
    throw runtime::ConfigError("console '" + ctx.info().name + "': port: " + e.what());
  }
  publish_snapshot();
  ctx.set_state(runtime::NodeState::starting);
}

ConsoleNode::~ConsoleNode() {
  if (http_) http_->stop();
}

void ConsoleNode::on_start() {
  http_->start();
  const std::string url = "http://" + params_.bind_address + ":" + std::to_string(http_->port()) + "/";
  const std::string token = gate_.token_required() ? " (token required for commands)" : "";
  if (http_->fell_back()) {
    ctx_.event(Severity::warn, "console on " + url + token + ": port " + std::to_string(params_.port) +
                                   " is in use (port_in_use: free_port)");
  } else {
    ctx_.event(Severity::info, "console on " + url + token);
  }
  ctx_.set_state(runtime::NodeState::ok);
}

void ConsoleNode::on_shutdown() { http_->stop(); }

void ConsoleNode::drain_commands() {
  for (const auto& s : gate_.drain_superseded()) {
    ctx_.event(Severity::warn, "operator command " + std::string(command_name(s.kind)) + " from " + s.origin +
                                   " dropped: a STOP came after it");
  }
  for (const auto& c : gate_.drain()) {
    nsteer::system::Command m;
    m.stamp(ctx_.now());
    m.kind(c.kind);
    m.origin(c.origin);
    m.argument(c.argument);
    const bool sent = command_out_.write(std::move(m));
    const std::string what = "operator command " + std::string(command_name(c.kind)) +
                             (c.argument.empty() ? "" : " '" + c.argument + "'") + " from " + c.origin;
    if (sent) {
      ctx_.event(c.kind == nsteer::system::CommandKind::COMMAND_STOP ? Severity::warn : Severity::info, what);
    } else {
      ctx_.event(Severity::error, what + " could NOT be sent on system/command");
    }
  }
}

void ConsoleNode::take_polled() {
  runtime::SampleInfo info;
  if (auto m = status_in_.take_latest(&info)) model_.on_status(*m, info.receive_time);
  if (auto m = estimate_in_.take_latest(&info)) model_.on_estimate(*m, info.receive_time);
}

void ConsoleNode::report_refusals() {
  const auto refusals = gate_.drain_refusals();
  for (std::size_t i = 0; i < refusals.size() && i < kRefusalEventsPerPeriod; ++i) {
    const auto& r = refusals[i];
    ctx_.event(Severity::warn, r.status == 0 ? "console: " + r.reason
                                             : "console refused a command from " + r.remote + " (" +
                                                   std::to_string(r.status) + "): " + r.reason);
  }
  if (refusals.size() > kRefusalEventsPerPeriod) {
    ctx_.event(Severity::warn, "console refused " + std::to_string(refusals.size() - kRefusalEventsPerPeriod) +
                                   " more command requests in the last second");
  }
}

void ConsoleNode::publish_snapshot() {
  Snapshot s;
  const auto now = ctx_.now();
  s.state_json = std::make_shared<const std::string>(
      model_.state_json(now, gate_.token_required(), gate_.accepted(), gate_.refused()));
  s.frame = model_.frame();
  s.frames.reserve(model_.frames().size());
  for (const auto& f : model_.frames()) s.frames.push_back(f);
  s.last_event_id = model_.last_event_id();
  const Snapshot previous = snapshot_.get();
  // The event list is copied only when it changed.
  s.events = previous.events && published_event_id_ == s.last_event_id
                 ? previous.events
                 : std::make_shared<const std::deque<LoggedEvent>>(model_.events());
  published_event_id_ = s.last_event_id;
  snapshot_.set(std::move(s));
}

NSTEER_REGISTER_COMPONENT(ConsoleNode, "console", {},
                          "operator web page: live image, tracker overlay, controller, health, events; START/STOP");

}  // namespace nsteer::console
