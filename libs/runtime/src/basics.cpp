#include <chrono>

#include <nsteer/runtime/qos.hpp>
#include <nsteer/runtime/status.hpp>
#include <nsteer/runtime/time.hpp>

namespace nsteer::runtime {

Nanos wall_clock_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace {
constexpr std::pair<Qos, std::string_view> kQosNames[] = {
    {Qos::sensor, "sensor"}, {Qos::state, "state"}, {Qos::command, "command"},
    {Qos::image, "image"},   {Qos::event, "event"}, {Qos::heartbeat, "heartbeat"},
    {Qos::operator_command, "operator_command"},
};
}  // namespace

std::string_view to_string(Qos qos) {
  for (const auto& [q, name] : kQosNames) {
    if (q == qos) return name;
  }
  return "unknown";
}

std::optional<Qos> qos_from_string(std::string_view name) {
  for (const auto& [q, n] : kQosNames) {
    if (n == name) return q;
  }
  return std::nullopt;
}

std::string_view to_string(Severity severity) {
  switch (severity) {
    case Severity::debug: return "debug";
    case Severity::info: return "info";
    case Severity::warn: return "warn";
    case Severity::error: return "error";
    case Severity::fatal: return "fatal";
  }
  return "unknown";
}

std::string_view to_string(NodeState state) {
  switch (state) {
    case NodeState::starting: return "starting";
    case NodeState::ok: return "ok";
    case NodeState::degraded: return "degraded";
    case NodeState::fault: return "fault";
    case NodeState::stopping: return "stopping";
  }
  return "unknown";
}

}  // namespace nsteer::runtime
