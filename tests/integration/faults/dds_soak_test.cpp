// The real-time soak over DDS, short (dds_soak.hpp): ~6 s of repeated insertions, then the
// report's fields are checked — cycles counted at about the controller's rate, the period
// quantiles ordered and near the nominal 8 ms, an RSS for every node at start and end. Timing
// goals are not asserted here (a shared machine); the 10-minute run is nsteer_dds_soak.
#include "dds_soak.hpp"

namespace nsteer::testing {
namespace {

TEST(DdsSoak, ShortRunReportsLoopPeriodsMissedCyclesAndRss) {
  DdsSoakOptions o;
  o.seconds = 6.0;
  o.insert_s = 3.0;
  DdsSoak soak(o);
  const std::string report = soak.run();
  ASSERT_FALSE(report.empty()) << soak.why() << "\n" << soak.logs();
  std::printf("%s", report.c_str());
  const YAML::Node r = YAML::Load(report);
  EXPECT_EQ(r["error"].as<std::string>(), "");
  const double wall = r["wall_s"].as<double>();
  EXPECT_GE(wall, 6.0);
  EXPECT_GE(r["insertions"].as<int>(), 1);
  // Each retraction ends in IDLE (before the RETRACT fix it stalled at the NID's stroke end
  // with the tip in the tissue: the arm had put the NID tip on the surface).
  EXPECT_GE(r["retracted_to_idle"].as<int>(), 1);
  EXPECT_EQ(r["retract_stalls"].as<int>(), 0);
  const long cycles = r["cycles"].as<long>();
  const long lost = r["probe_lost_samples"].as<long>();
  const long missed = r["missed_cycles"].as<long>();
  // Every cycle of the run is a counted period, a missed cycle, or a sample the probe lost:
  // together about 125 per second of the run (the first and last harvest cut a little).
  EXPECT_NEAR(static_cast<double>(cycles + lost + missed), 125.0 * wall, 0.1 * 125.0 * wall);
  EXPECT_GE(missed, 0);
  const YAML::Node p = r["period_ms"];
  EXPECT_DOUBLE_EQ(p["nominal"].as<double>(), 8.0);
  EXPECT_NEAR(p["p50"].as<double>(), 8.0, 1.0);
  EXPECT_LE(p["p50"].as<double>(), p["p99"].as<double>());
  EXPECT_LE(p["p99"].as<double>(), p["max"].as<double>());
  const YAML::Node c = r["cycle_time_ms"];
  EXPECT_GT(c["p50"].as<double>(), 0.0);
  EXPECT_LE(c["p99"].as<double>(), c["max"].as<double>());
  const YAML::Node rss = r["rss_kb"];
  for (const char* node : {"sim_world", "phantom_motion", "robot_driver", "nid_driver", "em_tracker", "ft_sensor",
                           "us_imager", "target_tracker", "needle_estimator", "steering_controller"}) {
    ASSERT_TRUE(rss[node]) << node << " has no RSS";
    EXPECT_GT(rss[node]["start"].as<long>(), 1000) << node;
    EXPECT_GT(rss[node]["end"].as<long>(), 1000) << node;
  }
}

}  // namespace
}  // namespace nsteer::testing
