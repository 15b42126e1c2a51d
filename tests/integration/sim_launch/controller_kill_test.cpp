// The controller dies mid-insertion over DDS (issue 9 item 4, real processes): sim_gelatin.yaml
// shortened as in sim_launch_test, the steering_controller started on its own so the test can
// SIGKILL it 1 s into INSERT. Both drivers must notice by themselves (their last command
// expires 3 periods after its stamp), report a watchdog stop on system/event, ramp to rest and
// stay there: the NID and the arm report no velocity afterwards. Real time on a shared 2-core
// machine: commands late by more than their 24 ms validity cause an occasional watchdog stop
// during the run too (the next fresh command resumes), and a driver may be descheduled for a
// while, so the timing bounds here are loose; the exact timing is asserted in virtual time
// (tests/integration/faults).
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
#include <thread>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/msgs/types.hpp>
#include <nsteer/testing/component.hpp>

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nsteer::system::Event;

YAML::Node find_node(const YAML::Node& root, const std::string& name) {
  for (const auto& p : root["processes"])
    for (const auto& n : p["nodes"])
      if (n["name"].as<std::string>() == name) return n;
  return YAML::Node(YAML::NodeType::Undefined);
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TEST(ControllerKill, DriversStopByThemselvesWhenTheControllerIsKilled) {
  const fs::path dir = fs::temp_directory_path() / ("nsteer_controller_kill_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  YAML::Node root = YAML::LoadFile(source_path("launch_configs/sim_gelatin.yaml"));
  const int domain = unique_domain();
  root["domain"] = domain;
  root["qos_file"] = source_path("deploy/qos/nsteer.xml");
  auto set = [&](const std::string& node, const std::string& key, const YAML::Node& value) {
    YAML::Node n = find_node(root, node);
    ASSERT_TRUE(n.IsMap()) << "sim_gelatin.yaml has no node " << node;
    n["params"][key] = value;
  };
  set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
  set("steering_controller", "v_tip_mps", YAML::Load("0.004"));
  set("steering_controller", "align_timeout_s", YAML::Load("1.0"));
  set("insertion_runner", "start_after_s", YAML::Load("1.0"));
  set("insertion_runner", "run_dir", YAML::Node((dir / "run").string()));
  set("insertion_runner", "timeout_s", YAML::Load("60"));
  // The full file for the controller's own process; the launch without it, the recorder, the
  // health monitor and the console (not needed here: less load on a shared machine).
  const fs::path full = dir / "full.yaml";
  std::ofstream(full) << YAML::Dump(root) << "\n";
  YAML::Node launched = YAML::Clone(root);
  YAML::Node kept(YAML::NodeType::Sequence);
  for (const auto& p : root["processes"]) {
    const std::string name = p["name"].as<std::string>();
    if (name != "controller" && name != "recorder" && name != "monitor" && name != "console") {
      kept.push_back(YAML::Clone(p));
    }
  }
  launched["processes"] = kept;
  const fs::path launch_file = dir / "launch.yaml";
  std::ofstream(launch_file) << YAML::Dump(launched) << "\n";

  Probe probe(domain);
  probe.listen<Event>("system/event", runtime::Qos::event);
  probe.listen<nsteer::control::ControllerStatus>("control/status", runtime::Qos::state);
  probe.listen<nsteer::actuation::NidState>("actuation/nid_state", runtime::Qos::state);
  probe.listen<nsteer::actuation::RobotState>("actuation/robot_state", runtime::Qos::state);

  // Fast DDS 2.9 here now and then segfaults a process at start-up (TypeIdentifier::_d() in
  // the type lookup, seen in dmesg for every kind of process and in sim_launch_test too): the
  // launch then stops at once. Such a start is retried (at most 3 starts); anything after INSERT
  // counts.
  std::unique_ptr<ChildProcess> controller, launcher;
  std::optional<nsteer::control::ControllerStatus> inserting;
  int crashed_starts = 0;
  for (int attempt = 1; attempt <= 3 && !inserting; ++attempt) {
    controller = std::make_unique<ChildProcess>(
        bin_path("nsteer_steering_controller"),
        std::vector<std::string>{"--launch", full.string(), "--process", "controller", "--domain",
                                 std::to_string(domain)});
    launcher = std::make_unique<ChildProcess>(
        bin_path("nsteer"), std::vector<std::string>{"launch", launch_file.string(), "--grace", "3"});
    for (int i = 0; i < 50 && !inserting && launcher->running() && controller->running(); ++i) {
      inserting = probe.wait_for<nsteer::control::ControllerStatus>(
          "control/status", runtime::Qos::state,
          [](const nsteer::control::ControllerStatus& s) {
            return s.phase() == nsteer::control::Phase::PHASE_INSERT;
          },
          500ms);
    }
    if (!inserting) {
      crashed_starts += launcher->err().find("Segmentation fault") != std::string::npos ? 1 : 0;
      std::printf("start %d failed before INSERT (%s); %s\n", attempt,
                  launcher->err().find("Segmentation fault") != std::string::npos
                      ? "a process crashed at start-up"
                      : "no INSERT",
                  attempt < 3 ? "retrying" : "giving up");
      launcher->terminate(3s);
      controller->terminate(2s);
    }
  }
  if (!inserting && crashed_starts == 3) {
    GTEST_SKIP() << "Fast DDS crashed a process at start-up in each of 3 starts (see dmesg: libfastrtps "
                    "TypeIdentifier::_d); the deployment cannot run on this machine now";
  }
  ASSERT_TRUE(inserting.has_value()) << "no INSERT\n" << launcher->err() << controller->err();
  std::this_thread::sleep_for(1s);
  const std::int64_t t_kill = wall_ns();
  controller->signal(SIGKILL);

  // From 200 ms before the kill: a late command may have tripped the watchdog just before.
  auto event = [&](const std::string& node, const std::function<bool(const std::string&)>& match) {
    return probe.wait_for<Event>(
        "system/event", runtime::Qos::event,
        [&](const Event& e) {
          return e.node() == node && e.stamp() > t_kill - 200'000'000 && match(e.text());
        },
        5s);
  };
  // The stop starts with the expiry of the last command, or with the refusal of a command that
  // arrived already expired (late); either way it ends with the ramp to rest.
  auto stop_start = [](const std::string& t) {
    return t.find("expired; watchdog stop") != std::string::npos || t.find("refused") != std::string::npos;
  };
  auto ramped = [](const std::string& t) {
    return t.find("watchdog stop: ") == 0 && t.find("to rest") != std::string::npos;
  };
  const auto nid = event("nid_driver", stop_start);
  const auto robot = event("robot_driver", stop_start);
  const auto nid_rest = event("nid_driver", ramped);
  const auto robot_rest = event("robot_driver", ramped);
  ASSERT_TRUE(nid.has_value() && nid_rest.has_value()) << "nid_driver reported no watchdog stop\n"
                                                       << launcher->err();
  ASSERT_TRUE(robot.has_value() && robot_rest.has_value()) << "robot_driver reported no watchdog stop\n"
                                                           << launcher->err();
  auto ms = [&](const Event& e) { return static_cast<double>(e.stamp() - t_kill) / 1e6; };
  std::printf(
      "SIGKILL steering_controller: nid_driver watchdog stop %+.1f ms, ramped to rest %+.1f ms; robot_driver "
      "%+.1f ms, %+.1f ms\n",
      ms(*nid), ms(*nid_rest), ms(*robot), ms(*robot_rest));
  // Nominally: last command ≤ 1 period before the kill, + 24 ms validity, + 1 driver period
  // (≈ 25 ms measured), + the 50 ms ramp; the bound leaves room for a descheduled driver.
  EXPECT_LE(ms(*nid_rest), 2000.0);
  EXPECT_LE(ms(*robot_rest), 2000.0);
  // And both stay at rest: no insertion velocity, no TCP velocity, from 0.3 s after the rest.
  const std::int64_t settled = std::max(nid_rest->stamp(), robot_rest->stamp()) + 300'000'000;
  const auto nid_still = probe.wait_for<nsteer::actuation::NidState>(
      "actuation/nid_state", runtime::Qos::state,
      [&](const nsteer::actuation::NidState& s) { return s.stamp() > settled; }, 3s);
  const auto arm_still = probe.wait_for<nsteer::actuation::RobotState>(
      "actuation/robot_state", runtime::Qos::state,
      [&](const nsteer::actuation::RobotState& s) { return s.stamp() > settled; }, 3s);
  ASSERT_TRUE(nid_still.has_value());
  ASSERT_TRUE(arm_still.has_value());
  EXPECT_LT(std::abs(nid_still->insertion_velocity()), 1e-5);
  EXPECT_LT(std::abs(nid_still->roll_velocity()), 1e-3);
  EXPECT_LT(std::hypot(arm_still->v_0_tcp().x(), arm_still->v_0_tcp().y(), arm_still->v_0_tcp().z()), 1e-5);
  launcher->terminate(5s);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nsteer::testing
