// The simulator as it was before its background cache (commit 1dc68e7, libs/ultrasound/src/
// bmode_simulator.cpp): every frame samples the whole field. Kept here, not in the library, as
// the second method the cached simulator is compared against (bmode_simulator_test.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <nsteer/ultrasound/bmode_simulator.hpp>

namespace nsteer::ultrasound::testing {
namespace reference_detail {

// splitmix64 finaliser: a well-mixed 64-bit hash of lattice coordinates.
inline std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

inline std::uint64_t lattice_hash(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  return mix(seed ^ (static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL) ^
             (static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL) ^
             (static_cast<std::uint64_t>(k) * 0x165667B19E3779F9ULL));
}

// Two uniform values in [-1, 1) from one hash.
inline void to_uniform2(std::uint64_t h, float& a, float& b) {
  constexpr float kScale = 1.0f / 2147483648.0f;  // 2^-31
  a = static_cast<float>(static_cast<std::uint32_t>(h)) * kScale - 1.0f;
  b = static_cast<float>(static_cast<std::uint32_t>(h >> 32)) * kScale - 1.0f;
}

// Trilinear interpolation of a hashed lattice at q (lattice units): complex (re, im).
inline void lattice_complex(const Eigen::Vector3d& q, std::uint64_t seed, float& re, float& im) {
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
             iz = static_cast<std::int64_t>(fz);
  const auto tx = static_cast<float>(q.x() - fx), ty = static_cast<float>(q.y() - fy),
             tz = static_cast<float>(q.z() - fz);
  re = 0.0f;
  im = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const float w = (dx ? tx : 1.0f - tx) * (dy ? ty : 1.0f - ty) * (dz ? tz : 1.0f - tz);
    float a, b;
    to_uniform2(lattice_hash(ix + dx, iy + dy, iz + dz, seed), a, b);
    re += w * a;
    im += w * b;
  }
}

// Real value noise in [-1, 1] (trilinear of a hashed lattice).
inline float value_noise(const Eigen::Vector3d& q, std::uint64_t seed) {
  float re, im;
  lattice_complex(q, seed, re, im);
  return re;
}

constexpr std::uint64_t kHeterogeneitySalt = 0x5151'7a7a'0101'2323ULL;
constexpr std::uint64_t kVesselSalt = 0x0bad'cafe'1234'5678ULL;

class ReferenceSimulator {
 public:
  explicit ReferenceSimulator(SimulatorConfig config) : config_(std::move(config)) {
    // Calibrate ref: mean RF power of pure background (no target, no needle, no noise).
    Scene empty;
    const TissueAppearance saved = config_.tissue;
    config_.tissue.heterogeneity = 0.0;
    config_.tissue.vessel_count = 0;
    fill_field(empty);
    config_.tissue = saved;
    convolve_psf();
    double sum = 0.0;
    for (int v = 0; v < rf_.rows; ++v) {
      const auto* row = rf_.ptr<cv::Vec2f>(v);
      for (int u = 0; u < rf_.cols; ++u) sum += double(row[u][0]) * row[u][0] + double(row[u][1]) * row[u][1];
    }
    const double mean_power = sum / static_cast<double>(rf_.total());
    background_rms_ = std::sqrt(mean_power);
    ref_power_ = mean_power / std::pow(10.0, config_.tissue.background_db / 10.0);
  }

  void render(const Scene& scene, std::mt19937_64& rng, cv::Mat& image) {
    const ImageGeometry& g = config_.geometry;
    const std::uint64_t noise_seed = rng() | 1ULL;
    fill_field(scene);
    add_needle(scene);
    convolve_psf();
    image.create(g.height, g.width, CV_8UC1);
    const float noise_amp = static_cast<float>(config_.tissue.noise_level * background_rms_);
    const auto inv_ref = static_cast<float>(1.0 / ref_power_);
    const auto dr = static_cast<float>(config_.dynamic_range_db);
    const float scale = 255.0f / dr;
    constexpr float kTenOverLn10 = 4.3429448190325175f;  // 10 / ln(10)
    for (int v = 0; v < g.height; ++v) {
      const auto* rf = rf_.ptr<cv::Vec2f>(v);
      auto* out = image.ptr<std::uint8_t>(v);
      for (int u = 0; u < g.width; ++u) {
        float nr, ni;
        to_uniform2(mix(noise_seed ^ (static_cast<std::uint64_t>(v) << 32 | static_cast<std::uint32_t>(u))),
                    nr, ni);
        const float re = rf[u][0] + noise_amp * nr, im = rf[u][1] + noise_amp * ni;
        const float power = std::max((re * re + im * im) * inv_ref, 1e-12f);
        const float db = kTenOverLn10 * std::log(power);
        const float grey = (db + dr) * scale;
        out[u] = static_cast<std::uint8_t>(std::min(255.0f, std::max(0.0f, grey) + 0.5f));
      }
    }
  }

 private:
  struct Vessel {
    Eigen::Vector3d p_tissue;
    Eigen::Vector3d axis;
    double radius;
  };
  static void shifted_gaussian(cv::Mat& kernel, double sigma, double offset) {
    const int half = static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    kernel.create(2 * half + 1, 1, CV_32F);
    double sum = 0.0;
    for (int m = 0; m <= 2 * half; ++m) {
      const double x = (half - m) - offset;
      const double w = std::exp(-0.5 * x * x / (sigma * sigma));
      kernel.at<float>(m) = static_cast<float>(w);
      sum += w;
    }
    kernel *= 1.0 / sum;
  }

  void convolve_psf() {
    const ImageGeometry& g = config_.geometry;
    shifted_gaussian(kernel_u_, config_.psf_sigma_lateral / g.spacing_u, offset_u_);
    shifted_gaussian(kernel_v_, config_.psf_sigma_axial / g.spacing_v, offset_v_);
    cv::sepFilter2D(field_, rf_, CV_32F, kernel_u_, kernel_v_, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  }

  void place_vessels(const Eigen::Vector3d& p_tissue_target, double target_radius,
                     const Eigen::Vector3d& u_dir, const Eigen::Vector3d& v_dir) {
    // Vessels cross the first image plane (as in a liver slice: dark ellipses) at random points
    // within ±20 mm of the target, clear of it; their axes are mostly normal to that plane.
    vessels_placed_ = true;
    vessels_.clear();
    std::mt19937_64 rng(config_.seed ^ kVesselSalt);
    std::uniform_real_distribution<double> pos(-20e-3, 20e-3);
    std::uniform_real_distribution<double> rad(config_.tissue.vessel_radius_min,
                                               config_.tissue.vessel_radius_max);
    std::normal_distribution<double> tilt(0.0, 0.4);
    const Eigen::Vector3d normal = u_dir.cross(v_dir).normalized();
    for (int n = 0, attempts = 0; n < config_.tissue.vessel_count && attempts < 1000; ++attempts) {
      Vessel vessel;
      vessel.p_tissue = p_tissue_target + u_dir * pos(rng) + v_dir * pos(rng);
      vessel.axis = (normal + u_dir * tilt(rng) + v_dir * tilt(rng)).normalized();
      vessel.radius = rad(rng);
      const Eigen::Vector3d d = p_tissue_target - vessel.p_tissue;
      const double axis_distance = (d - d.dot(vessel.axis) * vessel.axis).norm();
      if (axis_distance < target_radius + vessel.radius + 3e-3) continue;  // keep the target visible
      bool overlaps = false;
      for (const Vessel& other : vessels_)
        overlaps |= (other.p_tissue - vessel.p_tissue).norm() < other.radius + vessel.radius + 1e-3;
      if (overlaps) continue;
      vessels_.push_back(vessel);
      ++n;
    }
  }

  void fill_field(const Scene& scene) {
    const ImageGeometry& g = config_.geometry;
    field_.create(g.height, g.width, CV_32FC2);
    const TissueAppearance& t = config_.tissue;
    const double h = t.scatterer_spacing;
    const Eigen::Matrix3d& R = scene.X_0_probe.linear();
    // Tissue frame = F0 translated by the phantom displacement.
    const Eigen::Vector3d du = R * Eigen::Vector3d(0.0, g.spacing_u, 0.0);
    const Eigen::Vector3d dv = R * Eigen::Vector3d(0.0, 0.0, g.spacing_v);
    // The field is sampled on a grid offset by (offset_u_, offset_v_) ∈ [0, 1) px so that its
    // in-plane positions in the tissue frame are whole multiples of (du, dv): an in-plane tissue
    // motion then moves the samples by whole pixels (the same scatterer values, exactly coherent)
    // and convolve_psf() evaluates the PSF at the pixels, the sub-pixel rest. Sampling the 0.15 mm lattice
    // directly at the moving pixel centres aliases it: a half-pixel motion decorrelated the
    // speckle (NCC 0.4 between the frames at the true shift).
    const Eigen::Vector3d p_tissue_true_00 =
        scene.X_0_probe * g.pixel_to_probe(Eigen::Vector2d::Zero()) - scene.p_0_phantom;
    const double a_u = p_tissue_true_00.dot(du) / du.squaredNorm(),
                 a_v = p_tissue_true_00.dot(dv) / dv.squaredNorm();
    offset_u_ = std::ceil(a_u) - a_u;
    offset_v_ = std::ceil(a_v) - a_v;
    const Eigen::Vector3d p_tissue_00 = p_tissue_true_00 + offset_u_ * du + offset_v_ * dv;
    const bool has_target = scene.target_radius > 0.0;
    const Eigen::Vector3d p_tissue_target = scene.p_0_target - scene.p_0_phantom;
    if (!vessels_placed_ && t.vessel_count > 0) {
      place_vessels(
          has_target ? p_tissue_target : Eigen::Vector3d(p_tissue_00 + du * g.width / 2 + dv * g.height / 2),
          scene.target_radius, du.normalized(), dv.normalized());
    }
    const double R_t = scene.target_radius;
    const double edge = t.target_edge_width;
    const double outer2 = (R_t + edge) * (R_t + edge);
    const bool heterogeneous = t.heterogeneity > 0.0;
    const std::uint64_t het_seed = config_.seed ^ kHeterogeneitySalt;
    for (int v = 0; v < g.height; ++v) {
      auto* row = field_.ptr<cv::Vec2f>(v);
      for (int u = 0; u < g.width; ++u) {
        const Eigen::Vector3d p = p_tissue_00 + du * u + dv * v;
        float re, im;
        lattice_complex(p / h, config_.seed, re, im);
        double e = 1.0;
        if (heterogeneous) e *= 1.0 + t.heterogeneity * value_noise(p / t.heterogeneity_scale, het_seed);
        for (const Vessel& vessel : vessels_) {
          const Eigen::Vector3d d = p - vessel.p_tissue;
          const double r = (d - d.dot(vessel.axis) * vessel.axis).norm();
          if (r < vessel.radius) e *= t.vessel_echogenicity;
        }
        if (has_target) {
          const double d2 = (p - p_tissue_target).squaredNorm();
          if (d2 < outer2) {
            const double w = std::clamp((R_t - std::sqrt(d2)) / edge + 0.5, 0.0, 1.0);
            e = e * (1.0 - w) + t.target_echogenicity * w;
          }
        }
        const auto a = static_cast<float>(std::sqrt(e));
        row[u] = cv::Vec2f(a * re, a * im);
      }
    }
  }

  void add_needle(const Scene& scene) {
    if (scene.needle_0.size() < 2) return;
    const ImageGeometry& g = config_.geometry;
    const Eigen::Isometry3d X_probe_0 = scene.X_0_probe.inverse();
    const double step = 0.5 * std::min(g.spacing_u, g.spacing_v);
    const double r_needle = 0.5 * config_.needle_diameter;
    const double reach = r_needle + 3.0 * config_.elevation_sigma;
    const double amplitude = std::sqrt(config_.needle_echogenicity) * background_rms_ * step / g.spacing_u;
    const double tail_px = config_.needle_diameter / g.spacing_v;
    auto deposit = [this, &g](double u, double v, float a) {
      const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
      const auto tu = static_cast<float>(u - u0), tv = static_cast<float>(v - v0);
      for (int c = 0; c < 4; ++c) {
        const int uu = u0 + (c & 1), vv = v0 + (c >> 1);
        if (uu < 0 || vv < 0 || uu >= g.width || vv >= g.height) continue;
        const float w = ((c & 1) ? tu : 1.0f - tu) * ((c >> 1) ? tv : 1.0f - tv);
        field_.at<cv::Vec2f>(vv, uu)[0] += w * a;
      }
    };
    for (std::size_t i = 0; i + 1 < scene.needle_0.size(); ++i) {
      const Eigen::Vector3d a = X_probe_0 * scene.needle_0[i];
      const Eigen::Vector3d b = X_probe_0 * scene.needle_0[i + 1];
      const double length = (b - a).norm();
      const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / n);
        const double dx = std::abs(p.x() - g.slice_x);
        if (dx > reach) continue;
        const double out = std::max(0.0, dx - r_needle) / config_.elevation_sigma;
        const double weight = std::exp(-0.5 * out * out);
        const Eigen::Vector2d uv =
            g.probe_to_pixel(p) - Eigen::Vector2d(offset_u_, offset_v_);  // on the field's grid
        double echo = amplitude * weight;
        for (int m = 0; m <= config_.reverberation_count; ++m) {
          deposit(uv.x(), uv.y() + m * tail_px, static_cast<float>(echo));
          echo *= config_.reverberation_decay;
        }
      }
    }
  }

  SimulatorConfig config_;
  double ref_power_ = 1.0;
  double background_rms_ = 1.0;
  bool vessels_placed_ = false;
  std::vector<Vessel> vessels_;
  cv::Mat field_, rf_, kernel_u_, kernel_v_;
  double offset_u_ = 0.0, offset_v_ = 0.0;
};

}  // namespace reference_detail

using reference_detail::ReferenceSimulator;

}  // namespace nsteer::ultrasound::testing
