// The main job over DDS: launch_configs/sim_gelatin.yaml, every component in its own process,
// real time, started by `nsteer launch`. The test keeps the file's composition and parameters
// and changes only what makes it short and private: its own domain, a target 25 mm deep, a
// 4 mm/s insertion, START after 3 s (so without the delay compensation's warm-up), a run folder
// in /tmp. insertion_runner must end the launch by itself with
// exit code 0, print the targeting error, and leave result.json, the trace and the recording.
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/testing/component.hpp>
#include <nsteer/testing/launch_copy.hpp>

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(SimLaunch, OneShortInsertionOverDdsEndsTheLaunchWithTheTargetingError) {
  const fs::path dir = fs::temp_directory_path() / ("nsteer_sim_launch_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  LaunchCopy launch("launch_configs/sim_gelatin.yaml", unique_domain());
  launch.set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
  launch.set("steering_controller", "v_tip_mps", YAML::Load("0.004"));
  launch.set("insertion_runner", "run_dir", YAML::Node((dir / "run").string()));
  launch.set("insertion_runner", "timeout_s", YAML::Load("60"));
  launch.set("insertion_runner", "start_after_s", YAML::Load("3"));  // no wait for the motion model: a short test
  launch.set("recorder", "output", YAML::Node((dir / "run" / "recording.mcap").string()));
  launch.set("console", "port", YAML::Load("0"));  // any free port: never the demo's 8080
  const fs::path file = dir / "sim_gelatin_short.yaml";
  launch.write(file);

  ChildProcess launcher(bin_path("nsteer"), {"launch", file.string(), "--grace", "5"});
  const auto code = launcher.wait_for_exit(150s);
  const std::string out = launcher.out() + launcher.err();
  ASSERT_TRUE(code.has_value()) << "the launch did not end by itself\n" << out;
  EXPECT_EQ(*code, 0) << out;
  EXPECT_NE(out.find("START sent"), std::string::npos) << out;
  EXPECT_NE(out.find("INSERT"), std::string::npos) << out;
  EXPECT_NE(out.find("REACHED"), std::string::npos) << out;
  const std::regex error_line(R"(targeting error: (\d+\.\d\d) mm)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, error_line)) << out;
  const double error_mm = std::stod(m[1]);
  std::printf("over DDS: targeting error %.2f mm\n", error_mm);
  EXPECT_LE(error_mm, 2.0) << out;
  EXPECT_NE(out.find("ends the launch"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "run" / "result.json"));
  EXPECT_TRUE(fs::exists(dir / "run" / "trial1.dat"));
  EXPECT_TRUE(fs::exists(dir / "run" / "recording.mcap"));
  if (fs::exists(dir / "run" / "recording.mcap")) {
    EXPECT_GT(fs::file_size(dir / "run" / "recording.mcap"), 10000u);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nsteer::testing
