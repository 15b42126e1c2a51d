// Normalised cross-correlation of an 8-bit template over an 8-bit window, the same map as
// cv::matchTemplate(..., cv::TM_CCOEFF_NORMED):
//   R(x, y) = Σ T'(i, j) I'(x + i, y + j) / sqrt(Σ T'² · Σ I'²),
// T' = T − mean T, I' = I − mean of I under the template at (x, y).
// Computed directly: Σ T·I in exact integer arithmetic (int16 products summed in int32 lanes,
// SSE2 pmaddwd; scalar elsewhere), window sums Σ I and Σ I² from integral images, so
// Σ T'I' = Σ T·I − Σ T · Σ I / n. Why not cv::matchTemplate: for the tracker's sizes (template
// ~33 px, search ± 10 px) it goes through a DFT and was ~2/3 of a tracked frame.
// Like OpenCV, a window (or template) with no variance gives R = 0. Storage grows to the largest
// template and window seen; set_template() and match() allocate nothing after that.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace nsteer::ultrasound::detail {

class NccMatcher {
 public:
  // templ: CV_8UC1, continuous or not. Copies it.
  void set_template(const cv::Mat& templ);
  bool empty() const { return t_cols_ == 0; }
  // window: CV_8UC1, at least the template's size. result: CV_32F, (rows − th + 1) × (cols − tw + 1).
  void match(const cv::Mat& window, cv::Mat& result);

 private:
  int t_cols_ = 0, t_rows_ = 0;
  int t_stride_ = 0;                  // t_cols_ rounded up to the vector width
  std::vector<std::int16_t> templ_;   // row-major t_rows_ × t_stride_, zero-padded
  double t_sum_ = 0.0;                // Σ T
  double t_norm_ = 0.0;               // sqrt(Σ T'²)
  std::vector<std::int16_t> window_;  // row-major copy of the window
  std::vector<std::int32_t> sum_;     // integral of I, (rows + 1) × (cols + 1)
  std::vector<std::int64_t> sum2_;    // integral of I²
};

}  // namespace nsteer::ultrasound::detail
