// Certificates for the DDS Security tests: deploy/security/make-certs.sh run into a temporary
// folder by the test itself (never checked in), removed with the object.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <nsteer/testing/process.hpp>

namespace nsteer::testing {

class TempCerts {
 public:
  // make-certs.sh <tmp>/<tag> --components components; throws when the script fails.
  TempCerts(const std::string& tag, const std::string& components)
      : dir_(std::filesystem::temp_directory_path() /
             ("nsteer_certs_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    run(source_path("deploy/security/make-certs.sh") + " " + dir_.string() + " --components '" + components +
        "' > /dev/null");
  }
  ~TempCerts() { std::filesystem::remove_all(dir_); }
  TempCerts(const TempCerts&) = delete;
  TempCerts& operator=(const TempCerts&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  std::string identity(const std::string& name) const { return (dir_ / name).string(); }

  static void run(const std::string& command) {
    if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
  }

 private:
  std::filesystem::path dir_;
};

// Sets $NSTEER_SECURITY_IDENTITY while it lives: a Probe (a DdsExecutor) made meanwhile takes
// that identity; an empty identity makes a plain participant.
class IdentityScope {
 public:
  explicit IdentityScope(const std::string& identity) {
    if (identity.empty()) {
      ::unsetenv("NSTEER_SECURITY_IDENTITY");
    } else {
      ::setenv("NSTEER_SECURITY_IDENTITY", identity.c_str(), 1);
    }
  }
  ~IdentityScope() { ::unsetenv("NSTEER_SECURITY_IDENTITY"); }
  IdentityScope(const IdentityScope&) = delete;
  IdentityScope& operator=(const IdentityScope&) = delete;
};

}  // namespace nsteer::testing
