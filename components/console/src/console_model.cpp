#include <nsteer/console/console_model.hpp>

#include <nsteer/msgs/names.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

#include <nlohmann/json.hpp>

namespace nsteer::console {

using nlohmann::json;
using runtime::Nanos;
using runtime::to_seconds;

namespace {

constexpr std::uint32_t kMaxImageSide = 8192;
constexpr std::size_t kMaxOverlayPoints = 1024;

json pixel(const nsteer::common::Pixel& p) { return json::array({p.u(), p.v()}); }

double age(Nanos now, Nanos received) { return to_seconds(now - received); }

void smooth_rate(double& rate_hz, Nanos previous, Nanos now) {
  if (previous <= 0 || now <= previous) return;
  const double inst = 1.0 / to_seconds(now - previous);
  rate_hz = rate_hz == 0.0 ? inst : 0.8 * rate_hz + 0.2 * inst;
}

// Plot points to 1 ms and 1e-6 (µN, µm): the shortest decimal form then keeps the document small.
json series_json(const std::deque<PlotPoint>& series, Nanos now) {
  json out = json::array();
  for (const auto& p : series) {
    out.push_back(json::array({std::round(to_seconds(p.t - now) * 1e3) / 1e3, std::round(p.value * 1e6) / 1e6}));
  }
  return out;
}

}  // namespace

std::string_view state_name(nsteer::system::NodeState state) {
  using nsteer::system::NodeState;
  switch (state) {
    case NodeState::NODE_STARTING: return "starting";
    case NodeState::NODE_OK: return "ok";
    case NodeState::NODE_DEGRADED: return "degraded";
    case NodeState::NODE_FAULT: return "fault";
    case NodeState::NODE_STOPPING: return "stopping";
  }
  return "unknown";
}

std::string_view severity_name(nsteer::common::Severity severity) {
  using nsteer::common::Severity;
  switch (severity) {
    case Severity::SEVERITY_DEBUG: return "debug";
    case Severity::SEVERITY_INFO: return "info";
    case Severity::SEVERITY_WARN: return "warn";
    case Severity::SEVERITY_ERROR: return "error";
    case Severity::SEVERITY_FATAL: return "fatal";
  }
  return "unknown";
}

ConsoleModel::ConsoleModel(ModelOptions options) : options_(options) {}

bool ConsoleModel::on_image(const nsteer::imaging::UsImage& m, Nanos now, std::string* why) {
  using nsteer::imaging::PixelEncoding;
  const auto fail = [&](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (m.width() == 0 || m.height() == 0 || m.width() > kMaxImageSide || m.height() > kMaxImageSide) {
    return fail("image " + std::to_string(m.width()) + "x" + std::to_string(m.height()) + " px out of range (1.." +
                std::to_string(kMaxImageSide) + ")");
  }
  std::size_t bytes_per_pixel = 0;
  if (m.encoding() == PixelEncoding::ENCODING_MONO8) bytes_per_pixel = 1;
  if (m.encoding() == PixelEncoding::ENCODING_MONO16) bytes_per_pixel = 2;
  if (bytes_per_pixel == 0) return fail("unknown pixel encoding " + std::to_string(static_cast<int>(m.encoding())));
  const std::size_t pixels = std::size_t{m.width()} * m.height();
  if (m.data().size() != pixels * bytes_per_pixel) {
    return fail("image data has " + std::to_string(m.data().size()) + " bytes, " + std::to_string(m.width()) + "x" +
                std::to_string(m.height()) + " px needs " + std::to_string(pixels * bytes_per_pixel));
  }
  auto frame = std::make_shared<Frame>();
  frame->seq = m.seq();
  frame->stamp = m.stamp();
  frame->received = now;
  frame->width = m.width();
  frame->height = m.height();
  if (bytes_per_pixel == 1) {
    frame->mono8.assign(m.data().begin(), m.data().end());
  } else {
    frame->mono8.resize(pixels);
    for (std::size_t i = 0; i < pixels; ++i) frame->mono8[i] = m.data()[2 * i + 1];  // little endian: high byte
  }
  smooth_rate(image_rate_hz_, image_received_, now);
  image_received_ = now;
  frames_.push_back(std::move(frame));
  while (frames_.size() > std::max<std::size_t>(options_.frame_history, 1)) frames_.pop_front();
  return true;
}

void ConsoleModel::on_target(const nsteer::imaging::Target& m, Nanos now) {
  target_ = m;
  target_received_ = now;
  targets_.push_back(m);
  while (targets_.size() > std::max<std::size_t>(options_.frame_history, 1)) targets_.pop_front();
}

ConsoleModel::Shown ConsoleModel::shown() const {
  Shown s;
  if (frames_.empty()) {
    s.target = target_ ? &*target_ : nullptr;
    return s;
  }
  const auto& newest = frames_.back();
  const Nanos max_lag = runtime::from_seconds(options_.max_overlay_lag);
  for (auto f = frames_.rbegin(); f != frames_.rend() && newest->stamp - (*f)->stamp <= max_lag; ++f) {
    for (auto t = targets_.rbegin(); t != targets_.rend(); ++t) {
      if (t->stamp() == (*f)->stamp) {
        s.frame = *f;
        s.target = &*t;
        s.same_frame = true;
        return s;
      }
    }
  }
  s.frame = newest;
  s.target = target_ ? &*target_ : nullptr;
  s.same_frame = s.target != nullptr && s.target->stamp() == newest->stamp;
  return s;
}

void ConsoleModel::on_status(const nsteer::control::ControllerStatus& m, Nanos now) {
  if (options_.force_from_status && std::isfinite(m.f_lat())) {
    f_lat_sum_ += std::abs(m.f_lat());
    ++f_lat_count_;
  }
  status_ = m;
  status_received_ = now;
}

void ConsoleModel::on_estimate(const nsteer::estimation::NeedleEstimate& m, Nanos now) {
  estimate_ = m;
  estimate_->shape_0().clear();  // not shown; keeps the copy small
  estimate_received_ = now;
}

void ConsoleModel::on_wrench(const nsteer::sensing::Wrench& m, Nanos now) {
  wrench_ = m;
  wrench_received_ = now;
  if (!options_.force_from_status && m.valid() && std::isfinite(m.force().x()) && std::isfinite(m.force().y())) {
    f_lat_sum_ += std::hypot(m.force().x(), m.force().y());
    ++f_lat_count_;
  }
}

void ConsoleModel::on_heartbeat(const nsteer::system::Heartbeat& m, Nanos now) {
  if (m.node().empty()) return;
  NodeHealth& h = health_[m.node()];
  smooth_rate(h.rate_hz, h.last_seen, now);
  h.host = m.host();
  h.component = m.component_name();
  h.backend = m.backend();
  h.detail = m.detail();
  h.state = m.state();
  h.last_seen = now;
  ++h.beats;
}

void ConsoleModel::on_event(const nsteer::system::Event& m) {
  events_.push_back({next_event_id_++, m.stamp(), m.severity(), m.node(), m.text()});
  while (events_.size() > options_.event_log_size) events_.pop_front();
}

void ConsoleModel::push(std::deque<PlotPoint>& series, Nanos t, double value) {
  series.push_back({t, value});
  const Nanos window = runtime::from_seconds(options_.plot_window);
  while (!series.empty() && t - series.front().t > window) series.pop_front();
}

void ConsoleModel::sample_plots(Nanos now) {
  if (f_lat_count_ > 0) push(f_lat_series_, now, f_lat_sum_ / f_lat_count_);
  f_lat_sum_ = 0.0;
  f_lat_count_ = 0;
  // Only a fresh status is a point: a controller that went silent leaves a gap, not a flat line.
  if (status_ && now - status_received_ <= runtime::from_seconds(2 * options_.plot_period) &&
      std::isfinite(status_->lateral_distance()) && status_->lateral_distance() >= 0.0) {  // < 0: no target
    push(distance_series_, now, status_->lateral_distance());
  }
}

bool ConsoleModel::stale(const NodeHealth& h, Nanos now) const {
  return now - h.last_seen > runtime::from_seconds(options_.stale_after);
}

std::optional<double> ConsoleModel::distance_to_target() const {
  if (!target_ || !target_->valid() || !estimate_ || !estimate_->valid()) return std::nullopt;
  const auto& a = target_->p_0_target();
  const auto& b = estimate_->p_0_tip();
  return std::sqrt((a.x() - b.x()) * (a.x() - b.x()) + (a.y() - b.y()) * (a.y() - b.y()) +
                   (a.z() - b.z()) * (a.z() - b.z()));
}

std::string ConsoleModel::state_json(Nanos now, bool token_required, std::uint64_t commands_accepted,
                                     std::uint64_t commands_refused) const {
  json s;
  s["now"] = to_seconds(now);
  s["token_required"] = token_required;
  s["commands"] = {{"accepted", commands_accepted}, {"refused", commands_refused}};
  s["events_last_id"] = last_event_id();

  const Shown shown_now = shown();
  if (shown_now.frame) {
    const auto& f = *shown_now.frame;
    s["image"] = {{"seq", f.seq},
                  {"stamp", f.stamp},
                  {"width", f.width},
                  {"height", f.height},
                  {"age_s", age(now, f.received)},
                  {"newest_seq", frames_.back()->seq},
                  {"newest_age_s", age(now, image_received_)},
                  {"rate_hz", image_rate_hz_}};
  } else {
    s["image"] = nullptr;
  }

  if (shown_now.target) {
    const auto& t = *shown_now.target;
    json rays = json::array(), edges = json::array(), inlier = json::array();
    for (std::size_t i = 0; i < t.rays_end_px().size() && i < kMaxOverlayPoints; ++i) rays.push_back(pixel(t.rays_end_px()[i]));
    for (std::size_t i = 0; i < t.edges_px().size() && i < kMaxOverlayPoints; ++i) edges.push_back(pixel(t.edges_px()[i]));
    for (std::size_t i = 0; i < t.edge_inlier().size() && i < kMaxOverlayPoints; ++i) inlier.push_back(bool{t.edge_inlier()[i]});
    s["target"] = {{"seq", t.seq()},
                   {"stamp", t.stamp()},
                   {"valid", t.valid()},
                   {"confidence", t.confidence()},
                   {"center_px", pixel(t.center_px())},
                   {"radius_px", t.radius_px()},
                   {"radius", t.radius()},
                   {"frames_below_threshold", t.frames_below_threshold()},
                   {"rays_end_px", std::move(rays)},
                   {"edges_px", std::move(edges)},
                   {"edge_inlier", std::move(inlier)},
                   {"reason", t.reason()},
                   {"same_frame", shown_now.same_frame},
                   // target stamp − image stamp (s): 0 when paired; < 0 found in an older frame
                   {"frame_offset_s", shown_now.frame ? json(to_seconds(t.stamp() - shown_now.frame->stamp))
                                                      : json(nullptr)},
                   {"age_s", age(now, target_received_)},
                   {"latest_seq", target_->seq()}};
  } else {
    s["target"] = nullptr;
  }

  if (status_) {
    const auto& c = *status_;
    // The target fields are null without a target (lateral_distance < 0: steering_controller README).
    const bool has_target = std::isfinite(c.lateral_distance()) && c.lateral_distance() >= 0.0;
    auto target_field = [has_target](double v) { return has_target && std::isfinite(v) ? json(v) : json(nullptr); };
    json tasks = json::array();
    for (std::size_t i = 0; i < c.task_names().size(); ++i) {
      tasks.push_back(json::array({c.task_names()[i], i < c.task_values().size() ? c.task_values()[i] : NAN}));
    }
    s["status"] = {{"seq", c.seq()},
                   {"phase", msgs::phase_name(c.phase())},
                   {"reason", c.reason()},
                   {"z_t", target_field(c.z_t())},
                   {"theta", target_field(c.theta())},
                   {"sigma", target_field(c.sigma())},
                   {"f_lat", c.f_lat()},
                   {"lateral_distance", target_field(c.lateral_distance())},
                   {"depth", c.depth()},
                   {"tasks", std::move(tasks)},
                   {"command", c.command()},
                   {"cycle_time", c.cycle_time()},
                   {"age_s", age(now, status_received_)}};
  } else {
    s["status"] = nullptr;
  }

  if (estimate_) {
    const auto& e = *estimate_;
    const auto d = distance_to_target();
    s["estimate"] = {{"valid", e.valid()},
                     {"reason", e.reason()},
                     {"depth", e.depth()},
                     {"tissue_offset", json::array({e.tissue_offset()[0], e.tissue_offset()[1]})},
                     {"distance_to_target", d ? json(*d) : json(nullptr)},
                     {"updates", e.updates()},
                     {"rejected", e.rejected()},
                     {"age_s", age(now, estimate_received_)}};
  } else {
    s["estimate"] = nullptr;
  }

  if (wrench_) {
    const auto& w = *wrench_;
    s["wrench"] = {{"valid", w.valid()},
                   {"force", json::array({w.force().x(), w.force().y(), w.force().z()})},
                   {"f_lat", std::hypot(w.force().x(), w.force().y())},
                   {"frame", w.frame()},
                   {"reason", w.reason()},
                   {"age_s", age(now, wrench_received_)}};
  } else {
    s["wrench"] = nullptr;
  }

  s["series"] = {{"window_s", options_.plot_window},
                 {"f_lat_source", options_.force_from_status ? "control/status" : "sensing/wrench"},
                 {"f_lat", series_json(f_lat_series_, now)},
                 {"lateral_distance", series_json(distance_series_, now)}};

  json health = json::array();
  for (const auto& [name, h] : health_) {
    health.push_back({{"node", name},
                      {"host", h.host},
                      {"component", h.component},
                      {"backend", h.backend},
                      {"state", state_name(h.state)},
                      {"detail", h.detail},
                      {"last_seen_s", age(now, h.last_seen)},
                      {"rate_hz", h.rate_hz},
                      {"stale", stale(h, now)}});
  }
  s["health"] = std::move(health);
  // Text from the network may be invalid UTF-8: replace, never throw.
  return s.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace nsteer::console
