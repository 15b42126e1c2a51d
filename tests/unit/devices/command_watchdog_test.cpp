// devices::CommandWatchdog: command until expiry, linear ramp to rest over stop_time from the
// expiry time (not the update that sees it), fence against commands stamped before a stop.
#include <nsteer/devices/command_watchdog.hpp>

#include <gtest/gtest.h>

namespace nsteer::devices {
namespace {

using W = CommandWatchdog<2>;
constexpr runtime::Nanos kMs = 1'000'000;

TEST(CommandWatchdog, HoldsTheCommandUntilItExpiresThenRampsLinearlyToRest) {
  W w(100 * kMs);
  EXPECT_EQ(w.update(0).mode, W::Mode::rest);
  ASSERT_EQ(w.accept(0, 50 * kMs, {2.0, -4.0}), W::Accept::ok);
  W::Output o = w.update(10 * kMs);
  EXPECT_EQ(o.mode, W::Mode::command);
  EXPECT_EQ(o.v[0], 2.0);
  EXPECT_EQ(o.until, 50 * kMs);
  o = w.update(75 * kMs);  // seen 25 ms late: the ramp still started at 50 ms
  EXPECT_TRUE(o.expired_now);
  EXPECT_EQ(o.mode, W::Mode::ramp);
  EXPECT_DOUBLE_EQ(o.v[0], 2.0 * 0.75);
  EXPECT_DOUBLE_EQ(o.v[1], -4.0 * 0.75);
  EXPECT_EQ(o.until, 150 * kMs);
  o = w.update(149 * kMs);
  EXPECT_FALSE(o.expired_now);
  EXPECT_NEAR(o.v[0], 2.0 * 0.01, 1e-12);
  o = w.update(150 * kMs);
  EXPECT_TRUE(o.at_rest_now);
  EXPECT_EQ(o.mode, W::Mode::rest);
  EXPECT_EQ(o.v[0], 0.0);
  EXPECT_FALSE(w.update(160 * kMs).at_rest_now);  // reported once
}

TEST(CommandWatchdog, RefusesCommandsStampedBeforeTheStop) {
  W w(0);
  ASSERT_EQ(w.accept(0, 10 * kMs, {1.0, 0.0}), W::Accept::ok);
  EXPECT_EQ(w.update(12 * kMs).mode, W::Mode::rest);  // stop_time 0: at rest at once
  EXPECT_TRUE(w.has_fence());
  EXPECT_EQ(w.fence_time(), 12 * kMs);
  EXPECT_EQ(w.accept(11 * kMs, 100 * kMs, {1.0, 0.0}), W::Accept::before_fence);
  EXPECT_EQ(w.update(13 * kMs).mode, W::Mode::rest);
  EXPECT_EQ(w.accept(12 * kMs, 100 * kMs, {1.0, 0.0}), W::Accept::ok);
  EXPECT_EQ(w.update(13 * kMs).mode, W::Mode::command);
}

TEST(CommandWatchdog, HaltDropsEverythingAndRampDownStartsFromTheLastOutput) {
  W w(40 * kMs);
  ASSERT_EQ(w.accept(0, 100 * kMs, {1.0, 1.0}), W::Accept::ok);
  (void)w.update(5 * kMs);
  w.ramp_down(10 * kMs);  // a refused command
  W::Output o = w.update(20 * kMs);
  EXPECT_EQ(o.mode, W::Mode::ramp);
  EXPECT_DOUBLE_EQ(o.v[0], 0.75);
  EXPECT_EQ(o.until, 50 * kMs);
  w.halt(25 * kMs);  // operator STOP, START/RESET
  o = w.update(26 * kMs);
  EXPECT_EQ(o.mode, W::Mode::rest);
  EXPECT_EQ(w.accept(24 * kMs, 100 * kMs, {1.0, 1.0}), W::Accept::before_fence);
  ASSERT_EQ(w.accept(30 * kMs, 100 * kMs, {0.5, 0.0}), W::Accept::ok);
  (void)w.update(31 * kMs);
  w.ramp_down(32 * kMs);
  EXPECT_DOUBLE_EQ(w.update(42 * kMs).v[0], 0.5 * 0.75);  // from the last output, not the halted one
}

}  // namespace
}  // namespace nsteer::devices
