#include <nsteer/control/phase_machine.hpp>

#include <gtest/gtest.h>

namespace nsteer::control {
namespace {

PhaseObservation ok() {
  PhaseObservation o;
  o.target_valid = true;
  return o;
}

TEST(PhaseMachine, StartAlignInsertReach) {
  PhaseMachine m(2.0);
  m.update(ok(), 0.0);
  EXPECT_EQ(m.phase(), ControllerPhase::idle);  // nothing moves before START
  EXPECT_FALSE(m.moving());
  ASSERT_TRUE(m.command(Command::start, "cli"));
  EXPECT_EQ(m.phase(), ControllerPhase::armed);
  PhaseObservation waiting = ok();
  waiting.missing = "no actuation/robot_state yet";
  m.update(waiting, 0.1);
  EXPECT_EQ(m.phase(), ControllerPhase::armed);
  EXPECT_NE(m.reason().find("robot_state"), std::string::npos);
  m.update(ok(), 0.2);
  EXPECT_EQ(m.phase(), ControllerPhase::align);
  EXPECT_EQ(m.goal(), Goal::align);
  PhaseObservation aligned = ok();
  aligned.aligned = true;
  m.update(aligned, 0.3);
  EXPECT_EQ(m.phase(), ControllerPhase::insert);
  EXPECT_EQ(m.goal(), Goal::insert);
  PhaseObservation reached = ok();
  reached.target_reached = true;
  m.update(reached, 5.0);
  EXPECT_EQ(m.phase(), ControllerPhase::reached);
  EXPECT_EQ(m.goal(), Goal::hold);
  EXPECT_TRUE(m.moving());  // compensation stays on
}

TEST(PhaseMachine, AlignTimesOut) {
  PhaseMachine m(1.0);
  m.command(Command::start);
  m.update(ok(), 10.0);
  ASSERT_EQ(m.phase(), ControllerPhase::align);
  m.update(ok(), 10.5);
  EXPECT_EQ(m.phase(), ControllerPhase::align);
  m.update(ok(), 11.0);
  EXPECT_EQ(m.phase(), ControllerPhase::insert);
  EXPECT_NE(m.reason().find("timeout"), std::string::npos);
}

TEST(PhaseMachine, StaleInputWhileMovingStopsLatchedUntilResetThenStart) {
  PhaseMachine m(0.0);
  m.command(Command::start);
  m.update(ok(), 0.0);
  ASSERT_EQ(m.phase(), ControllerPhase::insert);
  PhaseObservation stale = ok();
  stale.missing = "sensing/wrench stale: 0.2 s old (limit 0.05 s)";
  m.update(stale, 0.1);
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_TRUE(m.latched());
  EXPECT_NE(m.reason().find("sensing/wrench"), std::string::npos);
  EXPECT_FALSE(m.moving());
  m.update(ok(), 10.0);  // fresh input does not clear the latch, and a stale input never retracts
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_FALSE(m.command(Command::start));
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_NE(m.reason().find("RESET first"), std::string::npos);
  EXPECT_TRUE(m.command(Command::reset));
  EXPECT_EQ(m.phase(), ControllerPhase::idle);
  m.update(ok(), 0.3);
  EXPECT_EQ(m.phase(), ControllerPhase::idle);  // RESET alone never moves
  EXPECT_TRUE(m.command(Command::start));
  m.update(ok(), 0.4);
  EXPECT_EQ(m.phase(), ControllerPhase::insert);
}

TEST(PhaseMachine, NonFiniteInputWhileMovingFaultsUntilReset) {
  PhaseMachine m(0.0);
  m.command(Command::start);
  m.update(ok(), 0.0);
  PhaseObservation bad = ok();
  bad.invalid = "actuation/nid_state: non-finite length or roll";
  m.update(bad, 0.1);
  EXPECT_EQ(m.phase(), ControllerPhase::fault);
  EXPECT_FALSE(m.command(Command::start));
  EXPECT_TRUE(m.command(Command::reset));
  EXPECT_EQ(m.phase(), ControllerPhase::idle);
}

// The paper: when tracking fails, the needle is retracted. HOLD first (the target may come back),
// RETRACT once it has been lost for tracking_lost_timeout.
TEST(PhaseMachine, TargetLostBeyondTheTimeoutRetracts) {
  PhaseMachine m(PhaseTimes{.align_timeout = 0.0, .tracking_lost_timeout = 1.5, .stop_dwell = 0.5});
  m.command(Command::start);
  m.update(ok(), 0.0);
  PhaseObservation lost = ok();
  lost.target_valid = false;
  lost.target_lost = "imaging/target stale: 1.2 s old (limit 1 s)";
  m.update(lost, 2.0);
  ASSERT_EQ(m.phase(), ControllerPhase::hold);
  EXPECT_NE(m.reason().find("imaging/target stale"), std::string::npos);
  m.update(lost, 3.49);
  EXPECT_EQ(m.phase(), ControllerPhase::hold);
  m.update(lost, 3.5);
  EXPECT_EQ(m.phase(), ControllerPhase::retract);
  EXPECT_NE(m.reason().find("tracking_lost_timeout_s"), std::string::npos);
  EXPECT_FALSE(m.latched());
  PhaseObservation out = lost;
  out.needle_out = true;
  m.update(out, 20.0);
  EXPECT_EQ(m.phase(), ControllerPhase::idle);
}

TEST(PhaseMachine, ALimitStopsThenRetractsAfterTheDwell) {
  PhaseMachine m(PhaseTimes{.align_timeout = 0.0, .tracking_lost_timeout = 1.0, .stop_dwell = 0.5});
  m.command(Command::start);
  m.update(ok(), 0.0);
  PhaseObservation force = ok();
  force.limit = "lateral force 0.6 N above max_lateral_force_n (0.5 N)";
  m.update(force, 1.0);
  ASSERT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_TRUE(m.latched());
  EXPECT_FALSE(m.moving());
  m.update(force, 1.49);
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  PhaseObservation stale = ok();
  stale.missing = "estimation/needle stale";
  m.update(stale, 1.5);  // no retraction without its inputs
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  m.update(force, 1.6);  // the limit itself does not block the retraction
  ASSERT_EQ(m.phase(), ControllerPhase::retract);
  EXPECT_NE(m.reason().find("lateral force"), std::string::npos);
  m.update(force, 1.7);  // nor does it stop it
  EXPECT_EQ(m.phase(), ControllerPhase::retract);
  m.update(stale, 1.8);  // a stale input does
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  m.update(ok(), 5.0);
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
}

TEST(PhaseMachine, TheOperatorsStopCancelsAPendingRetractionButNotTheLatch) {
  PhaseMachine m(0.0);
  m.command(Command::start);
  m.update(ok(), 0.0);
  PhaseObservation deep = ok();
  deep.limit = "insertion depth 101 mm past max_depth_m (100 mm)";
  m.update(deep, 1.0);
  ASSERT_EQ(m.phase(), ControllerPhase::stop);
  ASSERT_TRUE(m.command(Command::stop, "cli"));
  m.update(ok(), 10.0);
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_FALSE(m.command(Command::start));
  EXPECT_TRUE(m.command(Command::retract, "cli"));  // the operator may still retract
  EXPECT_EQ(m.phase(), ControllerPhase::retract);
}

TEST(PhaseMachine, NonFiniteInputWhileArmedFaults) {
  PhaseMachine m;
  m.command(Command::start);
  PhaseObservation bad = ok();
  bad.invalid = "estimation/needle: non-finite tissue_offset";
  m.update(bad, 0.0);
  EXPECT_EQ(m.phase(), ControllerPhase::fault);
  EXPECT_EQ(m.reason(), "estimation/needle: non-finite tissue_offset");
}

TEST(PhaseMachine, TargetLostHoldsAndResumes) {
  PhaseMachine m(0.0);
  m.command(Command::start);
  m.update(ok(), 0.0);
  PhaseObservation lost = ok();
  lost.target_valid = false;
  m.update(lost, 1.0);
  EXPECT_EQ(m.phase(), ControllerPhase::hold);
  EXPECT_EQ(m.goal(), Goal::hold);
  m.update(ok(), 2.0);
  EXPECT_EQ(m.phase(), ControllerPhase::insert);
}

TEST(PhaseMachine, RetractUntilOutThenIdle) {
  PhaseMachine m(0.0);
  EXPECT_FALSE(m.command(Command::retract));  // nothing to retract from IDLE
  m.command(Command::start);
  m.update(ok(), 0.0);
  ASSERT_TRUE(m.command(Command::retract, "operator"));
  EXPECT_EQ(m.phase(), ControllerPhase::retract);
  EXPECT_EQ(m.goal(), Goal::retract);
  PhaseObservation lost = ok();
  lost.target_valid = false;  // the target does not matter when retracting
  m.update(lost, 1.0);
  EXPECT_EQ(m.phase(), ControllerPhase::retract);
  PhaseObservation out = lost;
  out.needle_out = true;
  m.update(out, 2.0);
  EXPECT_EQ(m.phase(), ControllerPhase::idle);
}

TEST(PhaseMachine, StopThenStartOrReset) {
  PhaseMachine m(0.0);
  m.command(Command::start);
  m.update(ok(), 0.0);
  ASSERT_TRUE(m.command(Command::stop));
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  EXPECT_FALSE(m.moving());
  m.update(ok(), 1.0);
  EXPECT_EQ(m.phase(), ControllerPhase::stop);
  ASSERT_TRUE(m.command(Command::start));
  EXPECT_EQ(m.phase(), ControllerPhase::armed);
  m.command(Command::stop);
  ASSERT_TRUE(m.command(Command::reset));
  EXPECT_EQ(m.phase(), ControllerPhase::idle);
}

TEST(PhaseMachine, PhaseNamesMatchTheIdl) {
  EXPECT_EQ(phase_name(ControllerPhase::idle), "IDLE");
  EXPECT_EQ(phase_name(ControllerPhase::retract), "RETRACT");
  EXPECT_EQ(phase_name(ControllerPhase::fault), "FAULT");
}

}  // namespace
}  // namespace nsteer::control
