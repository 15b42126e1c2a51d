// An OpenIGTLink IMAGE (libs/devices openigtlink.hpp) as a MONO8 frame of the probe's y–z plane.
//
// Pixels: one scalar component, a 2D image (size k = 1) sent whole (no partial subvolume);
// uint8 is copied, uint16 keeps its high byte (value >> 8, as target_tracker reads MONO16);
// other scalar types are refused.
//
// Geometry, GeometrySource::message: the IMAGE matrix is read as the image-to-probe transform
// (mm): pixel (i, j) is at  p_probe = p + t·(i − (W−1)/2) + s·(j − (H−1)/2)  (p = the image
// centre, the OpenIGTLink convention). It is usable when t points along +probe y and s along
// +probe z (within kMatrixAxisTolerance rad); then
//   spacing_u = |t|,  spacing_v = |s|,  (slice_x, origin_u, origin_v) = (x, y, z) of p − t·(W−1)/2 − s·(H−1)/2
// (slice_x goes out as UsImage.origin_x; the node reports a configured slice_x_m it contradicts
// by more than kMatrixSliceTolerance m).
// An identity or all-zero 3×3 part (what a sender with no image transform sends) carries no
// geometry: the configured one is used. Any other matrix cannot be represented by a UsImage and
// the image is refused rather than published with a wrong geometry. The coordinate field
// (RAS/LPS) is not used: the matrix is taken in the probe frame's own axes.
// GeometrySource::config: the matrix is ignored, the configured spacing and origin are used.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include <nsteer/devices/openigtlink.hpp>
#include <nsteer/ultrasound/image_geometry.hpp>

namespace nsteer::us_imager {

enum class GeometrySource { message, config };

constexpr double kMatrixAxisTolerance = 1e-3;   // rad (0.06°: 0.05 mm across a 50 mm image)
constexpr double kMatrixSliceTolerance = 1e-4;  // m

struct IgtlFrame {
  cv::Mat mono8;                       // CV_8UC1, height × width
  ultrasound::ImageGeometry geometry;  // width/height = the image's
  bool geometry_from_matrix = false;   // false: the configured spacing and origin
};

// nullopt with *error (why the image is refused) when it cannot be passed on as a UsImage.
std::optional<IgtlFrame> to_frame(const devices::igtl::Image& image,
                                  const ultrasound::ImageGeometry& configured, GeometrySource source,
                                  std::string* error);

}  // namespace nsteer::us_imager
