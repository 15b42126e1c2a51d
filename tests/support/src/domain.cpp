#include <nsteer/testing/domain.hpp>

#include <fastdds/rtps/common/PortParameters.h>

#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace nsteer::testing {

namespace {

constexpr int kFirstDomain = 100;
constexpr int kDomainCount = 130;  // [100, 229]: Fast DDS ports stay below 65535 up to 232

// Shared-memory port segments left in /dev/shm by processes of earlier tests on this domain (a
// SIGKILLed victim, a child killed at a timeout): no live test uses the domain now (its lock is
// ours), so they are dead, and a port Fast DDS finds dead is removed and recreated while others
// may still write into the old one (components/dds participant_id.hpp). Fast DDS's default
// port parameters (the tests' profiles do not change them): the domain's whole port block.
void remove_dead_shm_ports(int domain) {
  const eprosima::fastrtps::rtps::PortParameters ports;
  const long first = static_cast<long>(ports.portBase) + static_cast<long>(ports.domainIDGain) * domain;
  for (long port = first; port < first + ports.domainIDGain; ++port) {
    for (const char* suffix : {"", "_el"}) {
      const std::string name = "/dev/shm/fastrtps_port" + std::to_string(port) + suffix;
      ::unlink(name.c_str());
    }
  }
}

int claim_domain() {
  const int start = static_cast<int>(::getpid() % kDomainCount);
  for (int k = 0; k < kDomainCount; ++k) {
    const int domain = kFirstDomain + (start + k) % kDomainCount;
    const std::string path = "/tmp/nsteer-test-domain-" + std::to_string(domain) + ".lock";
    const int fd = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // fd stays open: the lock lives with the process
      remove_dead_shm_ports(domain);
      return domain;
    }
    ::close(fd);
  }
  throw std::runtime_error(
      "no free DDS test domain in [100, 229] (every /tmp/nsteer-test-domain-N.lock is held)");
}

}  // namespace

int unique_domain() {
  static const int domain = claim_domain();
  return domain;
}

}  // namespace nsteer::testing
