#include <nsteer/target_tracker/us_image_adapter.hpp>

#include <cmath>
#include <cstring>
#include <sstream>

#include <nsteer/msgs/eigen.hpp>

namespace nsteer::target_tracker {

std::string decode(const imaging::UsImage& msg, DecodedImage& out) {
  std::size_t bytes_per_pixel = 0;
  switch (msg.encoding()) {
    case imaging::ENCODING_MONO8: bytes_per_pixel = 1; break;
    case imaging::ENCODING_MONO16: bytes_per_pixel = 2; break;
    default: return "unknown pixel encoding " + std::to_string(static_cast<int>(msg.encoding()));
  }
  if (msg.width() == 0 || msg.height() == 0) return "empty image (" + std::to_string(msg.width()) + "x" + std::to_string(msg.height()) + " px)";
  if (msg.width() > 16384 || msg.height() > 16384) return "image size " + std::to_string(msg.width()) + "x" + std::to_string(msg.height()) + " px is implausible";
  const std::size_t expected = static_cast<std::size_t>(msg.width()) * msg.height() * bytes_per_pixel;
  if (msg.data().size() != expected) {
    std::ostringstream s;
    s << "image data has " << msg.data().size() << " bytes, " << msg.width() << "x" << msg.height() << " px of "
      << bytes_per_pixel << " byte(s) need " << expected << (msg.data().size() < expected ? " (truncated)" : "");
    return s.str();
  }
  ultrasound::ImageGeometry g;
  g.width = static_cast<int>(msg.width());
  g.height = static_cast<int>(msg.height());
  g.spacing_u = msg.pixel_spacing_u();
  g.spacing_v = msg.pixel_spacing_v();
  g.origin_u = msg.origin_u();
  g.origin_v = msg.origin_v();
  g.slice_x = msg.origin_x();
  if (const auto problem = g.check(); !problem.empty()) return problem;
  // Finite and positive is not enough: a spacing of 1e-300 m makes the ray sample count overflow.
  constexpr double kMinSpacing = 1e-7, kMaxSpacing = 0.1, kMaxOrigin = 10.0;  // m
  for (const double s : {g.spacing_u, g.spacing_v})
    if (s < kMinSpacing || s > kMaxSpacing) {
      std::ostringstream m;
      m << "pixel spacing " << s << " m is outside [" << kMinSpacing << ", " << kMaxSpacing << "] m";
      return m.str();
    }
  if (std::abs(g.origin_u) > kMaxOrigin || std::abs(g.origin_v) > kMaxOrigin || std::abs(g.slice_x) > kMaxOrigin)
    return "image origin farther than 10 m from the probe";
  if (!msgs::is_finite(msg.X_0_probe())) return "X_0_probe is not a finite pose with a unit quaternion";
  out.geometry = g;
  out.X_0_probe = msgs::to_eigen(msg.X_0_probe());
  out.image.create(g.height, g.width, CV_8UC1);
  if (bytes_per_pixel == 1) {
    std::memcpy(out.image.data, msg.data().data(), expected);
  } else {
    const std::uint8_t* src = msg.data().data();
    for (std::size_t i = 0, n = static_cast<std::size_t>(g.width) * g.height; i < n; ++i) out.image.data[i] = src[2 * i + 1];  // little endian: high byte
  }
  return {};
}

}  // namespace nsteer::target_tracker
