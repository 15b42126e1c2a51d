#include <nsteer/testing/launch_copy.hpp>

#include <fstream>
#include <stdexcept>

#include <nsteer/testing/process.hpp>

namespace nsteer::testing {

LaunchCopy::LaunchCopy(const std::string& launch_config, int domain)
    : launch_config_(launch_config), domain_(domain), root_(YAML::LoadFile(source_path(launch_config))) {
  root_["domain"] = domain;
  root_["qos_file"] = source_path("deploy/qos/nsteer.xml");
}

YAML::Node LaunchCopy::node(const std::string& name) const {
  for (const auto& p : root_["processes"]) {
    for (const auto& n : p["nodes"]) {
      if (n["name"].as<std::string>() == name) return n;
    }
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

void LaunchCopy::set(const std::string& node_name, const std::string& key, const YAML::Node& value) {
  YAML::Node n = node(node_name);
  if (!n.IsMap()) throw std::invalid_argument(launch_config_ + " has no node " + node_name);
  n["params"][key] = value;
}

void LaunchCopy::write(const std::filesystem::path& path) const {
  std::ofstream out(path);
  out << YAML::Dump(root_) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace nsteer::testing
