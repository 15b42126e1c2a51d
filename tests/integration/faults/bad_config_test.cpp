// Every file of tests/fixtures/bad_config/<component>/ (format in its README.md) is refused
// through the component registry with a runtime::ConfigError naming the file and the key the
// file's "# Error must name:" line gives; every registered component has its fixtures.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nsteer/runtime/component.hpp>
#include <nsteer/runtime/params.hpp>

namespace fs = std::filesystem;
namespace rt = nsteer::runtime;

namespace {

fs::path fixture_root() {
  const char* src = std::getenv("NSTEER_SOURCE_DIR");
  return fs::path(src != nullptr ? src : NSTEER_SOURCE_DIR_DEFAULT) / "tests" / "fixtures" / "bad_config";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The key from the "# Error must name: KEY" line; empty when the line is missing.
std::string expected_key(const std::string& text) {
  const std::string tag = "# Error must name: ";
  const auto at = text.find(tag);
  if (at == std::string::npos) return {};
  const auto end = text.find('\n', at);
  std::string key = text.substr(at + tag.size(), end - at - tag.size());
  while (!key.empty() && (key.back() == ' ' || key.back() == '\r')) key.pop_back();
  return key;
}

// key appears in what as a whole word (not as a piece of a longer key: "rate" in "rate_hz").
bool names_key(const std::string& what, const std::string& key) {
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; };
  for (auto at = what.find(key); at != std::string::npos; at = what.find(key, at + 1)) {
    const bool start = at == 0 || !word(what[at - 1]);
    const bool end = at + key.size() == what.size() || !word(what[at + key.size()]);
    if (start && end) return true;
  }
  return false;
}

std::vector<fs::path> fixtures_of(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

TEST(BadConfig, EveryRegisteredComponentHasItsFixtures) {
  const auto& registry = rt::ComponentRegistry::global();
  ASSERT_GE(registry.names().size(), 14u) << "components not linked in";
  for (const auto& name : registry.names()) {
    const fs::path dir = fixture_root() / name;
    std::set<std::string> stems;
    for (const auto& f : fixtures_of(dir)) stems.insert(f.stem().string());
    for (const char* needed : {"unknown_key", "wrong_type", "out_of_range"}) {
      EXPECT_TRUE(stems.count(needed)) << dir << " lacks " << needed << ".yaml";
    }
    const bool has_backends = !registry.find(name)->backends.empty();
    const char* backend_case = has_backends ? "bad_backend" : "backend_given";
    EXPECT_TRUE(stems.count(backend_case)) << dir << " lacks " << backend_case << ".yaml";
  }
  // No directory for a component that does not exist (a renamed component leaves none behind).
  for (const auto& e : fs::directory_iterator(fixture_root())) {
    if (e.is_directory()) {
      EXPECT_NE(registry.find(e.path().filename().string()), nullptr) << e.path() << ": no such component";
    }
  }
}

TEST(BadConfig, EachFixtureIsRefusedNamingFileAndKey) {
  const auto& registry = rt::ComponentRegistry::global();
  int checked = 0;
  for (const auto& name : registry.names()) {
    for (const auto& file : fixtures_of(fixture_root() / name)) {
      SCOPED_TRACE(file.string());
      const std::string text = read_text(file);
      const std::string key = expected_key(text);
      ASSERT_FALSE(key.empty()) << "no '# Error must name:' line";
      const YAML::Node doc = YAML::LoadFile(file.string());
      ASSERT_EQ(doc["component"].as<std::string>(), name) << "fixture in the wrong directory";
      const std::string backend = doc["backend"] ? doc["backend"].as<std::string>() : std::string();
      const rt::ComponentDef* def = registry.find(name);
      rt::ParamReader params(doc["params"], file.string(), "params");
      try {
        def->load_checked(params, backend, rt::yaml_where(file.string(), doc));
        ADD_FAILURE() << "accepted";
      } catch (const rt::ConfigError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(file.string()), std::string::npos) << "error does not name the file: " << what;
        if (std::getenv("NSTEER_PRINT_ERRORS") != nullptr) std::printf("%s\n", what.c_str());
        EXPECT_TRUE(names_key(what, key)) << "error does not name '" << key << "': " << what;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not a ConfigError: " << e.what();
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 100);
}
