// insertion_runner: the operator's script for one insertion. Waits until the required nodes
// report ok on system/heartbeat (and start_after_s has passed), sends START on system/command,
// reports every controller phase change, and when the controller reaches the target (or
// faults, stops, or the timeout passes) scores the run from sim/truth when there is one,
// writes the run folder and asks its executor to stop (exit code 0 reached, 3 not reached).
// `make demo` and the experiments end through it. README.md documents topics and parameters.
#pragma once

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include <nsteer/runtime/node.hpp>
#include <nsteer/runtime/params.hpp>

#include "control.h"
#include "imaging.h"
#include "sim.h"
#include "system.h"

namespace nsteer::insertion_runner {

inline constexpr int kExitNotReached = 3;

struct TraceSample {
  double t = 0.0;                                            // s since START
  Eigen::Vector3d p_0_tip = Eigen::Vector3d::Zero();         // m, F0 (truth)
  Eigen::Vector3d p_0_target = Eigen::Vector3d::Zero();      // m, F0 (truth)
  Eigen::Vector3d p_0_target_tracked =                       // m, F0, latest valid imaging/target
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double f_lat = 0.0;             // N, |lateral base force| (truth, needle base frame x–y)
  double lateral_distance = 0.0;  // m, target centre to the tip axis (truth)
};

struct InsertionResult {
  bool finished = false;
  bool reached = false;
  std::string reason;       // REACHED reason, FAULT/STOP reason, or the timeout
  bool scored = false;      // sim/truth was available
  double error_mm = std::numeric_limits<double>::quiet_NaN();  // target centre to tip axis at the end
  double mean_lateral_force_mN = std::numeric_limits<double>::quiet_NaN();
  double max_lateral_force_mN = std::numeric_limits<double>::quiet_NaN();
  // What the controller believed at the end (control/status, its own model and target): the
  // lateral distance of the target to its tip axis. Next to error_mm it tells a controller
  // that did not converge from a model that is wrong about the needle.
  double controller_lateral_distance_mm = std::numeric_limits<double>::quiet_NaN();
  double duration_s = 0.0;  // START to the end
  std::vector<TraceSample> trace;     // trace_rate_hz
  std::vector<std::string> phases;    // "t s: PHASE (reason)" at each phase change
};

// Distance from the target centre to the tip axis (the paper's targeting error), m.
double targeting_error(const nsteer::sim::SimTruth& truth);

class InsertionRunnerNode : public runtime::Node {
 public:
  struct Params {
    double start_after = 1.0;                 // s after start before START may be sent
    std::vector<std::string> required_nodes;  // must report ok on system/heartbeat before START
    double timeout = 0.0;                     // s after START without an end → not reached (0: none)
    double trace_rate = 20.0;                 // Hz
    bool stop_when_done = true;               // ask the executor to stop at the end
    std::string run_dir;                      // empty: no files
    bool plots = true;                        // run gnuplot on the run folder
    static Params load(runtime::ParamReader& r, std::string_view backend);
  };

  InsertionRunnerNode(runtime::Context& ctx, const Params& params);

  bool done() const { return result_.finished; }
  const InsertionResult& result() const { return result_; }

 private:
  void tick();
  void on_status(const nsteer::control::ControllerStatus& s);
  void finish(bool reached, std::string reason);
  bool ready(std::string& waiting_for) const;
  void write_run_dir() const;
  double since_start() const;

  runtime::Context& ctx_;
  Params params_;
  runtime::Writer<nsteer::system::Command> command_out_;
  runtime::Nanos t_created_ = -1;
  runtime::Nanos t_start_ = -1;  // START sent
  runtime::Nanos t_waiting_report_ = -1;
  std::map<std::string, nsteer::system::NodeState> states_;
  std::optional<nsteer::sim::SimTruth> truth_;
  std::optional<Eigen::Vector3d> tracked_;
  std::optional<nsteer::control::Phase> phase_;
  double last_lateral_distance_ = std::numeric_limits<double>::quiet_NaN();  // m, control/status
  double f_sum_ = 0.0;
  double f_max_ = 0.0;
  long f_n_ = 0;
  InsertionResult result_;
};

}  // namespace nsteer::insertion_runner

namespace nsteer::insertion_runner {

// The trace as gnuplot data. Columns: t (s), tip xyz (mm), true target xyz (mm), tracked target
// xyz (mm, NaN before the first valid one), |f_lat| (mN), lateral distance (mm).
std::string trace_text(const InsertionResult& r);
// gnuplot program drawing path.png, force.png and target.png from trial1..N.dat of its folder.
std::string plot_script(std::size_t trials);
// Writes text to path; throws std::runtime_error naming the path.
void write_text_file(const std::string& path, const std::string& text);
// Runs gnuplot on `script` in `dir` (script kept as plots.gp, output in plots.log); false and
// *error when gnuplot is missing or fails.
bool run_gnuplot(const std::string& script, const std::string& dir, std::string* error);

}  // namespace nsteer::insertion_runner
