// A small synthetic system for the console tests (the closed-loop system is another issue):
// B-mode-like frames with a dark round target moving with "breathing", the tracker's result
// for each frame, a controller status whose phase follows system/command (IDLE → START →
// ARMED → INSERT → STOP / RETRACT / RESET), a needle estimate, a lateral force and heartbeats
// of six nodes, one of which (em_tracker) goes silent after `silent_after` s.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <nsteer/runtime/node.hpp>

#include "control.h"
#include "estimation.h"
#include "imaging.h"
#include "sensing.h"
#include "system.h"

namespace nsteer::console::testing {

struct ReceivedCommand {
  nsteer::system::CommandKind kind;
  std::string origin;
  std::string argument;
  std::int64_t wall_ms;  // system clock at receipt (compared with the browser's Date.now())
};

class FakeSystem : public runtime::Node {
 public:
  struct Options {
    double image_rate = 9.0;     // Hz (paper: a volume every 110 ms)
    double status_rate = 50.0;   // Hz
    double wrench_rate = 200.0;  // Hz
    double silent_after = 2.0;   // s, em_tracker's last heartbeat
    int width = 320;
    int height = 240;
    // The tracker's result for a frame is published with the next frame (as a tracker slower
    // than nothing does): the console must pair it with its own frame, not the newest one.
    bool target_one_frame_late = false;
  };

  FakeSystem(runtime::Context& ctx, Options options) : ctx_(ctx), o_(options) {
    using namespace nsteer;
    image_out_ = ctx.writer<imaging::UsImage>("imaging/us_image", runtime::Qos::image);
    target_out_ = ctx.writer<imaging::Target>("imaging/target", runtime::Qos::state);
    status_out_ = ctx.writer<control::ControllerStatus>("control/status", runtime::Qos::state);
    estimate_out_ = ctx.writer<estimation::NeedleEstimate>("estimation/needle", runtime::Qos::state);
    wrench_out_ = ctx.writer<sensing::Wrench>("sensing/wrench", runtime::Qos::sensor);
    heartbeat_out_ = ctx.writer<system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat);
    ctx.subscribe<system::Command>("system/command", runtime::Qos::operator_command,
                                   [this](const system::Command& c) { on_command(c); });
    // Speckle backgrounds, made once (seeded): a frame is a background plus the target.
    std::mt19937_64 rng(7);
    std::gamma_distribution<double> speckle(1.5, 40.0);
    for (int k = 0; k < 3; ++k) {
      cv::Mat bg(o_.height, o_.width, CV_8UC1);
      for (int v = 0; v < o_.height; ++v) {
        for (int u = 0; u < o_.width; ++u) bg.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(speckle(rng));
      }
      cv::GaussianBlur(bg, bg, cv::Size(3, 5), 0.0);
      backgrounds_.push_back(bg);
    }
    ctx.every(runtime::from_seconds(1.0 / o_.image_rate), [this] { publish_image(); });
    ctx.every(runtime::from_seconds(1.0 / o_.status_rate), [this] { publish_status(); });
    ctx.every(runtime::from_seconds(1.0 / o_.wrench_rate), [this] { publish_wrench(); });
    ctx.every(runtime::from_seconds(0.05), [this] { publish_estimate(); });
    ctx.every(runtime::from_seconds(0.5), [this] { publish_heartbeats(); });
  }

  void on_start() override { start_ = ctx_.now(); }

  std::vector<ReceivedCommand> commands() const {
    std::lock_guard lock(mutex_);
    return commands_;
  }
  nsteer::control::Phase phase() const { return phase_; }

 private:
  double t() const { return runtime::to_seconds(ctx_.now() - start_); }
  // Breathing of the target in the image (px): 7 mm lateral at 0.2 mm/px would be 35 px; smaller here.
  double target_u() const { return 0.5 * o_.width + 25.0 * std::sin(2.0 * M_PI * t() / 5.0); }
  double target_v() const { return 0.55 * o_.height + 8.0 * std::cos(2.0 * M_PI * t() / 5.0); }

  void on_command(const nsteer::system::Command& c) {
    using nsteer::control::Phase;
    using nsteer::system::CommandKind;
    const auto wall = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
    {
      std::lock_guard lock(mutex_);
      commands_.push_back({c.kind(), c.origin(), c.argument(), wall});
    }
    switch (c.kind()) {
      case CommandKind::COMMAND_START:
        if (phase_ == Phase::PHASE_IDLE) set_phase(Phase::PHASE_ARMED, "START from " + c.origin());
        break;
      case CommandKind::COMMAND_STOP: set_phase(Phase::PHASE_STOP, "STOP from " + c.origin()); break;
      case CommandKind::COMMAND_RETRACT: set_phase(Phase::PHASE_RETRACT, "RETRACT from " + c.origin()); break;
      case CommandKind::COMMAND_RESET:
        depth_ = 0.0;
        set_phase(Phase::PHASE_IDLE, "RESET from " + c.origin());
        break;
      default: break;
    }
    publish_status();  // a controller reports a phase change at once
  }

  void set_phase(nsteer::control::Phase p, std::string reason) {
    phase_ = p;
    phase_since_ = ctx_.now();
    reason_ = std::move(reason);
  }

  void publish_image() {
    if (pending_target_) {
      target_out_.write(std::move(*pending_target_));
      pending_target_.reset();
    }
    const cv::Mat& bg = backgrounds_[frame_ % backgrounds_.size()];
    cv::Mat img = bg.clone();
    const cv::Point c(static_cast<int>(std::lround(target_u())), static_cast<int>(std::lround(target_v())));
    cv::circle(img, c, 30, cv::Scalar(235), 4, cv::LINE_AA);  // bright rim
    cv::circle(img, c, 27, cv::Scalar(18), cv::FILLED, cv::LINE_AA);
    // A needle echo entering from the left, advancing with the depth.
    const int tip_u = static_cast<int>(20 + depth_ * 4000.0);
    cv::line(img, {0, c.y + 40}, {tip_u, c.y + 40 - tip_u / 40}, cv::Scalar(250), 2, cv::LINE_AA);

    const runtime::Nanos stamp = ctx_.now();
    nsteer::imaging::UsImage m;
    m.stamp(stamp);
    m.width(static_cast<std::uint32_t>(o_.width));
    m.height(static_cast<std::uint32_t>(o_.height));
    m.pixel_spacing_u(0.2e-3);
    m.pixel_spacing_v(0.2e-3);
    m.encoding(nsteer::imaging::PixelEncoding::ENCODING_MONO8);
    m.data().assign(img.data, img.data + img.total());
    image_out_.write(std::move(m));

    nsteer::imaging::Target t;
    t.stamp(stamp);  // acquisition time of its image
    t.valid(true);
    t.confidence(0.9);
    t.center_px().u(target_u());
    t.center_px().v(target_v());
    t.radius_px(29.0);
    t.radius(29.0 * 0.2e-3);
    t.p_0_target().x(0.04);  // 40 mm ahead of the start along F0 x
    constexpr int kRays = 24;
    for (int i = 0; i < kRays; ++i) {
      const double a = 2.0 * M_PI * i / kRays;
      nsteer::common::Pixel end, edge;
      end.u(target_u() + 50.0 * std::cos(a));
      end.v(target_v() + 50.0 * std::sin(a));
      const double r = i % 7 == 3 ? 40.0 : 29.0;  // every 7th edge an outlier
      edge.u(target_u() + r * std::cos(a));
      edge.v(target_v() + r * std::sin(a));
      t.rays_end_px().push_back(end);
      t.edges_px().push_back(edge);
      t.edge_inlier().push_back(i % 7 != 3);
    }
    if (o_.target_one_frame_late) {
      pending_target_ = std::move(t);
    } else {
      target_out_.write(std::move(t));
    }
    ++frame_;
  }

  void publish_status() {
    using nsteer::control::Phase;
    const double dt = 1.0 / o_.status_rate;
    if (phase_ == Phase::PHASE_ARMED && ctx_.now() - phase_since_ > runtime::from_seconds(0.3)) {
      set_phase(Phase::PHASE_INSERT, "inputs valid");
    }
    if (phase_ == Phase::PHASE_INSERT) depth_ += 2e-3 * dt;  // 2 mm/s
    if (phase_ == Phase::PHASE_RETRACT) depth_ = std::max(0.0, depth_ - 2e-3 * dt);
    nsteer::control::ControllerStatus s;
    s.stamp(ctx_.now());
    s.phase(phase_);
    s.reason(reason_);
    s.depth(depth_);
    s.z_t(0.04 - depth_);
    s.lateral_distance(lateral_distance());
    s.theta(std::atan2(lateral_distance(), std::max(1e-3, 0.04 - depth_)));
    s.sigma(0.05 * std::sin(t()));
    s.f_lat(f_lat());
    s.task_names({"e1_tip_velocity", "e2_theta", "e3_sigma", "e4_no_spin", "e5_lateral_force"});
    s.task_values({phase_ == Phase::PHASE_INSERT ? 2e-3 : 0.0, s.theta(), s.sigma(), 0.0, f_lat()});
    s.command(std::vector<double>(8, 0.0));
    s.cycle_time(0.8e-3);
    status_out_.write(std::move(s));
  }

  double lateral_distance() const { return 2e-3 * std::exp(-depth_ / 0.02) + 0.3e-3 * std::sin(2.0 * M_PI * t() / 5.0); }
  double f_lat() const { return std::hypot(0.02 * std::sin(2.0 * M_PI * t() / 5.0), 0.005); }

  void publish_wrench() {
    nsteer::sensing::Wrench w;
    w.stamp(ctx_.now());
    w.valid(true);
    w.force().x(0.02 * std::sin(2.0 * M_PI * t() / 5.0));
    w.force().y(0.005);
    w.frame("needle_base");
    wrench_out_.write(std::move(w));
  }

  void publish_estimate() {
    nsteer::estimation::NeedleEstimate e;
    e.stamp(ctx_.now());
    e.valid(true);
    e.depth(depth_);
    e.updates(frame_);
    e.p_0_tip().x(depth_);
    e.p_0_tip().z(lateral_distance());
    estimate_out_.write(std::move(e));
  }

  void publish_heartbeats() {
    struct Beat {
      const char* node;
      const char* component;
      const char* host;
    };
    static constexpr Beat kBeats[] = {{"us_imager", "us_imager", "us_pc"},
                                      {"tracker", "target_tracker", "us_pc"},
                                      {"controller", "steering_controller", "cell_pc"},
                                      {"estimator", "needle_estimator", "cell_pc"},
                                      {"ft_sensor", "ft_sensor", "cell_pc"},
                                      {"em_tracker", "em_tracker", "cell_pc"}};
    for (const auto& b : kBeats) {
      if (std::string_view(b.node) == "em_tracker" && t() > o_.silent_after) continue;
      nsteer::system::Heartbeat h;
      h.stamp(ctx_.now());
      h.node(b.node);
      h.component_name(b.component);
      h.backend("sim");
      h.host(b.host);
      h.state(nsteer::system::NodeState::NODE_OK);
      heartbeat_out_.write(std::move(h));
    }
  }

  runtime::Context& ctx_;
  Options o_;
  runtime::Writer<nsteer::imaging::UsImage> image_out_;
  runtime::Writer<nsteer::imaging::Target> target_out_;
  std::optional<nsteer::imaging::Target> pending_target_;
  runtime::Writer<nsteer::control::ControllerStatus> status_out_;
  runtime::Writer<nsteer::estimation::NeedleEstimate> estimate_out_;
  runtime::Writer<nsteer::sensing::Wrench> wrench_out_;
  runtime::Writer<nsteer::system::Heartbeat> heartbeat_out_;
  std::vector<cv::Mat> backgrounds_;
  runtime::Nanos start_ = 0;
  runtime::Nanos phase_since_ = 0;
  std::uint32_t frame_ = 0;
  nsteer::control::Phase phase_ = nsteer::control::Phase::PHASE_IDLE;
  std::string reason_ = "waiting for START";
  double depth_ = 0.0;
  mutable std::mutex mutex_;
  std::vector<ReceivedCommand> commands_;
};

}  // namespace nsteer::console::testing
