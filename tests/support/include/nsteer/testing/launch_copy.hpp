// A launch file of the tree (launch_configs/...) loaded for a test and changed only where the
// test needs it: its own DDS domain, the source tree's QoS file, node parameters by node name.
// Used by the tests that run the real sim_gelatin.yaml / sim_three_hosts.yaml shortened.
//
//   LaunchCopy launch("launch_configs/sim_gelatin.yaml", unique_domain());
//   launch.set("sim_world", "target_mm", YAML::Load("[1.5, -1.0, 25.0]"));
//   launch.write(dir / "launch.yaml");
#pragma once

#include <filesystem>
#include <string>

#include <yaml-cpp/yaml.h>

namespace nsteer::testing {

class LaunchCopy {
 public:
  // launch_config: relative to the source tree (NSTEER_SOURCE_DIR).
  LaunchCopy(const std::string& launch_config, int domain);

  // params[key] = value of the node named `node`; std::invalid_argument when the file has none.
  void set(const std::string& node, const std::string& key, const YAML::Node& value);
  // The node named `name` (Undefined when there is none).
  YAML::Node node(const std::string& name) const;
  YAML::Node& root() { return root_; }
  int domain() const { return domain_; }
  void write(const std::filesystem::path& path) const;

 private:
  std::string launch_config_;
  int domain_;
  YAML::Node root_;
};

}  // namespace nsteer::testing
