// The secure simulated system: launch_configs/sim_gelatin_secure.yaml (four processes devices,
// imaging, cell, operator, each one identity) with `security: {dir: ...}` pointing at a make-certs.sh
// folder made here; every participant authenticated, every topic encrypted and
// access-controlled, started by `nsteer launch`. The same short insertion as sim_launch_test
// (target 25 mm deep, 4 mm/s, START after 3 s) must end the launch by itself with the targeting
// error: the permissions make-certs.sh writes let every process publish what its nodes publish.
#include <filesystem>
#include <regex>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/testing/component.hpp>
#include <nsteer/testing/launch_copy.hpp>

#include "security_fixture.hpp"

namespace nsteer::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(SecureSimLaunch, OneShortInsertionWithDdsSecurityEndsWithTheTargetingError) {
  TempCerts certs("sim", "devices imaging cell operator nsteer");
  const fs::path dir = fs::temp_directory_path() / ("nsteer_secure_sim_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  LaunchCopy launch("launch_configs/sim_gelatin_secure.yaml", unique_domain());
  launch.root()["security"]["dir"] = certs.dir().string();
  launch.set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
  launch.set("steering_controller", "v_tip_mps", YAML::Load("0.004"));
  launch.set("insertion_runner", "run_dir", YAML::Node((dir / "run").string()));
  launch.set("insertion_runner", "timeout_s", YAML::Load("60"));
  launch.set("insertion_runner", "start_after_s", YAML::Load("3"));
  launch.set("recorder", "output", YAML::Node((dir / "run" / "recording.mcap").string()));
  launch.set("console", "port", YAML::Load("0"));
  const fs::path file = dir / "sim_gelatin_secure_test.yaml";
  launch.write(file);

  const auto start = std::chrono::steady_clock::now();
  ChildProcess launcher(bin_path("nsteer"), {"launch", file.string(), "--grace", "5"});
  const auto code = launcher.wait_for_exit(100s);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string out = launcher.out() + launcher.err();
  ASSERT_TRUE(code.has_value()) << "the secure launch did not end by itself\n" << out;
  EXPECT_EQ(*code, 0) << out;
  EXPECT_NE(out.find("START sent"), std::string::npos) << out;
  EXPECT_NE(out.find("REACHED"), std::string::npos) << out;
  const std::regex error_line(R"(targeting error: (\d+\.\d\d) mm)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, error_line)) << out;
  const double error_mm = std::stod(m[1]);
  std::printf("secure over DDS: targeting error %.2f mm, launch %.1f s wall\n", error_mm, wall_s);
  EXPECT_LE(error_mm, 2.0) << out;
  EXPECT_EQ(out.find("Security plugin"), std::string::npos) << "a participant failed its security plugins\n" << out;
  // The recorder's own participant is secure too: it recorded the run.
  ASSERT_TRUE(fs::exists(dir / "run" / "recording.mcap"));
  EXPECT_GT(fs::file_size(dir / "run" / "recording.mcap"), 10000u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nsteer::testing
