// Target tracker: the paper's Alg. 1 ("Star" algorithm) on 2D B-mode frames.
//
// Per frame, from the last centre c and radius r:
//   1. TEMPLATE_MATCHING: normalised cross-correlation (TM_CCOEFF_NORMED, detail/ncc_matcher.hpp) of the last
//      template (square patch of half side template_scale·r around c) over a search window of
//      ± search_margin around c; sub-pixel peak by a parabola through the NCC maximum.
//   2. N rays from the matched centre (sampled on the image smoothed by presmooth_sigma), θ_i = 2πi/N, each 2r long (TRACE_RAY).
//   3. EDGE_DETECTION on each ray in the radius band [band_min·r, band_max·r]: the step
//      S(s) = mean(I on [s − w, s)) − mean(I on [s, s + w)) (sign by polarity; bright
//      target: inside brighter), w = edge_window, that is strongest, optionally weighted by the
//      edge prior exp(−½((s − r)/(edge_prior·r))²) (edge_prior > 0; never on the first frame or
//      in detect(), where r is not yet a measured radius). The prior keeps a needle echo beside
//      the target from winning on the rays that meet it. It is centred on the template match, so
//      it relies on that match being within ~edge_prior·r of the target (libs/ultrasound/README.md).
//      An edge needs S ≥ min_step grey levels. Needle mask (needle_margin ≥ 0): a ray sample
//      beyond band_min·r − w whose mean over needle_window along the row exceeds the target's
//      interior (99th percentile at initialisation) + needle_margin is the needle's echo; the
//      step's outside window must end before it, and rays it covers are left out of the support.
//      edge_outside_darker (liver()): with a tracked radius, only candidates whose inside window is
//      brighter than every window beyond them up to the band's end (no dip before a brighter echo).
//   4. CIRCLE_FITTING: robust least squares (circle_fit.hpp) in metric in-plane coordinates
//      (anisotropic pixels are handled), giving the new c, r.
//   4b. Fusion (not in Alg. 1; center_gain, radius_gain < 1, e.g. TrackerConfig::liver()): the new
//      centre moves from the template match towards the fitted one by center_gain, the radius by
//      radius_gain (1, the default: the fitted circle as it is).
//   5. EXTRACT_PIXEL_PATCH at the new centre (sub-pixel, bilinear) → new template.
// Confidence = (inliers / N') · min(1, median inlier step / (step_ratio · reference step)),
// N' = N minus the rays the needle covered (at least N/2),
// the reference step being the median step at initialisation. A frame with confidence below
// confidence_min (or an implausible radius, or NCC below ncc_min) counts as low; after
// lost_after low frames in a row the tracker is lost: valid = false and no position is
// reported. While lost it tries to re-detect the target (detect(), radius within ±40 % of the
// last good one or of the initial circle's) and resumes when that succeeds
// with enough confidence.
// A low frame reports its circle (valid, with its confidence) only while it is a measurement:
// plausible radius, ≥ 3/4 of the rays inside the image, confidence ≥ confidence_min / 2;
// otherwise valid = false.
// A frame that fails validation (empty, wrong type or size, bad geometry) is rejected and the
// state is left unchanged.
// Hot path: track() allocates nothing after the first frame of a given template size.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <nsteer/ultrasound/circle_fit.hpp>
#include <nsteer/ultrasound/detail/ncc_matcher.hpp>
#include <nsteer/ultrasound/image_geometry.hpp>

namespace nsteer::ultrasound {

enum class Polarity { bright, dark, any };  // target brighter than its surroundings, darker, or either

struct TrackerConfig {
  int n_rays = 32;                  // N of Alg. 1 (4..512)
  double template_scale = 1.3;      // template half side / r
  double search_margin = 2.5e-3;    // m, template search ± around the last centre
  double band_min = 0.5;            // edge search band on each ray, × r
  double band_max = 1.5;
  double edge_window = 0.5e-3;      // m, half width w of the step filter
  double edge_prior = 0.25;         // σ of the edge prior around the tracked radius, × r (0: off)
  double presmooth_sigma = 0.5e-3;  // m, Gaussian smoothing of the rays' region before sampling (0: none)
  // Needle echo mask: a ray sample whose mean over needle_window along the rows (the needle lies
  // along them) exceeds the target's brightest interior so averaged (measured at initialisation)
  // by needle_margin grey levels is the needle's; the ray's edge search stops before it.
  double needle_margin = 8.0;       // grey levels (< 0: no mask)
  double needle_window = 3e-3;      // m, lateral averaging length
  // An edge's inside must be brighter (by polarity) than every edge_window-long stretch beyond it
  // up to the band's end; a candidate followed by something brighter is a dip inside the target,
  // not its boundary (the needle's reverberation tail near its tip, where the lateral mean stays
  // below the mask's level, hides the boundary so). Off by default; on in liver().
  bool edge_outside_darker = false;
  double min_step = 4.0;            // grey levels, weakest accepted edge
  double detect_min_contrast = 25.0; // grey levels, disc-minus-annulus contrast a detection needs
  double step_ratio = 0.5;          // confidence reaches 1 at this fraction of the reference step
  double confidence_min = 0.5;      // below: a low-confidence frame
  double ncc_min = 0.2;             // NCC peak below this: a low-confidence frame
  int lost_after = 3;               // K: consecutive low frames before valid = false
  double radius_min = 0.75e-3;      // m, plausible in-plane radius range
  double radius_max = 8e-3;
  Polarity polarity = Polarity::bright;
  CircleFitOptions fit;
  // Temporal fusion of the frame's circle with the template match (1: the circle alone, Alg. 1 as
  // published). New centre = match + center_gain·(fitted centre − match), new radius =
  // r + radius_gain·(fitted radius − r). The match is the last centre moved by the speckle's
  // displacement (its error is the last centre's error), so an edge error of one frame enters the
  // track with weight center_gain and decays over ~1/center_gain frames; a drift of the match
  // itself is corrected at that rate.
  double center_gain = 1.0;         // (0, 1]
  double radius_gain = 1.0;         // (0, 1]

  std::string check() const;  // empty when usable
  // The settings for heterogeneous tissue (the liver phantom): fusion 0.2 / 0.2, edge prior 0.2,
  // consensus band of the fit 0.5 mm, edge_outside_darker; the rest as the defaults. Why and what it costs in gelatin:
  // libs/ultrasound/README.md ("Liver settings").
  static TrackerConfig liver();
};

enum class TrackStatus {
  tracked,         // confident measurement
  low_confidence,  // measurement below confidence_min, still within the K-frame grace
  lost,            // K low frames in a row: no position
  rejected,        // the frame failed validation; tracker state unchanged
  not_initialised  // no initial circle yet (detection failed on this frame)
};

std::string_view to_string(TrackStatus status);

struct TrackResult {
  TrackStatus status = TrackStatus::not_initialised;
  bool valid = false;                // position fields usable
  double confidence = 0.0;           // [0, 1]
  double ncc = 0.0;                  // template-matching peak
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  double radius = 0.0;               // m, in the image plane
  double radius_px = 0.0;            // px along u (radius / spacing_u)
  Eigen::Vector3d p_probe = Eigen::Vector3d::Zero();  // m, centre in the probe frame
  Eigen::Vector2d match_px = Eigen::Vector2d::Zero();       // this frame's template match (the rays' origin)
  Eigen::Vector2d fit_center_px = Eigen::Vector2d::Zero();  // this frame's fitted circle, before the fusion
  double fit_radius = 0.0;                                   // m, idem (0: no fit)
  int frames_below_threshold = 0;
  std::vector<Eigen::Vector2d> ray_end_px;  // one per ray (overlay)
  std::vector<Eigen::Vector2d> edge_px;     // one per ray; meaningful where edge_found
  std::vector<bool> edge_found;
  std::vector<bool> edge_inlier;
  std::string reason;                // why valid is false or the frame was rejected
};

struct Circle {
  Eigen::Vector2d center_px;
  double radius_px;  // along u
};

class TargetTracker {
 public:
  // Throws std::invalid_argument when config.check() fails.
  explicit TargetTracker(TrackerConfig config);

  // Alg. 1 INITIALIZE_TRACKING from a given circle (centre and radius in pixels); the template is
  // taken from the first frame tracked.
  void initialise(const Circle& circle);
  // Or detect the target in the first frame tracked (radius_min..radius_max).
  void initialise_by_detection() { pending_ = std::nullopt; initialised_ = false; detect_first_ = true; }
  bool initialised() const { return initialised_; }

  // One frame: CV_8UC1, geometry.height × geometry.width. The result refers to internal storage
  // valid until the next call.
  const TrackResult& track(const cv::Mat& image, const ImageGeometry& geometry);

  // Finds one circular blob of radius in [radius_min, radius_max] (m): difference-of-Gaussians
  // peak, then two ray/fit refinements. std::nullopt when no confident circle is found.
  std::optional<Circle> detect(const cv::Mat& image, const ImageGeometry& geometry);

  const TrackerConfig& config() const { return config_; }

 private:
  // Rays + edges + fit from centre c (px) and radius r (m). Fills result_ overlays; returns the fit
  // and the confidence.
  // use_prior: weight the steps by the edge prior around r (r is a tracked radius).
  CircleFit star(const cv::Mat& image, const ImageGeometry& g, const Eigen::Vector2d& c_px, double r, bool use_prior,
                 double& confidence, double& median_step);
  bool match_template(const cv::Mat& image, Eigen::Vector2d& c_px, double& ncc);
  void extract_template(const cv::Mat& image, const Eigen::Vector2d& c_px, double r_px);
  void fill_position(const ImageGeometry& g);

  TrackerConfig config_;
  bool initialised_ = false;
  bool detect_first_ = false;
  std::optional<Circle> pending_;    // initial circle waiting for its first frame
  bool lost_ = false;
  Eigen::Vector2d center_px_ = Eigen::Vector2d::Zero();
  double radius_ = 0.0;              // m
  double last_good_radius_ = 0.0;    // m
  double initial_radius_ = 0.0;      // m, the given or first detected circle's
  double reference_step_ = 0.0;      // grey levels
  int below_ = 0;
  int rays_inside_ = 0;               // rays of the last star() whose band lies inside the image
  int rays_masked_ = 0;               // rays of the last star() whose band the needle echo covered
  double needle_level_ = 0.0;         // grey, lateral mean above which a sample is the needle (0: none yet)
  void lateral_sums(const cv::Mat& image, const cv::Rect& roi, const ImageGeometry& g);
  void lateral_window(int u, int v, int cols, int& sum, int& count) const;
  double needle_level_at(const cv::Mat& image, const ImageGeometry& g, const Eigen::Vector2d& c_px, double r);
  int search_margin_px_ = 10;
  cv::Mat template_;                 // CV_8UC1
  detail::NccMatcher matcher_;       // NCC of template_ (TM_CCOEFF_NORMED)
  cv::Mat ncc_map_;                  // CV_32F
  cv::Mat smooth_;                   // CV_8UC1, smoothed around the rays
  cv::Mat lateral_;                  // CV_32S, running row sums around the rays (needle mask)
  int lateral_u0_ = 0, lateral_half_ = 0;  // first column of those sums, half window (px)
  std::vector<float> interior_;      // lateral means inside the target (needle_level_)
  TrackResult result_;
  std::vector<Eigen::Vector2d> edge_yz_;  // metric edge points for the fit
  std::vector<bool> fit_inlier_;
  std::vector<int> fit_ray_;              // ray index of each fitted point
  std::vector<double> steps_;
  std::vector<float> profile_;
  std::vector<double> cumsum_;
  std::vector<double> prior_weight_;      // edge prior per ray sample
  std::vector<double> beyond_;            // edge_outside_darker: brightest window from each sample on
};

}  // namespace nsteer::ultrasound
