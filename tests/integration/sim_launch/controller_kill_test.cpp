// The controller dies mid-insertion over DDS (issue 9 item 4, real processes): sim_gelatin.yaml
// shortened as in sim_launch_test, the steering_controller started on its own so the test can
// SIGKILL it 1 s into INSERT. Both drivers must notice by themselves (their last command
// expires 3 periods after its stamp), report a watchdog stop on system/event, ramp to rest and
// stay there: the NID reports no insertion velocity afterwards.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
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
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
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
  // The full file for the controller's own process; the launch without it, the recorder and
  // the health monitor (not needed here: less load on a shared machine).
  const fs::path full = dir / "full.yaml";
  std::ofstream(full) << YAML::Dump(root) << "\n";
  YAML::Node launched = YAML::Clone(root);
  YAML::Node kept(YAML::NodeType::Sequence);
  for (const auto& p : root["processes"]) {
    const std::string name = p["name"].as<std::string>();
    if (name != "controller" && name != "recorder" && name != "monitor") kept.push_back(YAML::Clone(p));
  }
  launched["processes"] = kept;
  const fs::path launch_file = dir / "launch.yaml";
  std::ofstream(launch_file) << YAML::Dump(launched) << "\n";

  Probe probe(domain);
  probe.listen<Event>("system/event", runtime::Qos::event);
  probe.listen<nsteer::control::ControllerStatus>("control/status", runtime::Qos::state);
  probe.listen<nsteer::actuation::NidState>("actuation/nid_state", runtime::Qos::state);

  ChildProcess controller(bin_path("nsteer_steering_controller"),
                          {"--launch", full.string(), "--process", "controller", "--domain", std::to_string(domain)});
  ChildProcess launcher(bin_path("nsteer"), {"launch", launch_file.string(), "--grace", "3"});

  const auto inserting = probe.wait_for<nsteer::control::ControllerStatus>(
      "control/status", runtime::Qos::state,
      [](const nsteer::control::ControllerStatus& s) { return s.phase() == nsteer::control::Phase::PHASE_INSERT; }, 25s);
  ASSERT_TRUE(inserting.has_value()) << "no INSERT\n" << launcher.err() << controller.err();
  std::this_thread::sleep_for(1s);
  const std::int64_t t_kill = wall_ns();
  controller.signal(SIGKILL);

  auto watchdog_event = [&](const std::string& node, const std::string& text) {
    return probe.wait_for<Event>(
        "system/event", runtime::Qos::event,
        [&](const Event& e) { return e.node() == node && e.stamp() > t_kill && e.text().find(text) != std::string::npos; },
        5s);
  };
  const auto nid = watchdog_event("nid_driver", "nid_command expired; watchdog stop");
  const auto robot = watchdog_event("robot_driver", "robot_twist expired; watchdog stop");
  const auto nid_rest = watchdog_event("nid_driver", "watchdog stop: NID ramped to rest");
  ASSERT_TRUE(nid.has_value()) << "nid_driver reported no watchdog stop\n" << launcher.err();
  ASSERT_TRUE(robot.has_value()) << "robot_driver reported no watchdog stop\n" << launcher.err();
  ASSERT_TRUE(nid_rest.has_value()) << "nid_driver never ramped to rest\n" << launcher.err();
  const double nid_ms = static_cast<double>(nid->stamp() - t_kill) / 1e6;
  const double robot_ms = static_cast<double>(robot->stamp() - t_kill) / 1e6;
  const double rest_ms = static_cast<double>(nid_rest->stamp() - t_kill) / 1e6;
  std::printf("SIGKILL steering_controller: nid_driver watchdog stop +%.1f ms, robot_driver +%.1f ms, NID ramped to "
              "rest +%.1f ms\n",
              nid_ms, robot_ms, rest_ms);
  // Last command ≤ 1 period before the kill, + 24 ms validity, + 1 driver period, + scheduling
  // slack on a loaded machine; the ramp adds stop_time_s (50 ms).
  EXPECT_LE(nid_ms, 250.0);
  EXPECT_LE(robot_ms, 250.0);
  EXPECT_LE(rest_ms, 300.0);
  // And it stays at rest: the NID's state shows no insertion velocity 0.3 s after the kill.
  std::this_thread::sleep_for(500ms);
  const auto still = probe.wait_for<nsteer::actuation::NidState>(
      "actuation/nid_state", runtime::Qos::state,
      [&](const nsteer::actuation::NidState& s) { return s.stamp() > t_kill + 300'000'000; }, 2s);
  ASSERT_TRUE(still.has_value());
  EXPECT_LT(std::abs(still->insertion_velocity()), 1e-5);
  launcher.terminate(5s);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nsteer::testing
