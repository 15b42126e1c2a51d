// Bad DDS Security files at start (deploy/README.md, "DDS Security"): a component started on a
// launch file with `security: {dir: ...}` whose identity is broken exits 2 at once with an
// error naming the file and the cause, before any participant exists; `nsteer launch` checks
// every identity of its host first and starts nothing. Each case breaks one thing in a copy of a
// good make-certs.sh folder; the good folder itself starts the component (the check that
// makes the others able to fail).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nsteer/testing/component.hpp>

#include "security_fixture.hpp"

namespace nsteer::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string launch_text(int domain, const fs::path& security_dir) {
  return "domain: " + std::to_string(domain) + "\n" + "qos_file: " + source_path("deploy/qos/nsteer.xml") +
         "\n" + "security: {dir: " + security_dir.string() + "}\n" +
         "hosts: {local: {address: 127.0.0.1}}\n"
         "processes:\n"
         "  - name: robot\n"
         "    host: local\n"
         "    nodes:\n"
         "      - {name: robot_driver, component: robot_driver, backend: sim}\n"
         "  - name: tracker\n"
         "    host: local\n"
         "    nodes:\n"
         "      - {name: health, component: health_monitor}\n";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

class SecurityBadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    good_ = new TempCerts("bad_good", "robot tracker nsteer");
    other_ = new TempCerts("bad_other", "robot");
  }
  static void TearDownTestSuite() {
    delete good_;
    delete other_;
  }
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nsteer_certs_case_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::copy(good_->dir(), dir_, fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Starts the robot process on dir_ and expects exit 2 with every piece of `expected` in its
  // stderr.
  void expect_refused(const std::vector<std::string>& expected) {
    const int domain = unique_domain();
    auto file = TempLaunchFile::from_text(launch_text(domain, dir_));
    auto robot = start_process("nsteer_robot_driver", file, "robot", domain, {}, ProcessOptions::quiet());
    const auto code = robot->wait_for_exit(10s);
    ASSERT_TRUE(code.has_value()) << "the component kept running on a bad identity\n" << robot->err();
    EXPECT_EQ(*code, 2) << robot->err();
    for (const auto& piece : expected) EXPECT_NE(robot->err().find(piece), std::string::npos) << robot->err();
    EXPECT_EQ(robot->err().find("node(s) on domain"), std::string::npos) << "it started: " << robot->err();
  }

  fs::path robot(const std::string& file) const { return dir_ / "robot" / file; }
  static TempCerts* good_;
  static TempCerts* other_;
  fs::path dir_;
};
TempCerts* SecurityBadInput::good_ = nullptr;
TempCerts* SecurityBadInput::other_ = nullptr;

TEST_F(SecurityBadInput, TheGoodFolderStartsTheComponent) {
  const int domain = unique_domain();
  auto file = TempLaunchFile::from_text(launch_text(domain, dir_));
  auto robot = start_process("nsteer_robot_driver", file, "robot", domain, {}, ProcessOptions::quiet());
  ASSERT_TRUE(robot->wait_for_output("node(s) on domain", 10s)) << robot->err();
  robot->signal(SIGTERM);
  EXPECT_EQ(robot->wait_for_exit(5s), std::optional<int>(0)) << robot->err();
}

TEST_F(SecurityBadInput, MissingCertificate) {
  fs::remove(robot("cert.pem"));
  expect_refused({robot("cert.pem").string(), "identity certificate not found"});
}

TEST_F(SecurityBadInput, MissingIdentityFolder) {
  fs::remove_all(dir_ / "robot");
  expect_refused({(dir_ / "robot").string(), "identity folder not found"});
}

TEST_F(SecurityBadInput, GarbledCertificate) {
  spit(robot("cert.pem"), "-----BEGIN CERTIFICATE-----\nnot base64 at all\n-----END CERTIFICATE-----\n");
  expect_refused({robot("cert.pem").string(), "not a PEM X.509 identity certificate"});
}

TEST_F(SecurityBadInput, ExpiredCertificate) {
  // The same key, re-signed by the same CA with a validity that ended yesterday.
  TempCerts::run("openssl req -new -key " + robot("key.pem").string() + " -subj /O=nsteer/CN=robot -out " +
                 (dir_ / "robot.csr").string() + " && openssl x509 -req -in " + (dir_ / "robot.csr").string() +
                 " -CA " + (dir_ / "ca.pem").string() + " -CAkey " + (dir_ / "ca" / "ca.key").string() +
                 " -CAcreateserial -CAserial " + (dir_ / "ca" / "ca.srl").string() + " -days -1 -out " +
                 robot("cert.pem").string() + " 2> /dev/null");
  expect_refused({robot("cert.pem").string(), "identity certificate expired on"});
}

TEST_F(SecurityBadInput, CertificateOfAnotherCa) {
  fs::copy_file(other_->dir() / "robot" / "cert.pem", robot("cert.pem"), fs::copy_options::overwrite_existing);
  fs::copy_file(other_->dir() / "robot" / "key.pem", robot("key.pem"), fs::copy_options::overwrite_existing);
  expect_refused({robot("cert.pem").string(), "not signed by the CA " + (dir_ / "ca.pem").string()});
}

TEST_F(SecurityBadInput, KeyOfAnotherIdentity) {
  fs::copy_file(dir_ / "tracker" / "key.pem", robot("key.pem"), fs::copy_options::overwrite_existing);
  expect_refused({robot("key.pem").string(), "private key does not belong to"});
}

TEST_F(SecurityBadInput, PermissionsOfAnotherIdentity) {
  fs::copy_file(dir_ / "tracker" / "permissions.p7s", robot("permissions.p7s"), fs::copy_options::overwrite_existing);
  expect_refused({robot("permissions.p7s").string(), "no grant for the subject 'CN=robot,O=nsteer'"});
}

TEST_F(SecurityBadInput, EditedPermissions) {
  // The robot grants itself control/*: the signature no longer matches.
  std::string text = slurp(robot("permissions.p7s"));
  const std::string granted = "<topic>actuation/robot_state</topic>";
  const auto at = text.find(granted);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, granted.size(), "<topic>control/*</topic>");
  spit(robot("permissions.p7s"), text);
  expect_refused({robot("permissions.p7s").string(), "permissions is not signed by the CA"});
}

TEST_F(SecurityBadInput, GovernanceSignedByAnotherCa) {
  fs::copy_file(other_->dir() / "governance.p7s", dir_ / "governance.p7s", fs::copy_options::overwrite_existing);
  expect_refused({(dir_ / "governance.p7s").string(), "governance is not signed by the CA"});
}

TEST_F(SecurityBadInput, NsteerLaunchChecksEveryIdentityAndStartsNothing) {
  fs::remove(dir_ / "tracker" / "cert.pem");  // the second process; the first is fine
  const int domain = unique_domain();
  auto file = TempLaunchFile::from_text(launch_text(domain, dir_));
  ChildProcess launcher(bin_path("nsteer"), {"launch", file.path()}, ProcessOptions::quiet());
  const auto code = launcher.wait_for_exit(10s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 2) << launcher.err();
  EXPECT_NE(launcher.err().find((dir_ / "tracker" / "cert.pem").string() + ": identity certificate not found"),
            std::string::npos)
      << launcher.err();
  EXPECT_NE(launcher.err().find("nothing was started"), std::string::npos) << launcher.err();
  EXPECT_EQ(launcher.out().find("started '"), std::string::npos) << launcher.out();
}

}  // namespace
}  // namespace nsteer::testing
