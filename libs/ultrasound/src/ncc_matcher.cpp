#include <nsteer/ultrasound/detail/ncc_matcher.hpp>

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace nsteer::ultrasound::detail {
namespace {

constexpr int kLanes = 8;  // int16 per 128-bit vector; template rows are padded to a multiple

// cross[p] = Σ_j Σ_k t[j·stride_t + k] w[j·stride_w + p + k], k < n_padded (a multiple of kLanes),
// for P consecutive positions p at once: each template vector is loaded once for the P of them.
// Each int32 lane gains ≤ 2·255² per vector product; the lanes are flushed into int64 every
// rows_per_flush rows so that they cannot overflow whatever the template size.
template <int P>
inline void cross_sums(const std::int16_t* t, int stride_t, const std::int16_t* w, int stride_w, int rows,
                       int n_padded, std::int64_t* cross) {
#if defined(__SSE2__)
  const int rows_per_flush = std::max(1, 16000 / (n_padded / kLanes));  // 16000·2·255² < 2³¹
  for (int p = 0; p < P; ++p) cross[p] = 0;
  for (int j0 = 0; j0 < rows; j0 += rows_per_flush) {
    const int j1 = std::min(rows, j0 + rows_per_flush);
    __m128i acc[P];
    for (int p = 0; p < P; ++p) acc[p] = _mm_setzero_si128();
    for (int j = j0; j < j1; ++j, t += stride_t, w += stride_w)
      for (int k = 0; k < n_padded; k += kLanes) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t + k));
        for (int p = 0; p < P; ++p) {
          const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(w + p + k));
          acc[p] = _mm_add_epi32(acc[p], _mm_madd_epi16(a, b));  // pairs of int16 products summed in int32
        }
      }
    for (int p = 0; p < P; ++p) {
      alignas(16) std::int32_t lanes[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(lanes), acc[p]);
      cross[p] += static_cast<std::int64_t>(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
    }
  }
#else
  for (int p = 0; p < P; ++p) {
    std::int64_t s = 0;
    const std::int16_t* tj = t;
    const std::int16_t* wj = w + p;
    for (int j = 0; j < rows; ++j, tj += stride_t, wj += stride_w)
      for (int k = 0; k < n_padded; ++k) s += static_cast<std::int32_t>(tj[k]) * wj[k];
    cross[p] = s;
  }
#endif
}

}  // namespace

void NccMatcher::set_template(const cv::Mat& templ) {
  CV_Assert(templ.type() == CV_8UC1 && !templ.empty());
  t_cols_ = templ.cols, t_rows_ = templ.rows;
  t_stride_ = (t_cols_ + kLanes - 1) / kLanes * kLanes;
  templ_.assign(static_cast<std::size_t>(t_stride_) * t_rows_, 0);
  double sum = 0.0, sum2 = 0.0;
  for (int y = 0; y < t_rows_; ++y) {
    const std::uint8_t* row = templ.ptr<std::uint8_t>(y);
    std::int16_t* out = templ_.data() + static_cast<std::size_t>(y) * t_stride_;
    for (int x = 0; x < t_cols_; ++x) {
      out[x] = row[x];
      sum += row[x];
      sum2 += static_cast<double>(row[x]) * row[x];
    }
  }
  const double n = static_cast<double>(t_cols_) * t_rows_;
  t_sum_ = sum;
  t_norm_ = std::sqrt(std::max(0.0, sum2 - sum * sum / n));
}

void NccMatcher::match(const cv::Mat& window, cv::Mat& result) {
  CV_Assert(!empty() && window.type() == CV_8UC1 && window.cols >= t_cols_ && window.rows >= t_rows_);
  const int cols = window.cols, rows = window.rows;
  const int out_cols = cols - t_cols_ + 1, out_rows = rows - t_rows_ + 1;
  result.create(out_rows, out_cols, CV_32F);
  // Rows padded so the last position's padded template row stays inside (the pad meets zeros).
  const int w_stride = cols + (t_stride_ - t_cols_);
  window_.assign(static_cast<std::size_t>(w_stride) * rows, 0);
  const auto stride = static_cast<std::size_t>(cols) + 1;
  sum_.assign(stride * (rows + 1), 0);
  sum2_.assign(stride * (rows + 1), 0);
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* row = window.ptr<std::uint8_t>(y);
    std::int16_t* out = window_.data() + static_cast<std::size_t>(y) * w_stride;
    std::int32_t run = 0;
    std::int64_t run2 = 0;
    const std::size_t above = static_cast<std::size_t>(y) * stride, here = above + stride;
    for (int x = 0; x < cols; ++x) {
      out[x] = row[x];
      run += row[x];
      run2 += static_cast<std::int32_t>(row[x]) * row[x];
      sum_[here + x + 1] = sum_[above + x + 1] + run;
      sum2_[here + x + 1] = sum2_[above + x + 1] + run2;
    }
  }
  const double n = static_cast<double>(t_cols_) * t_rows_;
  const double t_mean = t_sum_ / n;
  constexpr int kBlock = 4;  // positions per cross_sums call
  std::int64_t cross[kBlock];
  for (int y = 0; y < out_rows; ++y) {
    float* out = result.ptr<float>(y);
    const std::size_t top = static_cast<std::size_t>(y) * stride,
                      bottom = top + static_cast<std::size_t>(t_rows_) * stride;
    const std::int16_t* w_row = window_.data() + static_cast<std::size_t>(y) * w_stride;
    for (int x0 = 0; x0 < out_cols; x0 += kBlock) {
      const int block = std::min(kBlock, out_cols - x0);
      if (block == kBlock)
        cross_sums<kBlock>(templ_.data(), t_stride_, w_row + x0, w_stride, t_rows_, t_stride_, cross);
      else
        for (int p = 0; p < block; ++p)
          cross_sums<1>(templ_.data(), t_stride_, w_row + x0 + p, w_stride, t_rows_, t_stride_, cross + p);
      for (int p = 0; p < block; ++p) {
        const int x = x0 + p;
        const auto box = [&](const auto& s) {
          return static_cast<double>(s[bottom + x + t_cols_] - s[bottom + x] - s[top + x + t_cols_] +
                                     s[top + x]);
        };
        const double w_sum = box(sum_), w_sum2 = box(sum2_);
        const double w_var = w_sum2 - w_sum * w_sum / n;  // n × variance of the window
        // A flat window (n·variance ≤ 0.5 grey level², as OpenCV's cut-off) or template: R = 0.
        const double den = w_var > 0.5 ? std::sqrt(w_var) * t_norm_ : 0.0;
        const double num = static_cast<double>(cross[p]) - t_mean * w_sum;
        out[x] = den > 0.0 ? static_cast<float>(std::clamp(num / den, -1.0, 1.0)) : 0.0f;
      }
    }
  }
}

}  // namespace nsteer::ultrasound::detail
