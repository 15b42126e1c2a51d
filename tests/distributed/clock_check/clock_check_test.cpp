// The remote-clock check of `nsteer launch --host H` with a real clock offset: two "hosts" of
// one launch file on this machine, host b's processes (and its launcher) running with their
// clock shifted by NSTEER_TEST_CLOCK_OFFSET_NS (the DdsExecutor's test hook). Host a's
// launcher must report b's clock off by the shift (to within 0.75 ms: on one machine the
// minimum latencies of both hosts are alike), b's must report a's with the opposite sign, and
// the warning must reach system/event. With no shift neither says anything.
#include <chrono>
#include <cmath>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include <nsteer/testing/domain.hpp>
#include <nsteer/testing/launch_file.hpp>
#include <nsteer/testing/probe.hpp>
#include <nsteer/testing/process.hpp>

#include "system.h"

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;

struct TwoHosts {
  int domain = unique_domain();
  TempLaunchFile file;
  std::unique_ptr<ChildProcess> a, b;

  std::string a_name, b_name;

  // Host names differ between runs: the launchers judge only their own file's hosts, so two
  // runs on this process's one domain do not mix.
  TwoHosts(std::string a_host, std::string b_host, long long b_offset_ns)
      : file(config(domain, a_host, b_host)), a_name(std::move(a_host)), b_name(std::move(b_host)) {
    auto launch = [&](const std::string& host, long long offset) {
      ProcessOptions o;
      if (offset != 0) o.env = {"NSTEER_TEST_CLOCK_OFFSET_NS=" + std::to_string(offset)};
      return std::make_unique<ChildProcess>(
          bin_path("nsteer"),
          std::vector<std::string>{"launch", file.path(), "--host", host, "--duration", "10"}, o);
    };
    a = launch(a_name, 0);
    b = launch(b_name, b_offset_ns);
  }

  static LaunchConfig config(int domain, const std::string& a, const std::string& b) {
    LaunchConfig c;
    c.domain = domain;
    c.hosts = {a, b};
    c.processes = {{"p" + a, a, {{"phantom_motion_" + a, "phantom_motion", "sim", ""}}},
                   {"p" + b, b, {{"nid_driver_" + b, "nid_driver", "sim", ""}}}};
    return c;
  }

  void wait() {
    EXPECT_EQ(a->wait_for_exit(30s), std::optional<int>(0)) << a->out() << a->err();
    EXPECT_EQ(b->wait_for_exit(30s), std::optional<int>(0)) << b->out() << b->err();
  }
};

// The offset a launcher reported for `remote`, in ms; nullopt if it reported none.
std::optional<double> reported(const std::string& output, const std::string& remote) {
  const std::regex line("clock check: host '" + remote + R"(' is ([-+]\d+\.\d\d) ms)");
  std::smatch m;
  if (!std::regex_search(output, m, line)) return std::nullopt;
  return std::stod(m[1]);
}

// Both runs at once (own domains): each needs ~7 s before the check may warn.
TEST(ClockCheck, RemoteClockThreeMsAheadIsReportedByBothHostsNoShiftIsNot) {
  constexpr double kShiftMs = 3.0;
  TwoHosts shifted("a", "b", static_cast<long long>(kShiftMs * 1e6));
  TwoHosts same("c", "d", 0);
  Probe probe(shifted.domain);
  probe.listen<system::Event>("system/event", runtime::Qos::event);
  shifted.wait();
  same.wait();

  const auto on_a = reported(shifted.a->err(), "b");
  const auto on_b = reported(shifted.b->err(), "a");
  ASSERT_TRUE(on_a.has_value()) << shifted.a->err();
  ASSERT_TRUE(on_b.has_value()) << shifted.b->err();
  // b's clock is ahead: from a, b's stamps are late by -3 ms; from b, a's are 3 ms behind.
  EXPECT_NEAR(*on_a, -kShiftMs, 0.75) << shifted.a->err();
  EXPECT_NEAR(*on_b, kShiftMs, 0.75) << shifted.b->err();
  EXPECT_NE(shifted.a->err().find("its clock is ahead of ours"), std::string::npos) << shifted.a->err();
  EXPECT_NE(shifted.b->err().find("its clock is behind ours"), std::string::npos) << shifted.b->err();
  const auto event = probe.wait_for<system::Event>(
      "system/event", runtime::Qos::event,
      [](const system::Event& e) {
        return e.node() == "launch@a" && e.severity() == common::Severity::SEVERITY_WARN &&
               e.text().find("clock check: host 'b'") != std::string::npos;
      },
      5s);
  EXPECT_TRUE(event.has_value()) << "no clock-check warning from launch@a on system/event";

  // No shift: no warning, and the check did run and saw the two clocks together.
  EXPECT_EQ(same.a->err().find("clock check"), std::string::npos) << same.a->err();
  EXPECT_EQ(same.b->err().find("clock check"), std::string::npos) << same.b->err();
  const std::regex within(R"(clock check: host '(c|d)' within 1\.0 ms of this host \(([-+]\d+\.\d\d) ms)");
  for (const auto* share : {same.a.get(), same.b.get()}) {
    std::smatch m;
    const std::string out = share->out();
    ASSERT_TRUE(std::regex_search(out, m, within)) << out;
    EXPECT_LT(std::abs(std::stod(m[2])), 1.0) << out;
  }
}

}  // namespace
}  // namespace nsteer::testing
