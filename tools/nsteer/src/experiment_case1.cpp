// `nsteer experiment case1`: the paper's Case I (Table I) in virtual time — target tracking in
// 2D US images of a phantom moving by eq. 19 (15 mm along F0 x, 7 mm along F0 z, T = 5 s).
// Per target of Table I (positions in the probe frame, 4–8 mm diameters) one SimExecutor run:
// a truth publisher (1 kHz), us_imager (sim backend: a frame every 110 ms, 450 ms latency as
// measured in the paper's Case I) and target_tracker, every message through CDR. Error = |tracked
// − true| in F0 at the image stamp (latency removed, as in Table I); raw error at reception.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <nsteer/cli/experiment.hpp>
#include <nsteer/estimation/target_predictor.hpp>
#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/sim_executor.hpp>
#include <nsteer/sim/breathing_motion.hpp>
#include <nsteer/target_tracker/target_tracker_node.hpp>
#include <nsteer/us_imager/us_imager_node.hpp>

namespace nsteer::cli {
namespace {

using runtime::Nanos;
using runtime::Qos;

struct TableTarget {
  Eigen::Vector3d p_probe_mm;
  double diameter_mm;
};
// Table I positions; the paper gives no diameters, only "4–8 mm": ours.
const TableTarget kTargets[5] = {{{-17.5, 4.9, 64.4}, 5.0},
                                 {{-18.3, 4.9, 44.0}, 8.0},
                                 {{-13.5, 11.6, 24.3}, 6.0},
                                 {{-18.4, 7.5, 54.2}, 4.0},
                                 {{-30.6, 10.9, 34.3}, 7.0}};

Eigen::Isometry3d probe_pose() {  // DESIGN §10: looking down, image columns along F0 x
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = Eigen::Vector3d(0, 1, 0);
  X.linear().col(1) = Eigen::Vector3d(1, 0, 0);
  X.linear().col(2) = Eigen::Vector3d(0, 0, -1);
  X.translation() = Eigen::Vector3d(0.45, 0.0, 0.30);
  return X;
}

struct Sample {
  double t_stamp, t_receive;
  bool valid;
  Eigen::Vector3d p_0_tracked, p_0_true_at_stamp, p_0_true_at_receive;
  bool compensated = false;         // the online prediction to the reception time was trusted
  Eigen::Vector3d p_0_predicted;    // estimation::TargetPredictor at t_receive (delay compensation)
};

struct Trial {
  std::vector<Sample> samples;
  imaging::UsImage frame;  // one frame with its target, for the Fig. 3 plot
  imaging::Target frame_target;
};

std::string yaml_number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string yaml_pair(double a, double b) {
  std::ostringstream s;
  s.precision(17);
  s << "[" << a << ", " << b << "]";
  return s.str();
}

std::string yaml_map(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::ostringstream s;
  s << "{";
  for (std::size_t i = 0; i < kv.size(); ++i) s << (i ? ", " : "") << kv[i].first << ": " << kv[i].second;
  s << "}";
  return s.str();
}

Trial run_trial(const TableTarget& target, const std::string& phantom, std::uint64_t seed, double period,
                double duration) {
  const Eigen::Isometry3d X_0_probe = probe_pose();
  const Eigen::Vector3d p_probe = target.p_probe_mm * 1e-3;
  const double radius = 0.5e-3 * target.diameter_mm;
  const sim::BreathingMotion motion(Eigen::Vector3d::Zero(), Eigen::Vector3d(15e-3, 0.0, 7e-3), period);
  auto p_0_true = [&](double t) { return Eigen::Vector3d(X_0_probe * p_probe + motion.position(t)); };

  runtime::SimExecutor exec({.seed = seed, .codecs = &msgs::codecs()});
  runtime::ParamReader imager_params(
      YAML::Load(yaml_map({{"phantom", phantom}, {"seed", std::to_string(seed)}, {"latency_s", "0.45"},
                           {"slice_x_m", yaml_number(p_probe.x())}})),
      "case1", "us_imager");
  auto& imager_ctx = exec.make_context({"imager", "us_imager", "sim", "sim"});
  us_imager::UsImagerNode imager(imager_ctx, us_imager::UsImagerNode::Params::load(imager_params, "sim"));
  ultrasound::ImageGeometry g;
  g.slice_x = p_probe.x();
  const Eigen::Vector2d c_px = g.probe_to_pixel(p_probe);
  runtime::ParamReader tracker_params(
      YAML::Load(yaml_map({{"init", "config"}, {"center_px", yaml_pair(c_px.x(), c_px.y())},
                           {"radius_px", yaml_number(radius / g.spacing_u)},
                           {"settings", phantom == "liver" ? "liver" : "default"}})),
      "case1", "target_tracker");
  auto& tracker_ctx = exec.make_context({"tracker", "target_tracker", "", "sim"});
  target_tracker::TargetTrackerNode tracker(tracker_ctx, target_tracker::TargetTrackerNode::Params::load(tracker_params, ""));

  auto& world = exec.make_context({"world", "case1", "", "sim"});
  auto truth_out = world.writer<sim::SimTruth>("sim/truth", Qos::state);
  world.every(runtime::from_seconds(0.001), [&] {
    const double t = runtime::to_seconds(world.now());
    sim::SimTruth truth;
    truth.stamp(world.now());
    truth.X_0_probe(msgs::to_msg(X_0_probe));
    truth.p_0_phantom(msgs::to_msg(motion.position(t)));
    truth.v_0_phantom(msgs::to_msg(motion.velocity(t)));
    truth.p_0_target(msgs::to_msg(p_0_true(t)));
    truth.target_radius(radius);
    truth_out.write(truth);
  });
  Trial trial;
  std::vector<imaging::UsImage> images;
  // Online delay compensation as steering_controller does it: every valid target into the
  // predictor, predicted to the moment it is received.
  estimation::TargetPredictor predictor;
  world.subscribe<imaging::UsImage>("imaging/us_image", Qos::image, [&](const imaging::UsImage& m) {
    if (images.size() < 40) images.push_back(m);
  });
  world.subscribe<imaging::Target>("imaging/target", Qos::state, [&](const imaging::Target& m, const runtime::SampleInfo& i) {
    Sample s;
    s.t_stamp = runtime::to_seconds(m.stamp());
    s.t_receive = runtime::to_seconds(i.receive_time);
    s.valid = m.valid();
    s.p_0_tracked = msgs::to_eigen(m.p_0_target());
    s.p_0_true_at_stamp = p_0_true(s.t_stamp);
    s.p_0_true_at_receive = p_0_true(s.t_receive);
    if (s.valid) predictor.add(s.t_stamp, s.p_0_tracked);
    const estimation::TargetPrediction pred = predictor.predict(s.t_receive);
    s.compensated = s.valid && pred.compensated;
    s.p_0_predicted = pred.p_0_target;
    trial.samples.push_back(s);
    if (trial.frame.data().empty() && m.valid() && s.t_stamp > 0.3 * period)
      for (const auto& im : images)
        if (im.stamp() == m.stamp()) trial.frame = im, trial.frame_target = m;
  });
  exec.run_until(runtime::from_seconds(duration));
  exec.shutdown();
  return trial;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / static_cast<double>(v.size());
}
double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() < 2 ? NAN : std::sqrt(s / static_cast<double>(v.size() - 1));
}

std::string fmt(double v, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

int case1_main(const Args& in) {
  Args args = in;
  std::string out = take_option(args, "--out", "");
  const std::string phantom = take_option(args, "--phantom", "gelatin");
  const double seed = take_number(args, "--seed", 1);
  const double period = take_number(args, "--period", 5.0);
  const double duration = take_number(args, "--duration", 20.0);
  reject_unknown_options(args);
  if (phantom != "gelatin" && phantom != "liver") throw UsageError("--phantom must be gelatin or liver, got '" + phantom + "'");
  if (!(period > 0.0) || !(duration > 1.0)) throw UsageError("--period must be > 0 and --duration > 1 s");
  if (out.empty()) out = default_run_dir("case1");
  try {
    make_output_dir(out);
  } catch (const std::exception& e) {
    std::cerr << "nsteer experiment case1: " << e.what() << "\n";
    return 1;
  }
  Json json = Json::object();
  json.set("case", "case1");
  json.set("phantom", phantom);
  json.set("period_s", period);
  json.set("duration_s", duration);
  Json trials = Json::array();
  std::vector<double> all_errors;
  std::ostringstream head;
  head << "# Case I — target tracking (" << phantom << ", T = " << fmt(period, 0) << " s, seed " << fmt(seed, 0)
       << ")\n\n| # | x (mm) | y (mm) | z (mm) | diameter (mm) | Error (mm) | Mean (mm) |\n|---|---|---|---|---|---|---|\n";
  std::string table = head.str();
  std::vector<std::string> rows;
  Trial first;
  for (int k = 0; k < 5; ++k) {
    const TableTarget& tt = kTargets[k];
    Trial trial;
    try {
      trial = run_trial(tt, phantom, static_cast<std::uint64_t>(seed) * 100 + static_cast<std::uint64_t>(k) + 1, period, duration);
    } catch (const std::exception& e) {
      std::cerr << "nsteer experiment case1: target " << k + 1 << ": " << e.what() << "\n";
      return 1;
    }
    std::vector<double> errors, raw, latency, predicted;
    std::size_t invalid = 0;
    for (const auto& s : trial.samples) {
      if (!s.valid) {
        ++invalid;
        continue;
      }
      errors.push_back((s.p_0_tracked - s.p_0_true_at_stamp).norm() * 1e3);
      raw.push_back((s.p_0_tracked - s.p_0_true_at_receive).norm() * 1e3);
      latency.push_back(s.t_receive - s.t_stamp);
      if (s.compensated) predicted.push_back((s.p_0_predicted - s.p_0_true_at_receive).norm() * 1e3);
    }
    all_errors.insert(all_errors.end(), errors.begin(), errors.end());
    Json t = Json::object();
    Json pos = Json::array();
    for (int i = 0; i < 3; ++i) pos.push(tt.p_probe_mm[i]);
    t.set("target_mm", pos);
    t.set("diameter_mm", tt.diameter_mm);
    t.set("error_mm_mean", mean(errors));
    t.set("error_mm_std", stddev(errors));
    t.set("latency_s", mean(latency));
    t.set("raw_error_mm_mean", mean(raw));
    // Online-predicted error: |prediction to the reception time − true position then|, over the
    // frames after the predictor's warm-up (predicted_frames of them).
    t.set("predicted_error_mm_mean", mean(predicted));
    t.set("predicted_frames", static_cast<double>(predicted.size()));
    t.set("frames", static_cast<double>(trial.samples.size()));
    t.set("frames_invalid", static_cast<double>(invalid));
    trials.push(t);
    std::ostringstream row;
    row << "| " << k + 1 << " | " << fmt(tt.p_probe_mm.x()) << " | " << fmt(tt.p_probe_mm.y()) << " | " << fmt(tt.p_probe_mm.z())
        << " | " << fmt(tt.diameter_mm, 0) << " | " << fmt(mean(errors)) << " ± " << fmt(stddev(errors)) << " |";
    rows.push_back(row.str());
    std::printf("target %d: error %.2f ± %.2f mm (raw %.2f mm, online-predicted %.2f mm over %zu frames), latency %.3f s, "
                "%zu frames, %zu invalid\n",
                k + 1, mean(errors), stddev(errors), mean(raw), mean(predicted), predicted.size(), mean(latency),
                trial.samples.size(), invalid);
    if (k == 0) first = trial;
  }
  json.set("trials", trials);
  json.set("mean_error_mm", mean(all_errors));
  json.set("std_error_mm", stddev(all_errors));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    table += rows[i];
    if (i == 0) {
      table += " ";
      table += fmt(mean(all_errors));
      table += " ± ";
      table += fmt(stddev(all_errors));
    }
    table += " |\n";
  }
  table += "\nError: mean over time of |tracked − true| in F0 at the image's acquisition stamp (latency removed, as in\n"
           "the paper's Table I). Paper: 0.7 ± 0.7 mm over the five trials.\n";
  write_text_file(out + "/results.json", json.dump() + "\n");
  write_text_file(out + "/table.md", table);

  // Plot data: Fig. 5 (trial 1) and Fig. 3 / 6 (one annotated frame of trial 1).
  std::ostringstream track;
  track << "# t_receive_s true_x_mm true_z_mm tracked_x_mm tracked_z_mm t_stamp_s\n";
  const Eigen::Vector3d rest = first.samples.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(probe_pose() * (kTargets[0].p_probe_mm * 1e-3));
  for (const auto& s : first.samples) {
    if (!s.valid) continue;
    track << s.t_receive << " " << (s.p_0_true_at_receive.x() - rest.x()) * 1e3 << " " << (s.p_0_true_at_receive.z() - rest.z()) * 1e3
          << " " << (s.p_0_tracked.x() - rest.x()) * 1e3 << " " << (s.p_0_tracked.z() - rest.z()) * 1e3 << " " << s.t_stamp << "\n";
  }
  write_text_file(out + "/fig5_track.dat", track.str());
  std::string script =
      "set terminal pngcairo size 900,600 noenhanced\nset output 'fig5_tracking.png'\nset multiplot layout 2,1 title 'Case I, target 1: "
      "tracked vs true displacement (F0)'\nset ylabel 'x (mm)'\nset grid\nplot 'fig5_track.dat' u 1:2 w l lw 2 t 'true', '' u 1:4 "
      "w lp pt 7 ps 0.5 t 'tracked (at reception)', '' u 6:4 w p pt 6 ps 0.6 t 'tracked (at stamp)'\nset xlabel 't (s)'\nset ylabel "
      "'z (mm)'\nplot 'fig5_track.dat' u 1:3 w l lw 2 t 'true', '' u 1:5 w lp pt 7 ps 0.5 t 'tracked (at reception)', '' u 6:5 w p pt "
      "6 ps 0.6 t 'tracked (at stamp)'\nunset multiplot\n";
  if (!first.frame.data().empty()) {
    std::ostringstream img, rays, edges;
    const auto w = first.frame.width(), h = first.frame.height();
    for (std::uint32_t v = 0; v < h; ++v) {
      for (std::uint32_t u = 0; u < w; ++u) img << static_cast<int>(first.frame.data()[v * w + u]) << (u + 1 < w ? " " : "\n");
    }
    const auto& t = first.frame_target;
    for (std::size_t i = 0; i < t.rays_end_px().size(); ++i) {
      rays << t.center_px().u() << " " << t.center_px().v() << "\n" << t.rays_end_px()[i].u() << " " << t.rays_end_px()[i].v() << "\n\n";
      edges << t.edges_px()[i].u() << " " << t.edges_px()[i].v() << " " << (t.edge_inlier()[i] ? 1 : 0) << "\n";
    }
    write_text_file(out + "/fig3_frame.dat", img.str());
    write_text_file(out + "/fig3_rays.dat", rays.str());
    write_text_file(out + "/fig3_edges.dat", edges.str());
    std::ostringstream gp;
    gp << "reset\nset terminal pngcairo size 700,700 noenhanced\nset output 'fig3_frame.png'\n"
       << "set title 'Alg. 1 on one frame: rays (blue), edges (yellow: inliers, red: rejected), fitted circle (green)'\n"
       << "set size ratio -1\nset xrange [-0.5:" << w - 0.5 << "]\nset yrange [" << h - 0.5 << ":-0.5]\n"
       << "unset key\nset palette grey\nunset colorbox\nset parametric\nset trange [0:2*pi]\n"
       << "plot 'fig3_frame.dat' matrix w image, 'fig3_rays.dat' u 1:2 w l lc rgb '#3070ff', "
       << "'fig3_edges.dat' u 1:($3>0?$2:1/0) w p pt 7 ps 0.8 lc rgb '#ffd000', "
       << "'' u 1:($3>0?1/0:$2) w p pt 7 ps 0.8 lc rgb '#ff3030', "
       << t.center_px().u() << "+" << t.radius_px() << "*cos(t), " << t.center_px().v() << "+"
       << t.radius_px() * first.frame.pixel_spacing_u() / first.frame.pixel_spacing_v() << "*sin(t) w l lw 2 lc rgb '#20d020'\n";
    script += gp.str();
  }
  std::string error;
  if (!run_gnuplot(script, out, &error)) std::cerr << "nsteer experiment case1: plots not written: " << error << "\n";
  std::printf("case1 (%s): mean error %.2f ± %.2f mm over 5 targets; results in %s\n", phantom.c_str(), mean(all_errors),
              stddev(all_errors), out.c_str());
  return 0;
}

const ExperimentRegistrar reg{{"case1", "target tracking accuracy in 2D US images (Table I)",
                               "nsteer experiment case1 [--phantom gelatin|liver] [--seed S] [--out DIR] [--period T] [--duration S]",
                               &case1_main}};

}  // namespace
}  // namespace nsteer::cli
