#include <nsteer/us_imager/igtl_image.hpp>

#include <cmath>
#include <sstream>

#include <Eigen/Core>

namespace nsteer::us_imager {
namespace {

namespace igtl = devices::igtl;

std::string scalar_name(std::uint8_t t) {
  switch (t) {
    case igtl::int8:
      return "int8";
    case igtl::uint8:
      return "uint8";
    case igtl::int16:
      return "int16";
    case igtl::uint16:
      return "uint16";
    case igtl::int32:
      return "int32";
    case igtl::uint32:
      return "uint32";
    case igtl::float32:
      return "float32";
    case igtl::float64:
      return "float64";
    default:
      return "type " + std::to_string(t);
  }
}

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// Direction of v within kMatrixAxisTolerance of +axis (0 x, 1 y, 2 z).
bool along(const Eigen::Vector3d& v, int axis) {
  const double norm = v.norm();
  if (!(norm > 0.0) || v[axis] <= 0.0) return false;
  Eigen::Vector3d off = v / norm;
  off[axis] = 0.0;
  return off.norm() <= kMatrixAxisTolerance;
}

// Geometry from the matrix; nullopt with *error when the matrix cannot be represented.
std::optional<ultrasound::ImageGeometry> matrix_geometry(const igtl::Image& im,
                                                         const ultrasound::ImageGeometry& configured,
                                                         std::string* error) {
  const auto& m = im.matrix;
  const Eigen::Vector3d t(m[0], m[1], m[2]), s(m[3], m[4], m[5]),
      p_probe_centre(m[9], m[10], m[11]);  // mm; n (thickness) unused
  if (!along(t, 1) || !along(s, 2)) {
    *error = "IMAGE matrix t = " + vec(t) + ", s = " + vec(s) +
             " mm is not an image of the probe y-z plane (columns along +y, rows along +z); "
             "set geometry_source: config if the server does not send the image-to-probe transform";
    return std::nullopt;
  }
  const double half_w = (im.size[0] - 1) / 2.0, half_h = (im.size[1] - 1) / 2.0;
  const Eigen::Vector3d p_probe_first = (p_probe_centre - t * half_w - s * half_h) * 1e-3;  // m, centre of pixel (0, 0)
  ultrasound::ImageGeometry g = configured;
  g.spacing_u = t.norm() * 1e-3;
  g.spacing_v = s.norm() * 1e-3;
  g.origin_u = p_probe_first.y();
  g.origin_v = p_probe_first.z();
  for (const double spacing : {g.spacing_u, g.spacing_v}) {
    if (spacing < 1e-6 || spacing > 0.01) {
      *error = "IMAGE matrix pixel spacing " + std::to_string(spacing) + " m is outside [1e-6, 0.01] m";
      return std::nullopt;
    }
  }
  g.slice_x = p_probe_first.x();  // the plane's probe x: UsImage.origin_x
  if (!(std::abs(g.slice_x) <= 0.5)) {
    *error = "IMAGE plane at probe x = " + std::to_string(g.slice_x) + " m is outside [-0.5, 0.5] m";
    return std::nullopt;
  }
  return g;
}

// The 3×3 part is identity or zero: what a sender with no image transform sends.
bool carries_no_geometry(const igtl::Image& im) {
  bool identity = true, zero = true;
  for (std::size_t k = 0; k < 9; ++k) {
    identity = identity && std::abs(im.matrix[k] - (k % 4 == 0 ? 1.0f : 0.0f)) <= 1e-6f;
    zero = zero && im.matrix[k] == 0.0f;
  }
  return identity || zero;
}

}  // namespace

std::optional<IgtlFrame> to_frame(const igtl::Image& im, const ultrasound::ImageGeometry& configured,
                                  GeometrySource source, std::string* error) {
  if (im.components != 1) {
    *error = "IMAGE has " + std::to_string(im.components) + " components (a scalar B-mode image is expected)";
    return std::nullopt;
  }
  if (im.size[2] != 1) {
    *error = "IMAGE is a volume of " + std::to_string(im.size[2]) + " slices (2D frames are expected)";
    return std::nullopt;
  }
  if (im.subvolume_size != im.size) {
    *error = "IMAGE is a partial update (subvolume " + std::to_string(im.subvolume_size[0]) + "x" +
             std::to_string(im.subvolume_size[1]) + " of " + std::to_string(im.size[0]) + "x" +
             std::to_string(im.size[1]) + "); whole images are expected";
    return std::nullopt;
  }
  if (im.scalar_type != igtl::uint8 && im.scalar_type != igtl::uint16) {
    *error = "IMAGE scalar type " + scalar_name(im.scalar_type) + " is not supported (uint8, uint16)";
    return std::nullopt;
  }
  IgtlFrame f;
  if (source == GeometrySource::config || carries_no_geometry(im)) {
    f.geometry = configured;
  } else {
    auto g = matrix_geometry(im, configured, error);
    if (!g) return std::nullopt;
    f.geometry = *g;
    f.geometry_from_matrix = true;
  }
  const int w = im.size[0], h = im.size[1];
  f.geometry.width = w;
  f.geometry.height = h;
  f.mono8.create(h, w, CV_8UC1);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::uint8_t* out = f.mono8.ptr<std::uint8_t>(0);  // continuous: just created
  if (im.scalar_type == igtl::uint8) {
    std::copy(im.data.begin(), im.data.begin() + static_cast<std::ptrdiff_t>(n), out);
  } else {
    const std::size_t high = im.endian == 1 ? 0 : 1;  // 1 big endian: high byte first
    for (std::size_t i = 0; i < n; ++i) out[i] = im.data[2 * i + high];
  }
  return f;
}

}  // namespace nsteer::us_imager
