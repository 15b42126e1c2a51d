// Cost of the ultrasound delay compensation (libs/estimation TargetPredictor) on eq. 19
// breathing (b = 15 / 7 mm) measured every 0.11 s with 0.3 mm noise, in steady state:
//   BM_TargetAddPredict/T  one imaging/target sample: add() (coefficient refit over the last
//                          3 periods, ≤ 60 s, plus the period search every 2 s, amortised) and
//                          one predict(); T = period in s.
//   BM_TargetPeriodSearch/T  one period search over the full 60 s buffer (~545 samples).
//   BM_TargetPredict       predict() alone (the 125 Hz controller call).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>

#include <nsteer/estimation/target_predictor.hpp>

namespace nsteer::estimation {
namespace {

constexpr double kFramePeriod = 0.11;  // s

class Feed {
 public:
  explicit Feed(double period) : period_(period) {}
  Eigen::Vector3d next(double& t) {
    t = t_;
    t_ += kFramePeriod;
    const double c = std::cos(std::numbers::pi * t / period_ - std::numbers::pi / 2);
    return Eigen::Vector3d(0.30 + 15e-3 * c * c + noise_(rng_), 0.05 + noise_(rng_),
                           0.10 + 7e-3 * c * c + noise_(rng_));
  }

 private:
  double period_;
  double t_ = 0.0;
  std::mt19937_64 rng_{42};
  std::normal_distribution<double> noise_{0.0, 0.3e-3};
};

// A predictor that has seen 90 s of motion (the buffer full, the period settled).
TargetPredictor warmed_up(Feed& feed) {
  TargetPredictor p;
  double t = 0.0;
  while (t < 90.0) p.add(t, feed.next(t));
  return p;
}

void BM_TargetAddPredict(benchmark::State& state) {
  Feed feed(static_cast<double>(state.range(0)));
  TargetPredictor p = warmed_up(feed);
  double t = 0.0;
  long compensated = 0, n = 0;
  const long searches0 = p.period_searches();
  for (auto _ : state) {
    const Eigen::Vector3d y = feed.next(t);
    p.add(t, y);
    const TargetPrediction pr = p.predict(t + 0.4);
    benchmark::DoNotOptimize(pr.p_0_target.data());
    compensated += pr.compensated ? 1 : 0;
    ++n;
  }
  state.counters["compensated"] = static_cast<double>(compensated) / static_cast<double>(n);
  state.counters["searches_per_add"] =
      static_cast<double>(p.period_searches() - searches0) / static_cast<double>(n);
  state.counters["samples"] = static_cast<double>(p.size());
}
BENCHMARK(BM_TargetAddPredict)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kMicrosecond);

void BM_TargetPeriodSearch(benchmark::State& state) {
  Feed feed(static_cast<double>(state.range(0)));
  TargetPredictor p = warmed_up(feed);
  for (auto _ : state) {
    p.estimate_period();
    benchmark::ClobberMemory();
  }
  state.counters["samples"] = static_cast<double>(p.size());
}
BENCHMARK(BM_TargetPeriodSearch)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kMicrosecond);

void BM_TargetPredict(benchmark::State& state) {
  Feed feed(10.0);
  TargetPredictor p = warmed_up(feed);
  double t = 90.0;
  for (auto _ : state) {
    t += 1.0 / 125.0;
    if (t > 90.5) t = 90.0;
    const TargetPrediction pr = p.predict(t);
    benchmark::DoNotOptimize(pr.p_0_target.data());
  }
}
BENCHMARK(BM_TargetPredict)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace nsteer::estimation
