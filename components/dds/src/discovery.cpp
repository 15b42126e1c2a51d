#include <nsteer/dds/discovery.hpp>
#include <nsteer/dds/participant_id.hpp>

#include <algorithm>
#include <set>
#include <sstream>

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

namespace nsteer::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

template <class T>
std::string text_of(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

bool is_own(fdds::DomainParticipant* participant, const rtps::GUID_t& guid) {
  return participant != nullptr && participant->guid().guidPrefix == guid.guidPrefix;
}

}  // namespace

void TopicDiscovery::on_participant_discovery(fdds::DomainParticipant* participant,
                                              rtps::ParticipantDiscoveryInfo&& info) {
  const rtps::GUID_t& guid = info.info.m_guid;
  if (is_own(participant, guid)) return;
  const std::string prefix = text_of(guid.guidPrefix);
  std::lock_guard<std::mutex> lock(mutex_);
  switch (info.status) {
    case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
    case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT:
      participants_[prefix] = 1;
      break;
    case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
    case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
      participants_.erase(prefix);
      for (auto it = endpoints_.begin(); it != endpoints_.end();) {
        it = it->second.first == prefix ? endpoints_.erase(it) : std::next(it);
      }
      break;
  }
  changed_.notify_all();
}

void TopicDiscovery::on_publisher_discovery(fdds::DomainParticipant* participant,
                                            rtps::WriterDiscoveryInfo&& info) {
  const rtps::GUID_t& guid = info.info.guid();
  if (!include_own_ && is_own(participant, guid)) return;
  std::optional<Endpoint> endpoint;
  if (info.status != rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
    const auto& qos = info.info.m_qos;
    endpoint = Endpoint{info.info.topicName().to_string(), info.info.typeName().to_string(), true,
                        qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS,
                        qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS};
  }
  update(text_of(guid), text_of(guid.guidPrefix), std::move(endpoint));
}

void TopicDiscovery::on_subscriber_discovery(fdds::DomainParticipant* participant,
                                             rtps::ReaderDiscoveryInfo&& info) {
  const rtps::GUID_t& guid = info.info.guid();
  if (!include_own_ && is_own(participant, guid)) return;
  std::optional<Endpoint> endpoint;
  if (info.status != rtps::ReaderDiscoveryInfo::REMOVED_READER) {
    const auto& qos = info.info.m_qos;
    endpoint = Endpoint{info.info.topicName().to_string(), info.info.typeName().to_string(), false,
                        qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS,
                        qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS};
  }
  update(text_of(guid), text_of(guid.guidPrefix), std::move(endpoint));
}

void TopicDiscovery::update(const std::string& guid, const std::string& prefix,
                            std::optional<Endpoint> endpoint) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (endpoint) {
    endpoints_[guid] = {prefix, std::move(*endpoint)};
  } else {
    endpoints_.erase(guid);
  }
  changed_.notify_all();
}

std::vector<DiscoveredTopic> TopicDiscovery::summarize() const {
  std::map<std::string, DiscoveredTopic> by_name;
  std::map<std::string, std::set<std::string>> types;
  for (const auto& [guid, entry] : endpoints_) {
    const Endpoint& e = entry.second;
    DiscoveredTopic& t = by_name[e.topic];
    if (t.name.empty()) {
      t.name = e.topic;
      t.writers_all_reliable = true;
      t.writers_all_transient_local = true;
    }
    types[e.topic].insert(e.type);
    if (e.writer) {
      ++t.writers;
      t.writers_all_reliable = t.writers_all_reliable && e.reliable;
      t.writers_all_transient_local = t.writers_all_transient_local && e.transient_local;
    } else {
      ++t.readers;
    }
  }
  std::vector<DiscoveredTopic> out;
  for (auto& [name, t] : by_name) {
    t.type_names.assign(types[name].begin(), types[name].end());
    if (t.writers == 0) t.writers_all_reliable = t.writers_all_transient_local = false;
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<DiscoveredTopic> TopicDiscovery::topics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summarize();
}

std::optional<DiscoveredTopic> TopicDiscovery::topic(const std::string& name) const {
  for (auto& t : topics()) {
    if (t.name == name) return t;
  }
  return std::nullopt;
}

std::optional<DiscoveredTopic> TopicDiscovery::wait_for_writer(const std::string& name,
                                                               std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  std::optional<DiscoveredTopic> found;
  changed_.wait_for(lock, timeout, [&] {
    for (auto& t : summarize()) {
      if (t.name == name && t.writers > 0) {
        found = std::move(t);
        return true;
      }
    }
    return false;
  });
  return found;
}

std::size_t TopicDiscovery::participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return participants_.size();
}

fdds::DomainParticipant* create_participant_with_discovery(int domain, const fdds::DomainParticipantQos& qos,
                                                           TopicDiscovery& discovery) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantFactoryQos factory_qos;
  factory->get_qos(factory_qos);
  const bool autoenable = factory_qos.entity_factory().autoenable_created_entities;
  factory_qos.entity_factory().autoenable_created_entities = false;
  factory->set_qos(factory_qos);
  // Discovery callbacks are not status-masked; StatusMask::none() keeps data callbacks away.
  fdds::DomainParticipantQos chosen = qos;
  assign_participant_id(chosen, domain);  // never a dead process's shared-memory port
  fdds::DomainParticipant* participant = factory->create_participant(
      static_cast<fdds::DomainId_t>(domain), chosen, &discovery, fdds::StatusMask::none());
  factory_qos.entity_factory().autoenable_created_entities = autoenable;
  factory->set_qos(factory_qos);
  if (participant == nullptr) return nullptr;
  if (participant->enable() != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    factory->delete_participant(participant);
    return nullptr;
  }
  return participant;
}

}  // namespace nsteer::dds
