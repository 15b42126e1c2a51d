// QoS classes (DESIGN.md §3). Code names a class; deploy/qos/nsteer.xml defines it.
#pragma once

#include <optional>
#include <string_view>

namespace nsteer::runtime {

enum class Qos {
  sensor,     // best effort, keep last 1
  state,      // reliable, keep last 1
  command,    // reliable, keep last 1, deadline
  image,      // reliable, keep last 2, shared memory on one host
  event,      // reliable, transient local, keep last 100
  heartbeat,  // best effort, liveliness
  operator_command,  // reliable, keep last 32, no deadline: system/command (STOP then RESET both arrive)
};

std::string_view to_string(Qos qos);
std::optional<Qos> qos_from_string(std::string_view name);

}  // namespace nsteer::runtime
