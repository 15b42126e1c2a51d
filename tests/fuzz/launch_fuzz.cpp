// libFuzzer target for the launch-file parser (nsteer::runtime::load_launch_file) and the
// parameter reader behind every component's Params::load. Any input must end in a parsed
// LaunchSpec or a runtime::ConfigError: another exception, a crash, a leak or undefined
// behaviour (the target is built with -fsanitize=fuzzer,address,undefined) is a finding.
//
// Each input is written to a file (load_launch_file takes a path); then every node's parameter
// map is read key by key with a getter of a type picked from the key's hash, so the typed
// conversions see whatever values the fuzzer put there.
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include <nsteer/runtime/launch.hpp>
#include <nsteer/runtime/params.hpp>

namespace {

namespace rt = nsteer::runtime;

const std::string& scratch_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    std::string d = dir != nullptr && *dir != '\0' ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
    return d + "/nsteer_launch_fuzz_" + std::to_string(getpid()) + ".yaml";
  }();
  return path;
}

void read_params(rt::ParamReader& r, const YAML::Node& map, int depth) {
  if (!map.IsMap()) return;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) continue;
    const std::string key = kv.first.Scalar();
    try {
      switch (std::hash<std::string>{}(key) % 9) {
        case 0: r.optional<double>(key, 1.0, "", "", rt::Range{-10.0, 10.0}); break;
        case 1: r.optional<int>(key, 1, "", "", rt::Range{0.0, 100.0}); break;
        case 2: r.optional<bool>(key, false, "", ""); break;
        case 3: r.optional<std::string>(key, "", "", ""); break;
        case 4: r.optional<std::vector<double>>(key, {}, "", ""); break;
        case 5: r.optional<std::array<double, 3>>(key, {0.0, 0.0, 1.0}, "", ""); break;
        case 6: r.choice(key, "a", {"a", "b"}, ""); break;
        case 7: r.optional<std::uint32_t>(key, 0u, "", ""); break;
        default:
          if (depth < 3) {
            rt::ParamReader child = r.child(key);
            read_params(child, map[key], depth + 1);
            child.finish();
          }
      }
    } catch (const rt::ConfigError&) {
      // expected for most inputs
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratch_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  try {
    const rt::LaunchSpec spec = rt::load_launch_file(path);
    for (const auto& p : spec.processes)
      for (const auto& n : p.nodes) {
        rt::ParamReader r(n.params, spec.file, n.path + ".params");
        read_params(r, n.params, 0);
        try {
          r.finish();
        } catch (const rt::ConfigError&) {
        }
      }
  } catch (const rt::ConfigError&) {
    // the documented outcome for a bad file
  } catch (const std::exception& e) {
    std::fprintf(stderr, "launch_fuzz: not a ConfigError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
