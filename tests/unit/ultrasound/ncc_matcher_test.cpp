// NccMatcher against the independent implementation it replaces, cv::matchTemplate(TM_CCOEFF_NORMED)
// (DFT-based at these sizes), on seeded random and speckle-like images.
#include <nsteer/ultrasound/detail/ncc_matcher.hpp>

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace nsteer::ultrasound::detail {
namespace {

cv::Mat random_image(int rows, int cols, std::mt19937_64& rng, int lo = 0, int hi = 255) {
  std::uniform_int_distribution<int> grey(lo, hi);
  cv::Mat m(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(grey(rng));
  return m;
}

void expect_same_map(const cv::Mat& window, const cv::Mat& templ) {
  NccMatcher matcher;
  matcher.set_template(templ);
  cv::Mat ours, reference;
  matcher.match(window, ours);
  cv::matchTemplate(window, templ, reference, cv::TM_CCOEFF_NORMED);
  ASSERT_EQ(ours.size(), reference.size());
  ASSERT_EQ(ours.type(), CV_32F);
  double max_diff = cv::norm(ours, reference, cv::NORM_INF);
  EXPECT_LT(max_diff, 1e-4);
  cv::Point ours_max, reference_max;
  cv::minMaxLoc(ours, nullptr, nullptr, nullptr, &ours_max);
  cv::minMaxLoc(reference, nullptr, nullptr, nullptr, &reference_max);
  EXPECT_EQ(ours_max, reference_max);
}

TEST(NccMatcher, MatchesOpenCvOnRandomImages) {
  std::mt19937_64 rng(3);
  for (int side : {7, 33, 41}) {
    const cv::Mat window = random_image(side + 20, side + 24, rng);
    expect_same_map(window, random_image(side, side, rng));
    // The template cut from the window: the peak is 1 at its position.
    const cv::Mat cut = window(cv::Rect(5, 9, side, side)).clone();
    expect_same_map(window, cut);
    NccMatcher matcher;
    matcher.set_template(cut);
    cv::Mat ours;
    matcher.match(window, ours);
    EXPECT_NEAR(ours.at<float>(9, 5), 1.0f, 1e-5);
  }
}

TEST(NccMatcher, SmoothedSpeckleAndSubWindowViews) {
  std::mt19937_64 rng(4);
  cv::Mat image = random_image(120, 120, rng, 20, 200), smooth;
  cv::GaussianBlur(image, smooth, cv::Size(0, 0), 2.0);
  // A non-continuous view, as the tracker passes image(window).
  expect_same_map(smooth(cv::Rect(30, 25, 53, 53)), smooth(cv::Rect(40, 38, 33, 33)).clone());
}

// Bright and wide enough that int32 lanes summed over all rows would overflow (2·50·375·255² > 2³¹).
TEST(NccMatcher, LargeBrightTemplateDoesNotOverflow) {
  std::mt19937_64 rng(6);
  const cv::Mat window = random_image(52, 3004, rng, 200, 255);
  expect_same_map(window, window(cv::Rect(2, 1, 3000, 50)).clone());
}

TEST(NccMatcher, FlatWindowOrTemplateGivesZero) {
  std::mt19937_64 rng(5);
  cv::Mat window = random_image(40, 40, rng);
  window(cv::Rect(0, 0, 20, 20)).setTo(90);  // flat where the first positions look
  const cv::Mat templ = random_image(11, 11, rng);
  NccMatcher matcher;
  matcher.set_template(templ);
  cv::Mat ours;
  matcher.match(window, ours);
  EXPECT_EQ(ours.at<float>(0, 0), 0.0f);
  matcher.set_template(cv::Mat(11, 11, CV_8UC1, cv::Scalar(7)));
  matcher.match(window, ours);
  EXPECT_EQ(cv::norm(ours, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace nsteer::ultrasound::detail
