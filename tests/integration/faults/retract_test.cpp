// RETRACT to the end, in virtual time (issue 9, the "RETRACT stall"): the whole simulated system
// (run_closed_loop, method ③: the arm holds the NID tip on the insertion point, so during the
// insertion it moves the needle base forward onto the surface), one insertion to REACHED (or
// for a given time), then RETRACT from the operator. Asserted: the retraction ends in IDLE (the controller's model has
// the tip out of the tissue) although the NID carriage reaches the retracted end of its stroke
// (0) with needle still in the tissue, the true tip (sim/truth) is then out of the tissue too,
// and a second START from there inserts again (INSERT, no STOP: before the fix a START with
// the tip left in the tissue ended in ALIGN with |f_lat| > 1 N → STOP).
#include "closed_loop.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nsteer/msgs/eigen.hpp>

#include "control.h"
#include "sim.h"
#include "system.h"

namespace nsteer::cli {
namespace {

using nsteer::control::Phase;
using runtime::from_seconds;
using runtime::Nanos;
using runtime::to_seconds;

struct Truth {
  Nanos t;
  double insertion, depth;
};

struct Trial {
  std::vector<std::pair<Nanos, Phase>> phases;
  std::vector<std::string> reasons;
  std::vector<Truth> truth;
  std::vector<std::pair<Nanos, double>> model_depth;  // control/status depth (the controller's model)
  std::optional<Nanos> insert_at, retract_sent, idle_at, restart_sent;

  std::optional<Nanos> phase_after(Phase p, Nanos t0) const {
    for (const auto& [t, ph] : phases)
      if (ph == p && t >= t0) return t;
    return std::nullopt;
  }
  // sim/truth at (the last sample before) t.
  Truth truth_at(Nanos t) const {
    Truth last{0, NAN, NAN};
    for (const auto& s : truth) {
      if (s.t > t) break;
      last = s;
    }
    return last;
  }
};

// REACHED (or retract_after_s into INSERT) → RETRACT (operator) → IDLE → 1 s → START (operator),
// all from a probe.
Trial insert_retract_restart(const Eigen::Vector3d& amplitude_mm, double retract_after_s) {
  Trial r;
  ClosedLoopConfig c;
  c.phantom = "gelatin";
  c.target_mm = Eigen::Vector3d(1.5, -1.0, 25.0);  // the DDS soak's target (dds_soak.hpp)
  c.period_s = 10.0;
  c.amplitude_mm = amplitude_mm;
  c.v_tip = 4e-3;
  c.seed = 3;
  c.stop_when_done = false;  // the runner ends at REACHED; the run goes on to timeout + 1 s
  c.timeout_s = 21.0;
  c.controller_params = YAML::Node(YAML::NodeType::Map);
  c.controller_params["align_timeout_s"] = 0.5;
  c.controller_params["v_retract_mps"] = 0.01;  // as the soak
  c.instrument = [&r, retract_after_s](runtime::SimExecutor& exec) {
    runtime::Context& probe = exec.make_context({"retract_probe", "test", "", "sim"});
    auto command = std::make_shared<runtime::Writer<nsteer::system::Command>>(
        probe.writer<nsteer::system::Command>("system/command", runtime::Qos::operator_command));
    auto send = [&exec, command](nsteer::system::CommandKind k) {
      nsteer::system::Command cmd;
      cmd.stamp(exec.now());
      cmd.kind(k);
      cmd.origin("retract_test");
      command->write(cmd);
    };
    probe.subscribe<nsteer::control::ControllerStatus>(
        "control/status", runtime::Qos::state, [&r, &exec, send, retract_after_s](const nsteer::control::ControllerStatus& s) {
          r.model_depth.emplace_back(exec.now(), s.depth());
          if (r.phases.empty() || r.phases.back().second != s.phase()) {
            r.phases.emplace_back(exec.now(), s.phase());
            r.reasons.push_back(s.reason());
          }
          auto retract = [&r, &exec, send] {
            if (r.retract_sent) return;
            r.retract_sent = exec.now();
            send(nsteer::system::CommandKind::COMMAND_RETRACT);
          };
          if (s.phase() == Phase::PHASE_INSERT && !r.insert_at) {
            r.insert_at = exec.now();
            exec.at(exec.now() + from_seconds(retract_after_s), retract);
          }
          if (s.phase() == Phase::PHASE_REACHED) retract();
          if (r.retract_sent && !r.idle_at && s.phase() == Phase::PHASE_IDLE) {
            r.idle_at = exec.now();
            exec.at(exec.now() + from_seconds(1.0), [&r, &exec, send] {
              r.restart_sent = exec.now();
              send(nsteer::system::CommandKind::COMMAND_START);
            });
          }
        });
    probe.subscribe<nsteer::sim::SimTruth>("sim/truth", runtime::Qos::state, [&r](const nsteer::sim::SimTruth& s) {
      r.truth.push_back({s.stamp(), s.nid_insertion(), s.depth()});
    });
  };
  (void)run_closed_loop(c);
  for (std::size_t i = 0; i < r.phases.size(); ++i) {
    std::printf("  %8.3f s %-2d %s\n", to_seconds(r.phases[i].first), static_cast<int>(r.phases[i].second),
                r.reasons[i].c_str());
  }
  return r;
}

// Asserts the retraction's end and the next START (see the file comment); max_true_depth: the
// deepest the true tip may be over the second after IDLE.
void expect_retracted_and_restarted(const Trial& r, double max_true_depth) {
  ASSERT_TRUE(r.retract_sent.has_value()) << "never INSERT";
  const Truth at_reached = r.truth_at(*r.retract_sent);
  std::printf("RETRACT sent: NID insertion %.2f mm, true depth %.2f mm\n", at_reached.insertion * 1e3,
              at_reached.depth * 1e3);
  // The case of the stall: the carriage alone cannot take the tip out (the arm moved the base
  // forward by more than the needle's length out of the NID at insertion 0, 1.5 mm).
  std::optional<Nanos> stroke_end;
  for (const auto& s : r.truth)
    if (s.t >= *r.retract_sent && s.insertion <= 1e-5) {
      stroke_end = s.t;
      break;
    }
  ASSERT_TRUE(stroke_end.has_value()) << "the NID never reached its stroke end: not the stall's case";
  std::printf("stroke end %.3f s after RETRACT, true depth there %.2f mm\n", to_seconds(*stroke_end - *r.retract_sent),
              r.truth_at(*stroke_end).depth * 1e3);
  for (const auto& [t, d] : r.model_depth)
    if (t >= *r.retract_sent && (t - *r.retract_sent) % from_seconds(1.0) < 8'000'000)
      std::printf("  %.3f s: model depth %.3f mm, truth: insertion %.3f mm depth %.3f mm\n", to_seconds(t), d * 1e3,
                  r.truth_at(t).insertion * 1e3, r.truth_at(t).depth * 1e3);

  ASSERT_TRUE(r.idle_at.has_value()) << "RETRACT never ended in IDLE (stalled at the stroke end)";
  EXPECT_FALSE(r.phase_after(Phase::PHASE_STOP, *r.retract_sent).has_value() &&
               *r.phase_after(Phase::PHASE_STOP, *r.retract_sent) < *r.idle_at)
      << "STOP during the retraction";
  // The true tip is out (sim/truth depth ≤ 0) within 0.1 s of IDLE (sim/truth at 50 Hz + lag).
  double deepest_after = -1.0;
  for (const auto& s : r.truth)
    if (s.t >= *r.idle_at + from_seconds(0.1) && s.t <= *r.idle_at + from_seconds(1.0))
      deepest_after = std::max(deepest_after, s.depth);
  std::printf("IDLE %.3f s after RETRACT; deepest true depth over the next second %.3f mm\n",
              to_seconds(*r.idle_at - *r.retract_sent), deepest_after * 1e3);
  EXPECT_LE(deepest_after, max_true_depth) << "IDLE with the true tip still in the tissue";

  // A second START from there inserts again.
  ASSERT_TRUE(r.restart_sent.has_value());
  const auto insert = r.phase_after(Phase::PHASE_INSERT, *r.restart_sent);
  const auto stop = r.phase_after(Phase::PHASE_STOP, *r.restart_sent);
  ASSERT_TRUE(insert.has_value()) << "the second START never reached INSERT";
  EXPECT_FALSE(stop.has_value() && *stop < *insert) << "the second START stopped before INSERT";
  EXPECT_FALSE(stop.has_value() && *stop < *insert + from_seconds(2.0)) << "STOP within 2 s of the second INSERT";
}

// The soak's motion (15 mm along the needle, 7 mm across, T = 10 s here). The model follows the
// tissue across the needle only (the estimate's tissue_offset is lateral), so the true depth
// swings with the axial breathing (−15 … +2 mm around the model's once the needle is out): only
// the controller's own end of RETRACT and the restart are checked here.
TEST(Retract, BreathingAlongAndAcrossTheNeedle) {
  expect_retracted_and_restarted(insert_retract_restart(Eigen::Vector3d(15.0, 0.0, 7.0), 10.0), /*unchecked*/ 1.0);
}

// Breathing across the needle only: the model's depth is the true one (within ~0.3 mm), so the
// true tip must be out when RETRACT ends (retract_clearance_m 0.5 mm).
TEST(Retract, BreathingAcrossTheNeedleTipTrulyOut) {
  expect_retracted_and_restarted(insert_retract_restart(Eigen::Vector3d(0.0, 0.0, 7.0), 4.0), 0.0);
}

}  // namespace
}  // namespace nsteer::cli
