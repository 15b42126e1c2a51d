// B-mode simulator: 2D slices of the probe's y–z plane (DESIGN.md §9).
//
// Convolution speckle model, baseband (complex) form:
//   s(p)    = sqrt(e(p)) · w(p)          complex scatterer amplitude at tissue point p
//   w(p)    = trilinear interpolation of i.i.d. uniform complex values on a lattice fixed in the
//             tissue frame (spacing scatterer_spacing), seeded: tissue motion moves the speckle
//             coherently
//   e(p)    = echogenicity map: background (liver: low-frequency heterogeneity, dark vessels),
//             spherical target of radius R (a slice at out-of-plane offset d cuts a disc of
//             radius sqrt(R² − d²)), needle echo where the needle lies within the beam's
//             elevation, followed by a reverberation tail (echoes every needle diameter deeper)
//   RF      = s ⊛ PSF, PSF Gaussian with σ axial (rows) and σ lateral (columns)
//   grey    = 255 · (20·log10(|RF| / ref) + DR) / DR, clamped to [0, 255]  (DR = 50 dB log compression)
// plus additive complex electronic noise (seeded per frame). ref is calibrated at construction
// so that the mean background sits at background_db.
//
// The tissue frame is F0 translated by the phantom displacement: p_tissue = p_0 − p_0_phantom.
// Hot path: the tissue's own part of the field (scatterers × background echogenicity) lies on a
// grid fixed in the tissue, so it is cached in tiles per whole-pixel position and reused while
// the image plane stays at the same place in the tissue (in-plane motion, fixed probe); the
// target, the needle, the PSF and the noise are applied every frame. render() allocates only
// when the tissue brings a new tile into view (at most max_cached_tiles, then the cache restarts).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <nsteer/ultrasound/image_geometry.hpp>

namespace nsteer::ultrasound {

struct TissueAppearance {
  std::string name = "gelatin";
  double scatterer_spacing = 0.15e-3;  // m, lattice of the scatterer field
  double background_db = -25.0;        // dB, mean background level relative to ref
  double target_echogenicity = 20.0;   // × background (Play-Doh target: hyperechoic)
  double target_edge_width = 0.1e-3;   // m, soft edge of the target's echogenicity
  double heterogeneity = 0.0;          // relative amplitude of the low-frequency echogenicity field
  double heterogeneity_scale = 4e-3;   // m, its lattice spacing
  int vessel_count = 0;                // dark tubes placed around the target (tissue frame)
  double vessel_echogenicity = 0.05;   // × background
  double vessel_radius_min = 1.0e-3;   // m
  double vessel_radius_max = 2.5e-3;   // m
  double noise_level = 0.05;           // electronic noise amplitude relative to the background rms

  static TissueAppearance gelatin();
  // Bovine liver in gelatin: lower target contrast, heterogeneous speckle, dark vessels.
  static TissueAppearance liver();
  // "gelatin" or "liver"; throws std::invalid_argument naming the preset otherwise.
  static TissueAppearance preset(std::string_view name);
};

struct SimulatorConfig {
  ImageGeometry geometry;
  TissueAppearance tissue = TissueAppearance::gelatin();
  double psf_sigma_axial = 0.2e-3;     // m (rows, probe z)
  double psf_sigma_lateral = 0.6e-3;   // m (columns, probe y)
  double dynamic_range_db = 50.0;      // log compression
  double elevation_sigma = 0.4e-3;     // m, beam thickness (out of plane) seen by the needle echo
  double needle_diameter = 0.55e-3;    // m
  double needle_echogenicity = 100.0;  // × background, amplitude² of the specular needle echo
  int reverberation_count = 4;         // echoes in the needle's comet tail
  double reverberation_decay = 0.6;    // amplitude ratio between successive echoes
  std::uint64_t seed = 1;              // scatterer field and vessels

  // Empty when usable; otherwise what is wrong.
  std::string check() const;
};

// The world as the probe sees it at one instant (all true values, SI, F0).
struct Scene {
  Eigen::Isometry3d X_0_probe = Eigen::Isometry3d::Identity();  // true probe pose
  Eigen::Vector3d p_0_phantom = Eigen::Vector3d::Zero();        // phantom displacement from rest
  Eigen::Vector3d p_0_target = Eigen::Vector3d::Zero();         // target centre
  double target_radius = 0.0;                                   // m; 0: no target
  std::vector<Eigen::Vector3d> needle_0;                        // needle centre line (may be empty)
};

class BModeSimulator {
 public:
  // Throws std::invalid_argument when the configuration is unusable (naming the field).
  explicit BModeSimulator(SimulatorConfig config);

  // Renders one 8-bit frame (CV_8UC1, height × width) into `image`. rng seeds the frame's
  // electronic noise (one draw per frame).
  void render(const Scene& scene, std::mt19937_64& rng, cv::Mat& image);

  const SimulatorConfig& config() const { return config_; }

  // Background tiles computed so far (each a cache miss of kTile × kTile grid nodes): for tests.
  std::uint64_t tiles_computed() const { return tiles_filled_; }

  // Radius (m) of the target's disc in the image for an out-of-plane offset d: sqrt(R² − d²), 0 if |d| ≥ R.
  static double slice_radius(double target_radius, double out_of_plane_offset);

 private:
  struct Vessel {
    Eigen::Vector3d p_tissue;  // a point on the axis
    Eigen::Vector3d axis;      // unit
    double radius;
  };
  // Background sample on the tissue-fixed grid: complex scatterer value, sqrt(echogenicity),
  // echogenicity (a cache entry).
  using Sample = cv::Vec4f;
  static constexpr int kTile = 32;               // px, side of a cached tile
  static constexpr std::size_t kMaxTiles = 256;  // 256 × 16 KiB: the cache restarts beyond that
  void fill_field(const Scene& scene);
  // Background of `count` grid nodes (iu0 + k, iv), k < count, into out (grid origin origin_).
  void background_row(std::int64_t iu0, std::int64_t iv, int count, Sample* out) const;
  void assemble_from_tiles(std::int64_t iu0, std::int64_t iv0);
  void convolve_psf();
  void add_needle(const Scene& scene);
  void place_vessels(const Eigen::Vector3d& p_tissue_target, double target_radius, const Eigen::Vector3d& u_dir,
                     const Eigen::Vector3d& v_dir);

  SimulatorConfig config_;
  double ref_power_ = 1.0;
  double background_rms_ = 1.0;
  bool vessels_placed_ = false;
  std::vector<Vessel> vessels_;
  cv::Mat field_;  // CV_32FC2, complex scatterer field on the offset grid (with the needle echo)
  cv::Mat rf_;     // CV_32FC2, RF at the pixels
  cv::Mat kernel_u_, kernel_v_;  // PSF kernels, shifted by the offsets
  double offset_u_ = 0.0, offset_v_ = 0.0;  // px, the field grid's offset from the pixels (fill_field)
  // Grid node (iu, iv) lies at origin_ + iu·du_ + iv·dv_ in the tissue frame.
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero(), du_ = Eigen::Vector3d::Zero(), dv_ = Eigen::Vector3d::Zero();
  cv::Mat background_;  // CV_32FC4 (Sample), the frame's background before the target
  // Tiles of the background keyed by tile (column, row) on the grid; valid for cache_origin_/du/dv.
  bool cache_valid_ = false;
  Eigen::Vector3d cache_origin_ = Eigen::Vector3d::Zero(), cache_du_ = Eigen::Vector3d::Zero(),
                  cache_dv_ = Eigen::Vector3d::Zero();
  std::unordered_map<std::uint64_t, std::size_t> tile_index_;
  std::vector<std::vector<Sample>> tiles_;
  std::uint64_t tiles_filled_ = 0;  // tiles computed since construction (cache misses)
};

}  // namespace nsteer::ultrasound
