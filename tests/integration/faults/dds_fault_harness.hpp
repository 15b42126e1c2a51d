// The over-DDS fault harness (issue 9 item 4): launch_configs/sim_gelatin.yaml shortened as in
// sim_launch_test (target closer, faster insertion), with one process — the victim — started by
// the test itself from its component executable, so the test can SIGKILL or SIGSTOP it
// mid-insertion and watch the reaction on system/event, control/status and the driver states
// through a Probe. The recorder, the health monitor and the console are left out (less load on
// a shared machine).
//
//   FaultDeployment d("controller", "nsteer_steering_controller", "sigstop_controller");
//   if (!d.start_until_insert()) { ... d.all_starts_crashed() → GTEST_SKIP ... }
//   d.signal_victim(SIGSTOP);   // d.t_signal(): wall clock of the signal
//   auto e = d.event("nid_driver", [](const std::string& t) { ... }, 5s);
//
// Real time on a shared 2-core machine: timing bounds over DDS stay loose; the exact timing is
// asserted in virtual time (faults_test).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/msgs/types.hpp>
#include <nsteer/testing/component.hpp>
#include <nsteer/testing/launch_copy.hpp>

namespace nsteer::testing {

inline std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class FaultDeployment {
 public:
  using Status = nsteer::control::ControllerStatus;
  using Event = nsteer::system::Event;

  // victim_process: a process name of sim_gelatin.yaml; victim_exe: the component executable
  // that runs it; tag: names the temporary folder.
  FaultDeployment(std::string victim_process, std::string victim_exe, const std::string& tag)
      : victim_process_(std::move(victim_process)),
        victim_exe_(std::move(victim_exe)),
        dir_(std::filesystem::temp_directory_path() / ("nsteer_" + tag + "_" + std::to_string(::getpid()))),
        domain_(unique_domain()),
        launch_("launch_configs/sim_gelatin.yaml", domain_),
        probe_(domain_) {
    namespace fs = std::filesystem;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
    set("steering_controller", "v_tip_mps", YAML::Load("0.004"));
    set("steering_controller", "align_timeout_s", YAML::Load("1.0"));
    set("insertion_runner", "start_after_s", YAML::Load("1.0"));
    set("insertion_runner", "run_dir", YAML::Node((dir_ / "run").string()));
    set("insertion_runner", "timeout_s", YAML::Load("60"));
    probe_.listen<Event>("system/event", runtime::Qos::event);
    probe_.listen<Status>("control/status", runtime::Qos::state);
    probe_.listen<nsteer::actuation::NidState>("actuation/nid_state", runtime::Qos::state);
    probe_.listen<nsteer::actuation::RobotState>("actuation/robot_state", runtime::Qos::state);
  }

  ~FaultDeployment() {
    if (victim_) {
      victim_->signal(SIGCONT);
      victim_->terminate(std::chrono::seconds(2));
    }
    if (launcher_) launcher_->terminate(std::chrono::seconds(5));
    std::filesystem::remove_all(dir_);
  }

  // Sets params[key] of a node of the launch file (before start_until_insert).
  void set(const std::string& node, const std::string& key, const YAML::Node& value) { launch_.set(node, key, value); }

  // Starts the launch and the victim; true once control/status shows INSERT. Fast DDS 2.9 here
  // now and then segfaults a process at start-up (TypeIdentifier::_d() in the type lookup): such
  // a start is retried, at most 3 starts.
  bool start_until_insert() {
    using namespace std::chrono_literals;
    const auto full = dir_ / "full.yaml";
    launch_.write(full);
    YAML::Node launched = YAML::Clone(launch_.root());
    YAML::Node kept(YAML::NodeType::Sequence);
    for (const auto& p : launch_.root()["processes"]) {
      const std::string name = p["name"].as<std::string>();
      if (name != victim_process_ && name != "recorder" && name != "monitor" && name != "console") {
        kept.push_back(YAML::Clone(p));
      }
    }
    launched["processes"] = kept;
    const auto launch_file = dir_ / "launch.yaml";
    std::ofstream(launch_file) << YAML::Dump(launched) << "\n";
    std::optional<Status> inserting;
    for (int attempt = 1; attempt <= 3 && !inserting; ++attempt) {
      victim_ = std::make_unique<ChildProcess>(
          bin_path(victim_exe_), std::vector<std::string>{"--launch", full.string(), "--process", victim_process_,
                                                          "--domain", std::to_string(domain_)});
      launcher_ = std::make_unique<ChildProcess>(
          bin_path("nsteer"), std::vector<std::string>{"launch", launch_file.string(), "--grace", "3"});
      for (int i = 0; i < 60 && !inserting && launcher_->running() && victim_->running(); ++i) {
        inserting = probe_.wait_for<Status>(
            "control/status", runtime::Qos::state,
            [](const Status& s) { return s.phase() == nsteer::control::Phase::PHASE_INSERT; }, 500ms);
      }
      if (!inserting) {
        const bool crashed = launcher_->err().find("Segmentation fault") != std::string::npos;
        crashed_starts_ += crashed ? 1 : 0;
        std::printf("start %d failed before INSERT (%s); %s\n", attempt,
                    crashed ? "a process crashed at start-up" : "no INSERT", attempt < 3 ? "retrying" : "giving up");
        launcher_->terminate(3s);
        victim_->terminate(2s);
      }
    }
    return inserting.has_value();
  }
  bool all_starts_crashed() const { return crashed_starts_ == 3; }

  void signal_victim(int sig) {
    t_signal_ = wall_ns();
    victim_->signal(sig);
  }
  std::int64_t t_signal() const { return t_signal_; }
  double ms_after_signal(std::int64_t stamp) const { return static_cast<double>(stamp - t_signal_) / 1e6; }

  // The first event of `node` stamped after t_signal() - 200 ms whose text matches.
  std::optional<Event> event(const std::string& node, const std::function<bool(const std::string&)>& match,
                             std::chrono::milliseconds timeout) {
    const std::int64_t from = t_signal_ - 200'000'000;
    return probe_.wait_for<Event>(
        "system/event", runtime::Qos::event,
        [&](const Event& e) { return e.node() == node && e.stamp() > from && match(e.text()); }, timeout);
  }
  // The first control/status stamped after the signal with this phase.
  std::optional<Status> phase(nsteer::control::Phase p, std::chrono::milliseconds timeout) {
    return probe_.wait_for<Status>(
        "control/status", runtime::Qos::state,
        [&](const Status& s) { return s.phase() == p && s.stamp() > t_signal_; }, timeout);
  }
  // The first driver state stamped after `after`.
  template <class State>
  std::optional<State> state_after(const std::string& topic, std::int64_t after, std::chrono::milliseconds timeout) {
    return probe_.wait_for<State>(topic, runtime::Qos::state, [&](const State& s) { return s.stamp() > after; },
                                  timeout);
  }

  Probe& probe() { return probe_; }
  std::string logs() const {
    return (launcher_ ? launcher_->err() : std::string()) + (victim_ ? victim_->err() : std::string());
  }

 private:
  std::string victim_process_;
  std::string victim_exe_;
  std::filesystem::path dir_;
  int domain_;
  LaunchCopy launch_;
  Probe probe_;
  std::unique_ptr<ChildProcess> victim_, launcher_;
  int crashed_starts_ = 0;
  std::int64_t t_signal_ = 0;
};

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Both drivers report a watchdog stop and their ramp to rest, then report no velocity.
inline void expect_drivers_stop_by_themselves(FaultDeployment& d, const char* what) {
  auto stop_start = [](const std::string& t) { return contains(t, "expired; watchdog stop") || contains(t, "refused"); };
  auto ramped = [](const std::string& t) { return t.find("watchdog stop: ") == 0 && contains(t, "to rest"); };
  const auto nid = d.event("nid_driver", stop_start, std::chrono::seconds(5));
  const auto robot = d.event("robot_driver", stop_start, std::chrono::seconds(5));
  const auto nid_rest = d.event("nid_driver", ramped, std::chrono::seconds(5));
  const auto robot_rest = d.event("robot_driver", ramped, std::chrono::seconds(5));
  ASSERT_TRUE(nid && nid_rest) << "nid_driver reported no watchdog stop\n" << d.logs();
  ASSERT_TRUE(robot && robot_rest) << "robot_driver reported no watchdog stop\n" << d.logs();
  std::printf("%s: nid_driver watchdog stop %+.1f ms, at rest %+.1f ms; robot_driver %+.1f ms, %+.1f ms\n", what,
              d.ms_after_signal(nid->stamp()), d.ms_after_signal(nid_rest->stamp()), d.ms_after_signal(robot->stamp()),
              d.ms_after_signal(robot_rest->stamp()));
  EXPECT_LE(d.ms_after_signal(nid_rest->stamp()), 2000.0);
  EXPECT_LE(d.ms_after_signal(robot_rest->stamp()), 2000.0);
  const std::int64_t settled = std::max(nid_rest->stamp(), robot_rest->stamp()) + 300'000'000;
  const auto nid_still = d.state_after<nsteer::actuation::NidState>("actuation/nid_state", settled, std::chrono::seconds(3));
  const auto arm_still = d.state_after<nsteer::actuation::RobotState>("actuation/robot_state", settled, std::chrono::seconds(3));
  ASSERT_TRUE(nid_still && arm_still);
  EXPECT_LT(std::abs(nid_still->insertion_velocity()), 1e-5);
  // The carriage's travel after the signal: the last command (valid command_validity_s = 60 ms)
  // plus the nid_driver's ramp (stop_time_s = 50 ms) at ≤ 5 mm/s (max_insertion_speed_mps), plus
  // 0.2 mm for the simulated motor's deceleration and the sampling. It holds even when the
  // driver's thread was held up (its events then come ~1 s late): the drive carries its own end.
  std::optional<double> before;
  for (const auto& s : d.probe().received<nsteer::actuation::NidState>("actuation/nid_state")) {
    if (s.stamp() <= d.t_signal()) before = s.insertion();
  }
  ASSERT_TRUE(before) << "no NID state before the signal";
  const double travel = nid_still->insertion() - *before;
  std::printf("%s: NID travel after the signal %.3f mm\n", what, travel * 1e3);
  EXPECT_LE(std::abs(travel), 0.005 * (0.06 + 0.05) + 0.2e-3);
  EXPECT_LT(std::abs(nid_still->roll_velocity()), 1e-3);
  EXPECT_LT(std::hypot(arm_still->v_0_tcp().x(), arm_still->v_0_tcp().y(), arm_still->v_0_tcp().z()), 1e-5);
}

}  // namespace nsteer::testing
