// A replay-driven component test (replay_harness.hpp): the target tracker's recorded input
// images are replayed into a fresh tracker and its targets compared with the recorded ones.
//
// The recording is made here, in a SimExecutor, by the recorder's session (the same bytes
// `nsteer record` writes: CDR payloads, omgidl schemas, receive times) from the B-mode
// simulator and a tracker whose target we also perturb once, so the test shows it can fail.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/idl_texts.hpp>
#include <nsteer/recorder/session.hpp>
#include <nsteer/target_tracker/target_tracker_node.hpp>
#include <nsteer/ultrasound/bmode_simulator.hpp>

#include "replay_harness.hpp"

namespace nsteer {
namespace {

using runtime::Qos;
namespace fs = std::filesystem;

Eigen::Isometry3d probe_pose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = Eigen::Vector3d(0, 1, 0);
  X.linear().col(1) = Eigen::Vector3d(1, 0, 0);
  X.linear().col(2) = Eigen::Vector3d(0, 0, -1);
  X.translation() = Eigen::Vector3d(0.45, 0.02, 0.30);
  return X;
}

target_tracker::TargetTrackerNode::Params tracker_params(const ultrasound::SimulatorConfig& cfg,
                                                         const Eigen::Vector3d& p_probe_target, double radius) {
  const Eigen::Vector2d c = cfg.geometry.probe_to_pixel(p_probe_target);
  std::ostringstream s;
  s << "{init: config, center_px: [" << c.x() << ", " << c.y() << "], radius_px: " << radius / 0.25e-3
    << "}";
  runtime::ParamReader r(YAML::Load(s.str()), "test.yaml", "params");
  auto p = target_tracker::TargetTrackerNode::Params::load(r, "");
  r.finish();
  return p;
}

template <class T>
std::vector<std::uint8_t> cdr(const T& m) {
  std::vector<std::uint8_t> b;
  msgs::find_type(std::type_index(typeid(T)))->codec->serialize(&m, b);
  return b;
}

TEST(TrackerReplay, ReplayedImagesReproduceTheRecordedTargets) {
  const fs::path file = fs::temp_directory_path() / ("nsteer_tracker_replay_" + std::to_string(::getpid()) + ".mcap");
  const Eigen::Isometry3d X_0_probe = probe_pose();
  const Eigen::Vector3d p_probe_target(-17.5e-3, 4.9e-3, 44.0e-3);
  ultrasound::SimulatorConfig cfg;
  cfg.geometry.slice_x = p_probe_target.x();
  const auto params = tracker_params(cfg, p_probe_target, 3e-3);
  const int frames = 20;
  const std::uint32_t tampered = 7;  // this recorded target is moved by 1 mm after recording

  // 1. The run to record: simulator -> tracker, every image and target tapped to MCAP.
  {
    recorder::SessionOptions o;
    o.path = file.string();
    o.idl_for_type = [](const std::string& t) { return msgs::resolved_idl(msgs::find_type(t)->idl_module); };
    recorder::RecordingSession session(o);
    runtime::SimExecutor exec({.seed = 1, .codecs = &msgs::codecs()});
    auto& ctx = exec.make_context({"tracker", "target_tracker", "", ""});
    target_tracker::TargetTrackerNode node(ctx, params);
    auto& tap = exec.make_context({"tap", "test", "", ""});
    tap.subscribe<imaging::UsImage>("imaging/us_image", Qos::image, [&](const imaging::UsImage& m) {
      session.add({"imaging/us_image", "nsteer::imaging::UsImage", "sim", {}, cdr(m), exec.now()});
    });
    tap.subscribe<imaging::Target>("imaging/target", Qos::state, [&](imaging::Target t) {
      if (t.seq() == tampered) t.p_0_target().x(t.p_0_target().x() + 1e-3);
      session.add({"imaging/target", "nsteer::imaging::Target", "sim", {}, cdr(t), exec.now()});
    });
    auto images = tap.writer<imaging::UsImage>("imaging/us_image", Qos::image);
    ultrasound::BModeSimulator sim(cfg);
    std::mt19937_64 rng(7);
    cv::Mat image;
    for (int k = 0; k < frames; ++k) {
      const runtime::Nanos t = runtime::from_seconds(1.0 + 0.11 * k);
      exec.run_until(t);
      ultrasound::Scene scene;
      scene.X_0_probe = X_0_probe;
      scene.p_0_phantom = Eigen::Vector3d(0.0, 0.0, 1e-3 * std::sin(k * 0.3));
      scene.p_0_target = X_0_probe * p_probe_target + scene.p_0_phantom;
      scene.target_radius = 3e-3;
      sim.render(scene, rng, image);
      imaging::UsImage m;
      m.stamp(t);
      m.width(static_cast<std::uint32_t>(image.cols));
      m.height(static_cast<std::uint32_t>(image.rows));
      m.pixel_spacing_u(cfg.geometry.spacing_u);
      m.pixel_spacing_v(cfg.geometry.spacing_v);
      m.origin_u(cfg.geometry.origin_u);
      m.origin_v(cfg.geometry.origin_v);
      m.origin_x(cfg.geometry.slice_x);
      m.encoding(imaging::ENCODING_MONO8);
      m.X_0_probe(msgs::to_msg(X_0_probe));
      m.data().assign(image.data, image.data + image.total());
      images.write(m);
    }
    exec.run_for(runtime::from_seconds(0.5));
    session.close();
  }

  // 2. The replay-driven test: recorded images into a fresh tracker, outputs vs recorded outputs.
  const mcap::Reader rec = mcap::Reader::open(file.string());
  const auto inputs = testing::recorded<imaging::UsImage>(rec, "imaging/us_image");
  const auto expected = testing::recorded<imaging::Target>(rec, "imaging/target");
  ASSERT_EQ(inputs.size(), static_cast<std::size_t>(frames));
  ASSERT_EQ(expected.size(), static_cast<std::size_t>(frames));
  runtime::SimExecutor exec({.seed = 2, .codecs = &msgs::codecs()});
  auto& ctx = exec.make_context({"tracker", "target_tracker", "", ""});
  target_tracker::TargetTrackerNode node(ctx, params);
  auto& probe = exec.make_context({"replay", "test", "", ""});
  const auto outputs = testing::collect<imaging::Target>(probe, "imaging/target", Qos::state);
  testing::replay_into(exec, probe, inputs, "imaging/us_image", Qos::image);
  exec.run_for(runtime::from_seconds(0.5));
  ASSERT_EQ(outputs->size(), expected.size());
  int mismatches = 0;
  for (const auto& want : expected) {
    const imaging::Target* got = nullptr;
    for (const auto& o : *outputs) {
      if (o.stamp() == want.message.stamp()) got = &o;
    }
    ASSERT_NE(got, nullptr) << "no output for the image stamped " << want.message.stamp();
    EXPECT_EQ(got->valid(), want.message.valid());
    const double err = (msgs::to_eigen(got->p_0_target()) - msgs::to_eigen(want.message.p_0_target())).norm();
    const bool match = err < 1e-6;  // 1 µm: the tracker is deterministic for identical images
    if (want.message.seq() == tampered) {
      EXPECT_FALSE(match) << "the tampered target must be caught";
      EXPECT_NEAR(err, 1e-3, 1e-9);
    } else {
      EXPECT_TRUE(match) << "stamp " << want.message.stamp() << ": " << err * 1e3 << " mm";
    }
    mismatches += !match;
  }
  EXPECT_EQ(mismatches, 1);
  fs::remove(file);
}

}  // namespace
}  // namespace nsteer
