// target_tracker over DDS: the real executable, started as `nsteer launch` would, gets a
// simulated frame on imaging/us_image and answers on imaging/target; SIGTERM stops it cleanly.
#include <csignal>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/testing/component.hpp>
#include <nsteer/ultrasound/bmode_simulator.hpp>

namespace nsteer::target_tracker {
namespace {

using namespace std::chrono_literals;
using namespace nsteer::testing;
using runtime::Qos;

TEST(TargetTrackerDds, AnswersAnImageWithItsTarget) {
  const int domain = unique_domain();
  LaunchConfig config;
  config.domain = domain;
  config.processes = {{"us", "local", {{"tracker", "target_tracker", "", "{init: detect}"}}}};
  TempLaunchFile file(config);
  auto tracker = start_process("nsteer_target_tracker", file, "us", domain);
  Probe probe(domain);

  ultrasound::SimulatorConfig cfg;
  ultrasound::BModeSimulator sim(cfg);
  ultrasound::Scene scene;
  scene.target_radius = 3e-3;
  scene.p_0_target = Eigen::Vector3d(0.0, 2e-3, 40e-3);  // X_0_probe = identity: F0 = probe frame
  std::mt19937_64 rng(1);
  cv::Mat image;
  sim.render(scene, rng, image);
  imaging::UsImage m;
  m.stamp(123'456'789);
  m.width(256);
  m.height(256);
  m.pixel_spacing_u(cfg.geometry.spacing_u);
  m.pixel_spacing_v(cfg.geometry.spacing_v);
  m.origin_u(cfg.geometry.origin_u);
  m.origin_v(cfg.geometry.origin_v);
  m.origin_x(cfg.geometry.slice_x);
  m.encoding(imaging::ENCODING_MONO8);
  m.X_0_probe(msgs::to_msg(Eigen::Isometry3d(Eigen::Isometry3d::Identity())));
  m.data().assign(image.data, image.data + image.total());
  // Match first: under a loaded parallel ctest the tracker process and DDS discovery can take
  // seconds (a 10 s publish_until without this wait failed once in three clean CI runs).
  probe.publish("imaging/us_image", Qos::image, m);
  ASSERT_TRUE(probe.wait_for_readers("imaging/us_image", 1, 30s)) << "the tracker never matched imaging/us_image\n"
                                                                   << tracker->err();
  auto target = probe.publish_until<imaging::UsImage, imaging::Target>(
      "imaging/us_image", Qos::image, m, "imaging/target", Qos::state,
      [&](const imaging::Target& t) { return t.stamp() == m.stamp(); }, 20s);
  ASSERT_TRUE(target.has_value()) << tracker->err();
  ASSERT_TRUE(target->valid()) << target->reason();
  EXPECT_LT((msgs::to_eigen(target->p_0_target()) - scene.p_0_target).norm(), 0.5e-3);
  tracker->signal(SIGTERM);
  EXPECT_EQ(tracker->wait_for_exit(5s), std::optional<int>(0));
}

}  // namespace
}  // namespace nsteer::target_tracker
