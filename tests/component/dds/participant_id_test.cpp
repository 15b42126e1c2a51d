// choose_participant_id (components/dds participant_id.hpp): never an id whose unicast ports
// have a shared-memory segment, never one id twice in a process, never a port above 65535.
#include <nsteer/dds/participant_id.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

namespace nsteer::dds {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;

struct ShmDir {
  fs::path dir = fs::temp_directory_path() / ("nsteer_shm_test_" + std::to_string(::getpid()));
  ShmDir() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~ShmDir() { fs::remove_all(dir); }
  void segment(long port) const { std::ofstream(dir / ("fastrtps_port" + std::to_string(port))) << ""; }
};

long meta_port(int domain, int id) { return 7400 + 250L * domain + 10 + 2L * id; }
long user_port(int domain, int id) { return 7400 + 250L * domain + 11 + 2L * id; }

TEST(ParticipantId, SkipsIdsWhosePortsHaveASegmentAndIdsGivenBefore) {
  ShmDir shm;
  const fdds::DomainParticipantQos& qos = fdds::PARTICIPANT_QOS_DEFAULT;
  constexpr int kDomain = 201;  // each test its own domain: ids given out stay given in this process
  const int first = choose_participant_id(qos, kDomain, shm.dir);
  ASSERT_GE(first, 0);
  ASSERT_LE(first, 119);
  // A dead process left its ports behind at the next two ids (metatraffic of one, user data of
  // the other): the next choice skips both, and the id given before.
  shm.segment(meta_port(kDomain, (first + 1) % 120));
  shm.segment(user_port(kDomain, (first + 2) % 120));
  const int second = choose_participant_id(qos, kDomain, shm.dir);
  EXPECT_EQ(second, (first + 3) % 120);
}

TEST(ParticipantId, EveryIdTakenGivesAnIdNotGivenBeforeThenNone) {
  ShmDir shm;
  const fdds::DomainParticipantQos& qos = fdds::PARTICIPANT_QOS_DEFAULT;
  constexpr int kDomain = 202;
  for (int id = 0; id < 120; ++id) shm.segment(meta_port(kDomain, id));
  std::set<int> ids;
  for (int k = 0; k < 120; ++k) {
    const int id = choose_participant_id(qos, kDomain, shm.dir);
    ASSERT_GE(id, 0) << "call " << k;
    EXPECT_TRUE(ids.insert(id).second) << "id " << id << " given twice";
  }
  EXPECT_EQ(choose_participant_id(qos, kDomain, shm.dir), -1) << "all 120 given: Fast DDS chooses";
}

TEST(ParticipantId, PortsStayBelow65536OnTheLastDomain) {
  ShmDir shm;
  const fdds::DomainParticipantQos& qos = fdds::PARTICIPANT_QOS_DEFAULT;
  std::set<int> ids;
  for (int k = 0; k < 200; ++k) {
    const int id = choose_participant_id(qos, 232, shm.dir);
    if (id < 0) break;
    ids.insert(id);
    EXPECT_LE(user_port(232, id), 65535) << "id " << id;
  }
  EXPECT_EQ(ids.size(), 63u) << "ids 0..62 on domain 232 (7400 + 250·232 + 11 + 2·62 = 65535)";
}

TEST(ParticipantId, AProfileIdIsKept) {
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.wire_protocol().participant_id = 7;
  assign_participant_id(qos, 203);
  EXPECT_EQ(qos.wire_protocol().participant_id, 7);
  fdds::DomainParticipantQos chosen = fdds::PARTICIPANT_QOS_DEFAULT;
  assign_participant_id(chosen, 203);
  EXPECT_GE(chosen.wire_protocol().participant_id, 0);
  EXPECT_NE(chosen.wire_protocol().participant_id, -1);
}

}  // namespace
}  // namespace nsteer::dds
