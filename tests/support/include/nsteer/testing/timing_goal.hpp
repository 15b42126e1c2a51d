// Timing goals in tests that run on a shared, noisy machine: the goal is printed against the
// measurement ("goal met" / "GOAL MISSED") for the log and the notes, while the test judges a
// looser bound that a working system meets under load (STYLE: speed goals are not unit-test
// assertions). Header-only, no DDS.
#pragma once

#include <cstdio>

namespace nsteer::testing {

// value against goal: at_least = true for rates (value >= goal), false for latencies.
inline bool report_goal(const char* what, double value, const char* unit, double goal, bool at_least) {
  const bool met = at_least ? value >= goal : value <= goal;
  std::printf("%s: %.1f %s (goal %s %.1f %s): %s\n", what, value, unit, at_least ? ">=" : "<=", goal, unit,
              met ? "goal met" : "GOAL MISSED");
  return met;
}

}  // namespace nsteer::testing
