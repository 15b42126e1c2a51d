// The controller dies mid-insertion over DDS (issue 9 item 4, real processes): the deployment of
// tests/integration/faults/dds_fault_harness.hpp (sim_gelatin.yaml shortened as in
// sim_launch_test) with the steering_controller started on its own so the test can SIGKILL it
// 1 s into INSERT. Both drivers must notice by themselves (their last command expires 3 periods
// after its stamp), report a watchdog stop on system/event, ramp to rest and stay there: the NID
// and the arm report no velocity afterwards. Real time on a shared 2-core machine: commands late
// by more than their 24 ms validity cause an occasional watchdog stop during the run too (the
// next fresh command resumes), and a driver may be descheduled for a while, so the timing bounds
// here are loose; the exact timing is asserted in virtual time (tests/integration/faults).
#include "../faults/dds_fault_harness.hpp"

namespace nsteer::testing {
namespace {

TEST(ControllerKill, DriversStopByThemselvesWhenTheControllerIsKilled) {
  FaultDeployment d("controller", "nsteer_steering_controller", "controller_kill");
  if (!d.start_until_insert()) {
    if (d.all_starts_crashed())
      GTEST_SKIP() << "Fast DDS crashed a process at start-up in each of 3 starts (see dmesg: libfastrtps "
                      "TypeIdentifier::_d); the deployment cannot run on this machine now";
    FAIL() << "no INSERT\n" << d.logs();
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  d.signal_victim(SIGKILL);
  // Nominally: last command ≤ 1 period before the kill, + 24 ms validity, + 1 driver period
  // (≈ 25 ms measured), + the 50 ms ramp; the 2 s bound leaves room for a descheduled driver.
  expect_drivers_stop_by_themselves(d, "SIGKILL steering_controller");
}

}  // namespace
}  // namespace nsteer::testing
