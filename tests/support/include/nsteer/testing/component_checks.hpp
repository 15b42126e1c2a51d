// Checks every component test makes, header-only (no DDS: usable by SimExecutor tests that do not
// link nsteer::test_support; add tests/support/include to their include path).
//
//   expect_readme_lists_topics(README_PATH, ctx.declared());
//   expect_bad_params_name_the_key("sim_world", "", {{"{rate_hz: 5}", "rate_hz"}});
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/runtime/node.hpp>
#include <nsteer/runtime/params.hpp>
#include <nsteer/runtime/sim_executor.hpp>

namespace nsteer::testing {

// Every declared topic has a row "| writes | `topic`" or "| reads | `topic`" in the README.
inline void expect_readme_lists_topics(const std::string& readme_path,
                                       const std::vector<runtime::TopicDecl>& declared) {
  std::ifstream in(readme_path);
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().empty()) {
    ADD_FAILURE() << readme_path << " not found or empty";
    return;
  }
  EXPECT_FALSE(declared.empty()) << "no topic declared";
  for (const auto& d : declared) {
    const std::string row =
        std::string(d.direction == runtime::Direction::write ? "| writes | `" : "| reads | `") + d.topic + "`";
    const std::size_t at = text.str().find(row);
    if (at == std::string::npos) {
      ADD_FAILURE() << readme_path << " lacks the row \"" << row << "\"";
      continue;
    }
    // The row names the QoS class the code uses, as a cell of its own.
    const std::size_t end = text.str().find('\n', at);
    const std::string line = text.str().substr(at, end == std::string::npos ? std::string::npos : end - at);
    const std::string cell = "| " + std::string(runtime::to_string(d.qos)) + " |";
    EXPECT_NE(line.find(cell), std::string::npos)
        << readme_path << ": the row of " << d.topic << " does not give its QoS class \"" << cell << "\": " << line;
  }
}

// Each parameter map (YAML text) is refused with a ConfigError naming its key.
inline void expect_bad_params_name_the_key(const std::string& component, const std::string& backend,
                                           const std::vector<std::pair<std::string, std::string>>& cases) {
  for (const auto& [text, key] : cases) {
    runtime::SimExecutor exec;
    YAML::Node params = YAML::Load(text);
    runtime::ParamReader r(params, "test.yaml", component);
    try {
      exec.add_component({component, component, backend, "sim"}, r);
      ADD_FAILURE() << component << ": " << text << " was accepted";
    } catch (const runtime::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace nsteer::testing
