// imaging::UsImage → OpenCV image + libs/ultrasound geometry, with every check a frame must pass.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <nsteer/ultrasound/image_geometry.hpp>

#include "imaging.h"

namespace nsteer::target_tracker {

struct DecodedImage {
  cv::Mat image;  // CV_8UC1 (MONO16 is scaled to 8 bits: value >> 8)
  ultrasound::ImageGeometry geometry;
  Eigen::Isometry3d X_0_probe = Eigen::Isometry3d::Identity();
};

// Empty string on success; otherwise why the frame is rejected (empty, truncated or wrongly sized
// data, unknown encoding, zero / non-finite pixel spacing, non-finite origin, invalid pose).
// The image plane's probe x (geometry.slice_x) is the message's origin_x.
std::string decode(const imaging::UsImage& msg, DecodedImage& out);

}  // namespace nsteer::target_tracker
