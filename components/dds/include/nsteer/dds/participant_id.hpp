// Which Fast DDS participant id a new participant takes (and so its unicast ports).
//
// Fast DDS 2.9 numbers participants per process (every process's first participant is id 0) and
// finds free ports by trying the next id's ("mutation"). A port whose process died keeps its
// shared-memory segment in /dev/shm; the next process that mutates onto it finds it unhealthy,
// removes it and creates a new one — while the live writers that talked to the dead process keep
// the old, now unlinked segment open and push every sample into it. A component restarted after
// a crash (systemd, or a test's SIGKILL) then discovers everyone and matches every topic but never
// receives a sample over shared memory (Fast-DDS issues #2811, #5053, #5469). Seen here as the
// restarted em_tracker / ft_sensor of dds_fault_group_KilledSensorsAndNidDriver that never
// reported ok: 5 of 11 runs with Fast DDS's own choice, 0 of 9 runs over UDP only, 0 of 13 runs
// with this choice (2026-12-14, load 7–33).
//
// choose_participant_id() picks an id none of whose unicast ports has a shared-memory segment,
// i.e. a port no process on this host has used since /dev/shm was last cleared, so a restarted
// process never lands on the port of the process it replaces. Ids already given out in this
// process are skipped too (Fast DDS refuses a participant id twice in one process).
#pragma once

#include <filesystem>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace nsteer::dds {

// The id for a participant of `qos` on `domain`, searching from a start derived from the process
// id. When every id of the domain has a segment, the first id not yet given out in this process
// (Fast DDS then mutates as before); -1 when this process has given out all of them.
int choose_participant_id(const eprosima::fastdds::dds::DomainParticipantQos& qos, int domain,
                          const std::filesystem::path& shm_dir = "/dev/shm");

// Sets qos.wire_protocol().participant_id by choose_participant_id() unless the profile gave one.
void assign_participant_id(eprosima::fastdds::dds::DomainParticipantQos& qos, int domain);

}  // namespace nsteer::dds
