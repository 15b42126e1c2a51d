// `nsteer start|stop|retract|reset [--node NAME] [--domain N] [--wait S]`: the operator's
// commands on system/command (QoS command, reliable), origin "cli@<hostname>". The command is
// sent once a reader of system/command has matched (a volatile reliable sample written before
// discovery reaches nobody), then the process lingers briefly so the reliable writer can
// deliver it. Exit 0 sent, 1 no reader within --wait, 2 bad usage.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <unistd.h>

#include <nsteer/cli/command.hpp>
#include <nsteer/dds/executor.hpp>

#include "recording_cli.hpp"
#include "system.h"

namespace nsteer::cli {
namespace {

using nsteer::system::CommandKind;

std::string usage(const std::string& name) {
  return "nsteer " + name +
         " [--node NAME] [--domain N] [--wait S] [--qos-file FILE]\n"
         "       --node: only the node of that name acts on it (default: every node)\n"
         "       --domain: DDS domain (default $NSTEER_DOMAIN or 0); --wait: seconds to wait for a\n"
         "       reader of system/command (default 3)";
}

std::string hostname() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "unknown";
  return host;
}

int send(const std::string& name, CommandKind kind, Args args) {
  const std::string node = take_option(args, "--node", "");
  const double wait_s = take_number(args, "--wait", 3.0);
  const int domain = recording::take_domain(args);
  const std::string qos_file = recording::take_qos_file(args);
  reject_unknown_options(args);
  if (!args.empty())
    throw UsageError("nsteer " + name + ": unexpected argument '" + args[0] + "' (usage: " + usage(name) +
                     ")");
  if (wait_s <= 0.0 || wait_s > 600.0) throw UsageError("option --wait: must be in (0, 600] s");
  if (node.find_first_of(" \t/") != std::string::npos) {
    throw UsageError("option --node: '" + node + "' is not a node name");
  }

  dds::ExecutorOptions eo;
  eo.domain = domain;
  eo.qos_file = qos_file;
  eo.process = "nsteer " + name;
  eo.host = hostname();
  eo.handle_signals = false;
  dds::DdsExecutor exec(eo);
  runtime::Context& ctx = exec.make_context({"cli", "cli", "", eo.host});
  auto writer = ctx.writer<nsteer::system::Command>("system/command", runtime::Qos::operator_command);
  std::thread loop([&] { exec.run(); });

  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  while (exec.matched("system/command", runtime::Direction::write) < 1 && elapsed() < wait_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const int readers = exec.matched("system/command", runtime::Direction::write);
  int code = 0;
  if (readers < 1) {
    std::fprintf(stderr, "nsteer %s: no node reads system/command on domain %d after %.1f s; nothing sent\n",
                 name.c_str(), domain, wait_s);
    code = 1;
  } else {
    nsteer::system::Command c;
    c.stamp(ctx.now());
    c.kind(kind);
    c.origin("cli@" + eo.host);
    c.target_node(node);
    if (!writer.write(c)) {
      std::fprintf(stderr, "nsteer %s: writing system/command failed\n", name.c_str());
      code = 1;
    } else {
      // Readers that matched a moment later (discovery in progress) still get it: reliable, and
      // the participant stays up while the writer delivers.
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      std::printf("sent %s to %s on domain %d (%d reader%s)\n", name.c_str(),
                  node.empty() ? "every node" : node.c_str(), domain, readers, readers == 1 ? "" : "s");
    }
  }
  exec.stop();
  loop.join();
  return code;
}

int start_main(const Args& a) { return send("start", CommandKind::COMMAND_START, a); }
int stop_main(const Args& a) { return send("stop", CommandKind::COMMAND_STOP, a); }
int retract_main(const Args& a) { return send("retract", CommandKind::COMMAND_RETRACT, a); }
int reset_main(const Args& a) { return send("reset", CommandKind::COMMAND_RESET, a); }

const CommandRegistrar reg_start{
    {"start", "send START on system/command (ARMED, then the insertion)", usage("start"), &start_main}};
const CommandRegistrar reg_stop{
    {"stop", "send STOP on system/command (every axis to rest)", usage("stop"), &stop_main}};
const CommandRegistrar reg_retract{
    {"retract", "send RETRACT on system/command (back out along the path)", usage("retract"), &retract_main}};
const CommandRegistrar reg_reset{
    {"reset", "send RESET on system/command (clear a latched STOP or FAULT)", usage("reset"), &reset_main}};

}  // namespace
}  // namespace nsteer::cli
