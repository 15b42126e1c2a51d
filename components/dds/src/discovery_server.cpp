#include <nsteer/dds/discovery_server.hpp>

#include <arpa/inet.h>

#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>

namespace nsteer::dds {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

std::optional<ServerLocator> parse_server_locator(const std::string& text) {
  ServerLocator s;
  const auto colon = text.rfind(':');
  s.address = text.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string port = text.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > 65535) return std::nullopt;
    s.port = static_cast<int>(p);
  }
  in_addr parsed{};
  if (::inet_pton(AF_INET, s.address.c_str(), &parsed) != 1) return std::nullopt;
  return s;
}

bool is_discovery_client(const fdds::DomainParticipantQos& qos) {
  const auto p = qos.wire_protocol().builtin.discovery_config.discoveryProtocol;
  return p == frtps::DiscoveryProtocol_t::CLIENT || p == frtps::DiscoveryProtocol_t::SUPER_CLIENT;
}

std::optional<ServerLocator> apply_discovery_server(fdds::DomainParticipantQos& qos, const std::string& profile,
                                                    const std::string& server) {
  std::string text = server;
  std::string source = "the launch file's discovery_server";
  if (text.empty()) {
    const char* env = std::getenv(kDiscoveryServerEnv);
    if (env == nullptr || *env == '\0') return std::nullopt;
    text = env;
    source = std::string("$") + kDiscoveryServerEnv;
  }
  const auto locator = parse_server_locator(text);
  if (!locator) throw std::invalid_argument(source + ": '" + text + "' is not IPV4[:PORT]");
  if (!is_discovery_client(qos)) {
    throw std::invalid_argument(source + " is " + text + " but participant profile '" + profile +
                                "' uses simple (multicast) discovery: use discovery_client (or "
                                "discovery_super_client for tools)");
  }
  frtps::RemoteServerAttributes remote;
  if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(0, remote.guidPrefix)) {
    throw std::logic_error("Fast DDS has no default prefix for discovery server 0");
  }
  frtps::Locator_t udp;
  udp.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(udp, locator->address);
  udp.port = static_cast<std::uint32_t>(locator->port);
  remote.metatrafficUnicastLocatorList.push_back(udp);
  auto& servers = qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers;
  servers.clear();
  servers.push_back(remote);
  return locator;
}

namespace {

// Waits for the participant whose GUID prefix is the first server's.
class ServerWatch final : public fdds::DomainParticipantListener {
 public:
  explicit ServerWatch(frtps::GuidPrefix_t server) : server_(server) {}
  void on_participant_discovery(fdds::DomainParticipant* /*participant*/,
                                frtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != frtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    if (info.info.m_guid.guidPrefix != server_) return;
    std::lock_guard lock(mutex_);
    found_ = true;
    cv_.notify_all();
  }
  bool wait(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return found_; });
  }

 private:
  frtps::GuidPrefix_t server_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool found_ = false;
};

}  // namespace

bool wait_for_discovery_server(int domain, const fdds::DomainParticipantQos& qos, std::chrono::milliseconds timeout) {
  const auto& servers = qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers;
  if (!is_discovery_client(qos) || servers.empty()) return true;  // nothing to wait for
  ServerWatch watch(servers.front().guidPrefix);
  fdds::DomainParticipantQos probe = qos;
  probe.name("nsteer launch: discovery server check");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* participant =
      factory->create_participant(static_cast<fdds::DomainId_t>(domain), probe, &watch, fdds::StatusMask::none());
  if (participant == nullptr) return false;
  const bool found = watch.wait(timeout);
  participant->set_listener(nullptr);
  factory->delete_participant(participant);
  return found;
}

}  // namespace nsteer::dds
