// Discovery-server deployments (deploy/qos/README.md, deploy/README.md). A participant profile
// whose discovery protocol is CLIENT or SUPER_CLIENT (discovery_client, discovery_super_client
// in deploy/qos/nsteer.xml) talks to one `fastdds discovery -i 0` server instead of multicast.
// The server's address is part of the deployment, so it comes from the launch file
// (`discovery_server: {host: cell_pc, port: 11811}`); `nsteer launch` also exports it as
// $NSTEER_DISCOVERY_SERVER ("ADDRESS:PORT") for participants that do not read the launch file
// (recorder, `nsteer topic`). With neither, the XML's locator is used: a server on this host
// (127.0.0.1:11811).
//
//   fdds::DomainParticipantQos qos = ...from the profile...;
//   apply_discovery_server(qos, "discovery_client", "10.231.0.12:11811");  // "" = $NSTEER_DISCOVERY_SERVER
//   wait_for_discovery_server(domain, qos, 5s);   // false: no server answered
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace nsteer::dds {

inline constexpr const char* kDiscoveryServerEnv = "NSTEER_DISCOVERY_SERVER";
inline constexpr int kDefaultDiscoveryServerPort = 11811;  // `fastdds discovery`'s default

struct ServerLocator {
  std::string address;  // dotted IPv4
  int port = kDefaultDiscoveryServerPort;
  std::string text() const { return address + ":" + std::to_string(port); }
};

// "10.0.0.1:11811" or "10.0.0.1" (default port); nullopt when it is not IPv4[:port].
std::optional<ServerLocator> parse_server_locator(const std::string& text);

bool is_discovery_client(const eprosima::fastdds::dds::DomainParticipantQos& qos);  // CLIENT or SUPER_CLIENT

// Points a CLIENT / SUPER_CLIENT participant at `server` (empty: $NSTEER_DISCOVERY_SERVER; both
// empty: the profile's own list is kept). Returns the server used, if any. Throws
// std::invalid_argument naming the profile when a server is given but the profile uses simple
// (multicast) discovery — such a participant would silently discover nothing — or when the
// address does not parse.
std::optional<ServerLocator> apply_discovery_server(eprosima::fastdds::dds::DomainParticipantQos& qos,
                                                    const std::string& profile, const std::string& server);

// Creates a throwaway participant with `qos` (a client profile after apply_discovery_server)
// and waits until the first server of its list answers. `nsteer launch` calls it before
// starting anything, so an unreachable server is one clear error, not a half-started system.
bool wait_for_discovery_server(int domain, const eprosima::fastdds::dds::DomainParticipantQos& qos,
                               std::chrono::milliseconds timeout);

}  // namespace nsteer::dds
