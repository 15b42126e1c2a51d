// The operator's commands from the command line, as a user runs them: `nsteer stop|start|
// retract|reset` publish system/command on the given domain with origin "cli@<host>" and the
// --node target; bad arguments exit 2 naming the option; no reader → exit 1, nothing sent.
#include <cstdlib>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include <nsteer/msgs/types.hpp>
#include <nsteer/testing/domain.hpp>
#include <nsteer/testing/probe.hpp>
#include <nsteer/testing/process.hpp>

namespace nsteer::testing {
namespace {

using nsteer::system::Command;
using nsteer::system::CommandKind;

std::string nsteer_bin() {
  const char* dir = std::getenv("NSTEER_BIN_DIR");
  return std::string(dir != nullptr ? dir : ".") + "/nsteer";
}

int run(const std::vector<std::string>& args, std::string* err = nullptr) {
  ChildProcess p(nsteer_bin(), args, ProcessOptions::quiet());
  const auto code = p.wait_for_exit(20s);
  if (err != nullptr) *err = p.err();
  return code.value_or(-1);
}

TEST(OperatorCli, BadArgumentsExit2NamingTheOption) {
  std::string err;
  EXPECT_EQ(run({"stop", "--domain", "abc"}, &err), 2);
  EXPECT_NE(err.find("--domain"), std::string::npos) << err;
  EXPECT_EQ(run({"retract", "now"}, &err), 2);
  EXPECT_NE(err.find("unexpected argument 'now'"), std::string::npos) << err;
  EXPECT_EQ(run({"reset", "--force"}, &err), 2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_EQ(run({"start", "--wait", "-1"}, &err), 2);
  EXPECT_NE(err.find("--wait"), std::string::npos) << err;
}

TEST(OperatorCli, NoReaderExits1AndSaysSo) {
  std::string err;
  EXPECT_EQ(run({"stop", "--domain", std::to_string(unique_domain()), "--wait", "0.5"}, &err), 1);
  EXPECT_NE(err.find("no node reads system/command"), std::string::npos) << err;
}

TEST(OperatorCli, EachCommandReachesAReaderWithItsOriginAndTarget) {
  Probe probe(unique_domain());
  probe.listen<Command>("system/command", runtime::Qos::operator_command);
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  const std::string domain = std::to_string(unique_domain());
  const std::vector<std::pair<std::string, CommandKind>> cases = {{"stop", CommandKind::COMMAND_STOP},
                                                                  {"retract", CommandKind::COMMAND_RETRACT},
                                                                  {"reset", CommandKind::COMMAND_RESET},
                                                                  {"start", CommandKind::COMMAND_START}};
  for (const auto& [name, kind] : cases) {
    const std::string target = name == "stop" ? "nid_driver" : "";
    std::vector<std::string> args = {name, "--domain", domain};
    if (!target.empty()) args.insert(args.end(), {"--node", target});
    std::string err;
    ASSERT_EQ(run(args, &err), 0) << name << ": " << err;
    const auto got = probe.wait_for<Command>(
        "system/command", runtime::Qos::operator_command, [&, k = kind](const Command& c) { return c.kind() == k; },
        5s);
    ASSERT_TRUE(got.has_value()) << name << " not received";
    EXPECT_EQ(got->origin(), std::string("cli@") + host);
    EXPECT_EQ(got->target_node(), target);
    EXPECT_GT(got->stamp(), 0);
  }
}

}  // namespace
}  // namespace nsteer::testing
