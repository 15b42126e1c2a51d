// What the console shows, built on the node thread from the topics it reads: latest image and
// target, controller status, needle estimate, lateral force, per-node health from heartbeats,
// plot series and the event log. Serialized to JSON for the page (schema: README.md).
// Single-threaded: only the node's callbacks touch it; the HTTP side gets its JSON strings.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nsteer/runtime/time.hpp>

#include "control.h"
#include "estimation.h"
#include "imaging.h"
#include "sensing.h"
#include "system.h"

namespace nsteer::console {

struct ModelOptions {
  double stale_after = 1.5;    // s without a heartbeat → stale
  double plot_window = 30.0;   // s of plot history
  double plot_period = 0.1;    // s between plot points
  std::size_t event_log_size = 200;
  std::size_t frame_history = 8;  // frames kept to pair with their imaging/target (~0.9 s at 9 Hz)
  double max_overlay_lag = 0.5;   // s: a paired frame older than the newest by more is not shown
  bool force_from_status = false;  // lateral-force plot from control/status.f_lat, not sensing/wrench
};

// One row of the health table.
struct NodeHealth {
  std::string host;
  std::string component;
  std::string backend;
  std::string detail;
  nsteer::system::NodeState state = nsteer::system::NodeState::NODE_STARTING;
  runtime::Nanos last_seen = 0;  // console clock at the last heartbeat
  double rate_hz = 0.0;          // smoothed heartbeat rate
  std::uint64_t beats = 0;
};

struct PlotPoint {
  runtime::Nanos t;
  double value;
};

struct LoggedEvent {
  std::uint64_t id;  // 1, 2, ... in arrival order
  runtime::Nanos stamp;
  nsteer::common::Severity severity;
  std::string node;
  std::string text;
};

// The pixels of the latest frame, shared with the HTTP side (immutable once made).
struct Frame {
  std::uint32_t seq = 0;
  runtime::Nanos stamp = 0;     // acquisition time (imaging/us_image stamp)
  runtime::Nanos received = 0;  // console clock
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint8_t> mono8;  // width*height, row-major (MONO16 reduced to its high byte)
};

class ConsoleModel {
 public:
  explicit ConsoleModel(ModelOptions options);

  // Each returns false (and leaves the model as it was) for a message it must not show;
  // `why` then says what was wrong with it.
  bool on_image(const nsteer::imaging::UsImage& m, runtime::Nanos now, std::string* why);
  void on_target(const nsteer::imaging::Target& m, runtime::Nanos now);
  void on_status(const nsteer::control::ControllerStatus& m, runtime::Nanos now);
  void on_estimate(const nsteer::estimation::NeedleEstimate& m, runtime::Nanos now);
  void on_wrench(const nsteer::sensing::Wrench& m, runtime::Nanos now);
  void on_heartbeat(const nsteer::system::Heartbeat& m, runtime::Nanos now);
  void on_event(const nsteer::system::Event& m);
  // Closes the current plot bin (mean lateral force over the bin, latest lateral distance).
  void sample_plots(runtime::Nanos now);

  // The state document (everything but pixels and events), for GET /api/state.
  std::string state_json(runtime::Nanos now, bool token_required, std::uint64_t commands_accepted,
                         std::uint64_t commands_refused) const;
  const std::deque<LoggedEvent>& events() const { return events_; }

  // The frame to show and the target to draw over it. The overlay is paired by stamp (a Target's
  // stamp is the acquisition time of the image it was found in): the newest kept frame for which
  // a kept target has the same stamp, unless the newest frame is more than max_overlay_lag
  // newer (tracker slow or gone); otherwise the newest frame and the latest target, whose stamp
  // then differs (the page says so).
  struct Shown {
    std::shared_ptr<const Frame> frame;             // null before the first image
    const nsteer::imaging::Target* target = nullptr;  // null before the first target
    bool same_frame = false;                       // target->stamp() == frame->stamp
  };
  Shown shown() const;
  std::shared_ptr<const Frame> frame() const { return shown().frame; }
  // The kept frames, oldest first (served by seq to the page).
  const std::deque<std::shared_ptr<const Frame>>& frames() const { return frames_; }
  const std::map<std::string, NodeHealth>& health() const { return health_; }
  bool stale(const NodeHealth& h, runtime::Nanos now) const;
  std::uint64_t last_event_id() const { return next_event_id_ - 1; }
  const std::deque<PlotPoint>& f_lat_series() const { return f_lat_series_; }
  const std::deque<PlotPoint>& lateral_distance_series() const { return distance_series_; }
  // |p_0_target − p_0_tip| from the latest valid target and estimate (m), when both are valid.
  std::optional<double> distance_to_target() const;

 private:
  void push(std::deque<PlotPoint>& series, runtime::Nanos t, double value);

  ModelOptions options_;
  std::deque<std::shared_ptr<const Frame>> frames_;  // newest last, at most frame_history
  double image_rate_hz_ = 0.0;
  runtime::Nanos image_received_ = 0;
  std::optional<nsteer::imaging::Target> target_;  // the latest
  runtime::Nanos target_received_ = 0;
  std::deque<nsteer::imaging::Target> targets_;     // newest last, at most frame_history (overlay only)
  std::optional<nsteer::control::ControllerStatus> status_;
  runtime::Nanos status_received_ = 0;
  std::optional<nsteer::estimation::NeedleEstimate> estimate_;
  runtime::Nanos estimate_received_ = 0;
  std::optional<nsteer::sensing::Wrench> wrench_;
  runtime::Nanos wrench_received_ = 0;
  double f_lat_sum_ = 0.0;  // current plot bin
  std::uint32_t f_lat_count_ = 0;
  std::deque<PlotPoint> f_lat_series_;
  std::deque<PlotPoint> distance_series_;
  std::map<std::string, NodeHealth> health_;
  std::deque<LoggedEvent> events_;
  std::uint64_t next_event_id_ = 1;
};

std::string_view state_name(nsteer::system::NodeState state);
std::string_view severity_name(nsteer::common::Severity severity);

}  // namespace nsteer::console
