#include <nsteer/insertion_runner/insertion_runner_node.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/names.hpp>
#include <nsteer/runtime/component.hpp>
#include <nsteer/schema/json.hpp>

namespace nsteer::insertion_runner {

using nsteer::control::Phase;
using runtime::Range;
using runtime::Severity;

namespace {

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

schema::Json number_or_null(double v) { return std::isfinite(v) ? schema::Json::real(v) : schema::Json(); }

}  // namespace

double targeting_error(const nsteer::sim::SimTruth& truth) {
  const Eigen::Vector3d z = msgs::to_eigen(truth.z_0_tip()).normalized();
  const Eigen::Vector3d d = msgs::to_eigen(truth.p_0_target()) - msgs::to_eigen(truth.p_0_tip());
  return (d - d.dot(z) * z).norm();
}

InsertionRunnerNode::Params InsertionRunnerNode::Params::load(runtime::ParamReader& r, std::string_view /*backend*/) {
  Params p;
  p.start_after = r.optional("start_after_s", p.start_after, "s", "earliest START after the node starts", Range{0.0, 600.0});
  p.required_nodes = r.optional<std::vector<std::string>>(
      "required_nodes", {}, "", "nodes that must report ok on system/heartbeat before START");
  p.timeout = r.optional("timeout_s", p.timeout, "s", "end as not reached this long after START (0: never)",
                         Range{0.0, 36000.0});
  p.trace_rate = r.optional("trace_rate_hz", p.trace_rate, "Hz", "trace sampling rate", Range{1.0, 1000.0});
  p.stop_when_done = r.optional("stop_when_done", p.stop_when_done, "", "stop the process at the end of the insertion");
  p.run_dir = r.optional<std::string>("run_dir", "", "", "folder for result.json, trace and plots (empty: none)");
  p.plots = r.optional("plots", p.plots, "", "draw the PNG plots with gnuplot in run_dir");
  return p;
}

InsertionRunnerNode::InsertionRunnerNode(runtime::Context& ctx, const Params& params) : ctx_(ctx), params_(params) {
  command_out_ = ctx.writer<nsteer::system::Command>("system/command", runtime::Qos::operator_command);
  ctx.subscribe<nsteer::system::Heartbeat>("system/heartbeat", runtime::Qos::heartbeat,
                                           [this](const nsteer::system::Heartbeat& hb) { states_[hb.node()] = hb.state(); });
  ctx.subscribe<nsteer::control::ControllerStatus>(
      "control/status", runtime::Qos::state, [this](const nsteer::control::ControllerStatus& s) { on_status(s); });
  ctx.subscribe<nsteer::sim::SimTruth>("sim/truth", runtime::Qos::state, [this](const nsteer::sim::SimTruth& t) {
    if (msgs::to_eigen(t.p_0_tip()).allFinite() && msgs::to_eigen(t.p_0_target()).allFinite() &&
        msgs::to_eigen(t.z_0_tip()).allFinite()) {
      truth_ = t;
    }
  });
  ctx.subscribe<nsteer::imaging::Target>("imaging/target", runtime::Qos::state, [this](const nsteer::imaging::Target& t) {
    const Eigen::Vector3d p = msgs::to_eigen(t.p_0_target());
    if (t.valid() && p.allFinite()) tracked_ = p;
  });
  ctx.every(runtime::from_seconds(1.0 / params_.trace_rate), [this] { tick(); });
  ctx.set_state(runtime::NodeState::ok);
}

double InsertionRunnerNode::since_start() const { return runtime::to_seconds(ctx_.now() - t_start_); }

bool InsertionRunnerNode::ready(std::string& waiting_for) const {
  waiting_for.clear();
  for (const auto& n : params_.required_nodes) {
    auto it = states_.find(n);
    if (it == states_.end() || it->second != nsteer::system::NodeState::NODE_OK) {
      waiting_for += (waiting_for.empty() ? "" : ", ") + n;
    }
  }
  return waiting_for.empty();
}

void InsertionRunnerNode::tick() {
  const runtime::Nanos now = ctx_.now();
  if (t_created_ < 0) t_created_ = now;
  if (result_.finished) return;
  if (t_start_ < 0) {
    std::string waiting;
    const bool nodes_ok = ready(waiting);
    if (!nodes_ok && (t_waiting_report_ < 0 || now - t_waiting_report_ > runtime::from_seconds(5.0))) {
      t_waiting_report_ = now;
      ctx_.event(Severity::info, "waiting for " + waiting + " to report ok before START");
    }
    if (!nodes_ok || now - t_created_ < runtime::from_seconds(params_.start_after)) return;
    nsteer::system::Command cmd;
    cmd.stamp(now);
    cmd.kind(nsteer::system::CommandKind::COMMAND_START);
    cmd.origin("insertion_runner " + ctx_.info().name);
    command_out_.write(cmd);
    t_start_ = now;
    ctx_.event(Severity::info, "START sent");
    return;
  }
  if (truth_) {
    TraceSample s;
    s.t = since_start();
    s.p_0_tip = msgs::to_eigen(truth_->p_0_tip());
    s.p_0_target = msgs::to_eigen(truth_->p_0_target());
    if (tracked_) s.p_0_target_tracked = *tracked_;
    const Eigen::Vector3d f = msgs::to_eigen(truth_->force_base());
    s.f_lat = std::hypot(f.x(), f.y());
    s.lateral_distance = targeting_error(*truth_);
    if (std::isfinite(s.f_lat)) {
      f_sum_ += s.f_lat;
      f_max_ = std::max(f_max_, s.f_lat);
      ++f_n_;
    }
    result_.trace.push_back(s);
  }
  if (params_.timeout > 0.0 && since_start() >= params_.timeout) {
    finish(false, "timeout: no REACHED " + fixed(params_.timeout, 1) + " s after START");
  }
}

void InsertionRunnerNode::on_status(const nsteer::control::ControllerStatus& s) {
  if (t_start_ < 0 || result_.finished) return;
  // lateral_distance < 0: no target this cycle (steering_controller README).
  if (std::isfinite(s.lateral_distance()) && s.lateral_distance() >= 0.0) last_lateral_distance_ = s.lateral_distance();
  if (phase_ && *phase_ == s.phase()) return;
  const bool was_retracting = phase_ && *phase_ == Phase::PHASE_RETRACT;
  phase_ = s.phase();
  std::string line = fixed(since_start(), 2) + " s: " + std::string(msgs::phase_name(s.phase()));
  if (!s.reason().empty()) line += " (" + s.reason() + ")";
  result_.phases.push_back(line);
  ctx_.event(Severity::info, "phase " + line);
  if (s.phase() == Phase::PHASE_REACHED) {
    finish(true, s.reason().empty() ? "target reached" : s.reason());
  } else if (s.phase() == Phase::PHASE_FAULT || s.phase() == Phase::PHASE_STOP) {
    finish(false, "controller " + std::string(msgs::phase_name(s.phase())) +
                      (s.reason().empty() ? "" : ": " + s.reason()));
  } else if (was_retracting && s.phase() == Phase::PHASE_IDLE) {
    // The safe-state ladder retracted the needle (e.g. tracking lost) and it is out: the run is over.
    finish(false, "needle retracted" + (s.reason().empty() ? std::string() : ": " + s.reason()));
  }
}

void InsertionRunnerNode::finish(bool reached, std::string reason) {
  result_.finished = true;
  result_.reached = reached;
  result_.reason = std::move(reason);
  result_.duration_s = since_start();
  result_.scored = truth_.has_value();
  if (truth_) result_.error_mm = targeting_error(*truth_) * 1e3;
  result_.controller_lateral_distance_mm = last_lateral_distance_ * 1e3;
  if (f_n_ > 0) {
    result_.mean_lateral_force_mN = f_sum_ / static_cast<double>(f_n_) * 1e3;
    result_.max_lateral_force_mN = f_max_ * 1e3;
  }
  const std::string error = result_.scored ? fixed(result_.error_mm, 2) + " mm" : "unknown (no sim/truth)";
  ctx_.event(reached ? Severity::info : Severity::warn,
             std::string(reached ? "target reached" : "target NOT reached") + " after " +
                 fixed(result_.duration_s, 1) + " s: " + result_.reason);
  ctx_.event(Severity::info, "targeting error: " + error);
  std::printf("targeting error: %s\n", error.c_str());
  std::fflush(stdout);
  if (!params_.run_dir.empty()) {
    try {
      write_run_dir();
      ctx_.event(Severity::info, "run folder: " + params_.run_dir);
    } catch (const std::exception& e) {
      ctx_.event(Severity::error, std::string("cannot write the run folder: ") + e.what());
    }
  }
  if (params_.stop_when_done) ctx_.request_stop(reached ? 0 : kExitNotReached, result_.reason);
}

void InsertionRunnerNode::write_run_dir() const {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(params_.run_dir, ec);
  if (ec || !fs::is_directory(params_.run_dir)) {
    throw std::runtime_error("cannot create '" + params_.run_dir + "': " + ec.message());
  }
  const InsertionResult& r = result_;
  schema::Json::Object o;
  o.emplace_back("reached", schema::Json::boolean(r.reached));
  o.emplace_back("reason", schema::Json::string(r.reason));
  o.emplace_back("error_mm", number_or_null(r.error_mm));
  o.emplace_back("controller_lateral_distance_mm", number_or_null(r.controller_lateral_distance_mm));
  o.emplace_back("mean_lateral_force_mN", number_or_null(r.mean_lateral_force_mN));
  o.emplace_back("max_lateral_force_mN", number_or_null(r.max_lateral_force_mN));
  o.emplace_back("duration_s", schema::Json::real(r.duration_s));
  schema::Json::Array phases;
  for (const auto& p : r.phases) phases.push_back(schema::Json::string(p));
  o.emplace_back("phases", schema::Json::array(std::move(phases)));
  write_text_file(params_.run_dir + "/result.json", schema::Json::object(std::move(o)).dump() + "\n");
  write_text_file(params_.run_dir + "/trial1.dat", trace_text(r));
  if (params_.plots) {
    std::string why;
    if (!run_gnuplot(plot_script(1), params_.run_dir, &why)) ctx_.event(Severity::warn, "no plots: " + why);
  }
}

std::string trace_text(const InsertionResult& r) {
  std::ostringstream s;
  s << "# t_s tip_x tip_y tip_z target_x target_y target_z tracked_x tracked_y tracked_z f_lat_mN lateral_mm\n";
  for (const auto& x : r.trace) {
    s << x.t;
    for (int k = 0; k < 3; ++k) s << ' ' << x.p_0_tip[k] * 1e3;
    for (int k = 0; k < 3; ++k) s << ' ' << x.p_0_target[k] * 1e3;
    for (int k = 0; k < 3; ++k) {
      if (std::isfinite(x.p_0_target_tracked[k])) {
        s << ' ' << x.p_0_target_tracked[k] * 1e3;
      } else {
        s << " NaN";
      }
    }
    s << ' ' << x.f_lat * 1e3 << ' ' << x.lateral_distance * 1e3 << '\n';
  }
  return s.str();
}

std::string plot_script(std::size_t n) {
  std::ostringstream s;
  auto each = [&](const std::string& fmt_a, const std::string& title_a, const std::string& fmt_b,
                  const std::string& title_b) {
    for (std::size_t i = 1; i <= n; ++i) {
      s << (i == 1 ? "plot " : ", ") << "'trial" << i << ".dat' using " << fmt_a << " with lines title '" << title_a
        << " " << i << "'";
      if (!fmt_b.empty()) {
        s << ", 'trial" << i << ".dat' using " << fmt_b << " with lines dashtype 2 title '" << title_b << " " << i << "'";
      }
    }
    s << "\n";
  };
  s << "set terminal pngcairo size 1000,600\nset grid\nset datafile missing 'NaN'\n";
  s << "set output 'path.png'\nset title 'Needle tip path vs target (F0)'\nset xlabel 'F0 x (mm)'\n"
       "set ylabel 'F0 z (mm)'\n";
  each("2:4", "tip", "5:7", "target");
  s << "set output 'force.png'\nset title 'Lateral force at the needle base'\nset xlabel 't (s)'\n"
       "set ylabel '|f_lat| (mN)'\n";
  each("1:11", "trial", "", "");
  s << "set output 'target.png'\nset title 'Tracked (as received, late) vs true target, F0 z'\nset xlabel 't (s)'\n"
       "set ylabel 'z (mm)'\n";
  each("1:7", "true", "1:10", "tracked");
  s << "set output 'lateral.png'\nset title 'Target to needle tip axis'\nset xlabel 't (s)'\n"
       "set ylabel 'lateral distance (mm)'\n";
  each("1:12", "trial", "", "");
  return s.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

bool run_gnuplot(const std::string& script, const std::string& dir, std::string* error) {
  write_text_file(dir + "/plots.gp", script);
  const std::string cmd = "cd '" + dir + "' && gnuplot plots.gp > plots.log 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    if (error != nullptr) *error = "gnuplot failed (exit " + std::to_string(rc) + "); see " + dir + "/plots.log";
    return false;
  }
  return true;
}

NSTEER_REGISTER_COMPONENT(InsertionRunnerNode, "insertion_runner", {},
                          "runs one insertion: START when the system is ready, phases, targeting error, run folder");

}  // namespace nsteer::insertion_runner
