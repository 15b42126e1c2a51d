#include <nsteer/dds/participant_id.hpp>

#include <algorithm>
#include <mutex>
#include <set>
#include <string>
#include <system_error>

#include <unistd.h>

namespace nsteer::dds {

namespace fs = std::filesystem;

namespace {

// Fast DDS's PortParameters::getUnicastPort exits the process above 65535; the participant ids of
// one domain are the ones whose ports stay inside its domainIDGain-wide block.
int max_participant_id(const eprosima::fastrtps::rtps::PortParameters& port, int domain) {
  const long base = static_cast<long>(port.portBase) + static_cast<long>(port.domainIDGain) * domain;
  const long highest_offset = std::max(port.offsetd1, port.offsetd3);
  const long gain = std::max<long>(1, port.participantIDGain);
  const long in_block = (static_cast<long>(port.domainIDGain) - 1 - highest_offset) / gain;
  const long below_limit = (65535 - base - highest_offset) / gain;
  return static_cast<int>(std::max<long>(0, std::min(in_block, below_limit)));
}

bool segment_exists(const fs::path& shm_dir, long port) {
  std::error_code ec;
  return fs::exists(shm_dir / ("fastrtps_port" + std::to_string(port)), ec);
}

std::mutex given_mutex;
std::set<std::pair<int, int>> given;  // (domain, id) handed out in this process

}  // namespace

int choose_participant_id(const eprosima::fastdds::dds::DomainParticipantQos& qos, int domain,
                          const fs::path& shm_dir) {
  const auto& port = qos.wire_protocol().port;
  const int count = max_participant_id(port, domain) + 1;
  const int start = static_cast<int>(::getpid() % count);
  std::lock_guard<std::mutex> lock(given_mutex);
  int fallback = -1;
  for (int k = 0; k < count; ++k) {
    const int id = (start + k) % count;
    if (given.contains({domain, id})) continue;
    if (fallback < 0) fallback = id;
    // Fast DDS's own formula (metatraffic unicast, offset d1); user unicast is offset d3 instead.
    const long meta = port.getUnicastPort(static_cast<uint32_t>(domain), static_cast<uint32_t>(id));
    const long user = meta - port.offsetd1 + port.offsetd3;
    if (!segment_exists(shm_dir, meta) && !segment_exists(shm_dir, user)) {
      given.insert({domain, id});
      return id;
    }
  }
  if (fallback >= 0) given.insert({domain, fallback});
  return fallback;  // -1: every id of the domain was given out in this process
}

void assign_participant_id(eprosima::fastdds::dds::DomainParticipantQos& qos, int domain) {
  if (qos.wire_protocol().participant_id >= 0) return;  // the profile chose
  qos.wire_protocol().participant_id = choose_participant_id(qos, domain);  // -1: Fast DDS chooses
}

}  // namespace nsteer::dds
