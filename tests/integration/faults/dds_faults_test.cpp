// Faults over DDS processes (issue 9 item 4), one ctest test per case (dds_fault_*): the
// deployment of dds_fault_harness.hpp with one process SIGSTOPped or SIGKILLed 1 s into INSERT.
// Each asserts the reaction of the virtual-time faults_test (same ladder, same reasons) with
// loose real-time bounds, and prints the measured times.
#include "dds_fault_harness.hpp"

#include <cmath>

#include <nsteer/msgs/names.hpp>

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;
using nsteer::control::Phase;

#define START_OR_SKIP(d)                                                                              \
  do {                                                                                                \
    if (!(d).start_until_insert()) {                                                                  \
      if ((d).all_starts_crashed())                                                                   \
        GTEST_SKIP() << "Fast DDS crashed a process at start-up in each of 3 starts (dmesg: libfastrtps " \
                        "TypeIdentifier::_d)";                                                        \
      FAIL() << "no INSERT\n" << (d).logs();                                                          \
    }                                                                                                 \
    std::this_thread::sleep_for(1s);                                                                  \
  } while (0)

// The controller goes to `phase` with a reason containing `reason` within `bound_ms` of the signal.
std::optional<nsteer::control::ControllerStatus> expect_phase(FaultDeployment& d, Phase phase,
                                                              const std::string& reason, double bound_ms,
                                                              const char* what) {
  const auto s = d.phase(phase, std::chrono::milliseconds(static_cast<int>(bound_ms) + 3000));
  if (!s) {
    ADD_FAILURE() << what << ": no " << nsteer::msgs::phase_name(phase) << " after the signal\n" << d.logs();
    return s;
  }
  std::printf("%s: %s %+.1f ms after the signal (%s)\n", what, std::string(nsteer::msgs::phase_name(phase)).c_str(),
              d.ms_after_signal(s->stamp()), s->reason().c_str());
  EXPECT_TRUE(contains(s->reason(), reason)) << s->reason();
  EXPECT_LE(d.ms_after_signal(s->stamp()), bound_ms);
  return s;
}

// SIGSTOP: the controller is frozen, not dead (its sockets stay open, DDS liveliness lasts until
// its lease expires); the drivers must stop on their own exactly as after SIGKILL.
TEST(DdsFaults, SteeringControllerStoppedDriversStopByThemselves) {
  FaultDeployment d("controller", "nsteer_steering_controller", "sigstop_controller");
  START_OR_SKIP(d);
  d.signal_victim(SIGSTOP);
  expect_drivers_stop_by_themselves(d, "SIGSTOP steering_controller");
}

// Tracking lost (target_max_age_s 1 s) → HOLD, then RETRACT after tracking_lost_timeout_s (1 s).
TEST(DdsFaults, TargetTrackerKilledHoldsThenRetracts) {
  FaultDeployment d("tracker", "nsteer_target_tracker", "kill_tracker");
  START_OR_SKIP(d);
  d.signal_victim(SIGKILL);
  const auto hold = expect_phase(d, Phase::PHASE_HOLD, "imaging/target stale", 1000.0 + 110.0 + 500.0,
                                 "SIGKILL target_tracker");
  ASSERT_TRUE(hold);
  const auto retract = expect_phase(d, Phase::PHASE_RETRACT, "", 2000.0 + 110.0 + 1000.0, "SIGKILL target_tracker");
  ASSERT_TRUE(retract);
  EXPECT_GE(static_cast<double>(retract->stamp() - hold->stamp()) / 1e6, 1000.0 - 20.0);
}

// Estimate stale (estimate_max_age_s 0.5 s) → STOP, never RETRACT.
TEST(DdsFaults, NeedleEstimatorKilledStops) {
  FaultDeployment d("estimator", "nsteer_needle_estimator", "kill_estimator");
  START_OR_SKIP(d);
  d.signal_victim(SIGKILL);
  const auto stop = expect_phase(d, Phase::PHASE_STOP, "estimation/needle stale", 500.0 + 500.0,
                                 "SIGKILL needle_estimator");
  ASSERT_TRUE(stop);
  EXPECT_FALSE(d.phase(Phase::PHASE_RETRACT, 1500ms).has_value()) << "a stale estimate must not retract";
  // The arm follows the controller's zero twist: at rest 0.3 s after the STOP.
  const auto arm = d.state_after<nsteer::actuation::RobotState>("actuation/robot_state", stop->stamp() + 300'000'000, 3s);
  ASSERT_TRUE(arm);
  EXPECT_LT(std::hypot(arm->v_0_tcp().x(), arm->v_0_tcp().y(), arm->v_0_tcp().z()), 1e-5);
}

// The NID driver frozen: its state goes stale (nid_state_max_age_s 0.15 s) → STOP.
TEST(DdsFaults, NidDriverStoppedStops) {
  FaultDeployment d("nid", "nsteer_nid_driver", "sigstop_nid");
  START_OR_SKIP(d);
  d.signal_victim(SIGSTOP);
  const auto stop = expect_phase(d, Phase::PHASE_STOP, "actuation/nid_state stale", 150.0 + 500.0,
                                 "SIGSTOP nid_driver");
  ASSERT_TRUE(stop);
  const auto arm = d.state_after<nsteer::actuation::RobotState>("actuation/robot_state", stop->stamp() + 300'000'000, 3s);
  ASSERT_TRUE(arm);
  EXPECT_LT(std::hypot(arm->v_0_tcp().x(), arm->v_0_tcp().y(), arm->v_0_tcp().z()), 1e-5);
}

}  // namespace
}  // namespace nsteer::testing
