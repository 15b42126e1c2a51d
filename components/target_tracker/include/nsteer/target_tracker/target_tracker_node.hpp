// target_tracker: the paper's Alg. 1 on every B-mode frame (libs/ultrasound TargetTracker).
//
// Topics
//   reads  imaging/us_image  nsteer::imaging::UsImage  per frame (≈ 9 Hz)  QoS image
//   writes imaging/target    nsteer::imaging::Target   one per accepted frame  QoS state
//          stamp = the image's stamp (acquisition time); centre_px, radius_px (px), radius (m),
//          p_probe_target (m, probe frame), p_0_target (m, F0) = X_0_probe · p_probe_target with
//          the registered probe pose (from the parameters when given, else the image's);
//          valid=false with a reason when lost (no position: the fields are zero)
// Frames: image (u, v) px → probe (origin_x, y, z) m (origin_x: the image plane's probe x, from
// the message) → F0.
// A frame that fails decoding (empty, truncated, wrongly sized, unknown encoding, zero pixel
// spacing, bad pose) is rejected with a warn event, counted, and changes nothing.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include <nsteer/runtime/node.hpp>
#include <nsteer/runtime/params.hpp>
#include <nsteer/target_tracker/us_image_adapter.hpp>
#include <nsteer/ultrasound/target_tracker.hpp>

#include "imaging.h"

namespace nsteer::target_tracker {

class TargetTrackerNode : public runtime::Node {
 public:
  struct Params {
    ultrasound::TrackerConfig tracker;
    bool init_from_config = false;                 // init: config | detect
    std::array<double, 2> center_px{0.0, 0.0};     // init = config
    double radius_px = 0.0;                        // init = config
    std::optional<Eigen::Isometry3d> X_0_probe;    // registered probe pose; empty: the image's
    static Params load(runtime::ParamReader& r, std::string_view backend);
  };

  TargetTrackerNode(runtime::Context& ctx, const Params& params);

  std::uint64_t frames_rejected() const { return rejected_; }

 private:
  void on_image(const imaging::UsImage& msg);

  runtime::Context& ctx_;
  Params params_;
  ultrasound::TargetTracker tracker_;
  runtime::Writer<imaging::Target> target_out_;
  DecodedImage decoded_;
  std::uint64_t rejected_ = 0;
  bool warmed_up_ = false;  // the detection path run once, on the first decoded frame
  ultrasound::TrackStatus last_status_ = ultrasound::TrackStatus::not_initialised;
};

}  // namespace nsteer::target_tracker
