// console: the operator's web page — watch, start and stop an insertion from one browser tab.
//
// Topics
//   reads  imaging/us_image     nsteer::imaging::UsImage             ~9 Hz    QoS image
//   reads  imaging/target       nsteer::imaging::Target              ~9 Hz    QoS sensor (best effort;
//   reads  control/status       nsteer::control::ControllerStatus    125 Hz   QoS sensor  the writers'
//   reads  estimation/needle    nsteer::estimation::NeedleEstimate   20 Hz    QoS sensor  class: state)
//          (these two polled, Context::poll: their newest sample taken at state_rate_hz)
//   reads  sensing/wrench       nsteer::sensing::Wrench              500 Hz   QoS sensor
//   reads  system/heartbeat     nsteer::system::Heartbeat            2 Hz/node QoS heartbeat
//   reads  system/event         nsteer::system::Event                on event QoS event
//   writes system/command       nsteer::system::Command              on click QoS operator_command
//
// Threads: the Context callbacks (one thread) keep a ConsoleModel and publish, at
// state_rate_hz, an immutable Snapshot (state JSON, events, latest frame) that the HTTP threads
// read under a mutex. The HTTP threads never call the Context: commands go through the
// CommandGate, which this node drains after every sample it takes, at every snapshot and at
// least every kDrainPeriod (50 ms), writes to system/command and logs as an event with the command's origin.
//
// Access: binds 127.0.0.1 by default. Another address needs allow_remote: true AND a token
// (>= 16 characters); with a token every command must carry it, the page stays readable
// without it. Units on the wire are SI; the page shows mm and mN.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <nsteer/console/command_gate.hpp>
#include <nsteer/console/console_model.hpp>
#include <nsteer/console/http_server.hpp>
#include <nsteer/runtime/node.hpp>
#include <nsteer/runtime/params.hpp>

#include "control.h"
#include "estimation.h"
#include "system.h"

namespace nsteer::console {

class ConsoleNode : public runtime::Node {
 public:
  // Queued commands are sent after every sample the node takes and at least this often (at each
  // snapshot when state_rate_hz >= 20, else by a timer of their own): a STOP leaves within this
  // period even when no data comes in.
  static constexpr runtime::Nanos kDrainPeriod = 50'000'000;  // 50 ms

  struct Params {
    std::string bind_address = "127.0.0.1";
    int port = 8080;             // 0: any free port (reported by port() and in an event)
    bool free_port_if_in_use = false;  // port_in_use: free_port — `port` taken: any free port, not an error
    bool force_from_status = false;    // lateral_force_source: status — no sensing/wrench subscription
    bool allow_remote = false;   // required to bind anything but loopback
    std::string token;           // from `token` or `token_file`; empty: commands need none
    double stale_after = 1.5;    // s
    double state_rate = 20.0;    // Hz, snapshot rate offered to the page
    double plot_window = 30.0;   // s
    double plot_rate = 10.0;     // Hz
    int max_clients = 8;
    int max_body_bytes = 1024;
    double command_rate = 10.0;  // Hz, non-STOP commands
    int jpeg_quality = 80;
    std::string web_root;        // serve the page from this folder instead of the embedded copy
    static Params load(runtime::ParamReader& r, std::string_view backend);
  };

  ConsoleNode(runtime::Context& ctx, const Params& params);
  ~ConsoleNode() override;

  void on_start() override;
  void on_shutdown() override;

  int port() const { return http_->port(); }
  // Thread-safe: the same path as POST /api/command (tests use it without HTTP).
  CommandGate& gate() { return gate_; }
  const ConsoleModel& model() const { return model_; }

 private:
  void drain_commands();
  void take_polled();
  void report_refusals();
  void publish_snapshot();

  runtime::Context& ctx_;
  Params params_;
  ConsoleModel model_;
  CommandGate gate_;
  SharedSnapshot snapshot_;
  std::unique_ptr<HttpServer> http_;
  runtime::Writer<nsteer::system::Command> command_out_;
  runtime::Poller<nsteer::control::ControllerStatus> status_in_;
  runtime::Poller<nsteer::estimation::NeedleEstimate> estimate_in_;
  std::uint64_t published_event_id_ = 0;
  std::uint64_t bad_images_ = 0;
  int plots_per_snapshot_ = 0;  // plot points every this many snapshots; 0: by a timer of their own
  int snapshots_since_plot_ = 0;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);

}  // namespace nsteer::console
