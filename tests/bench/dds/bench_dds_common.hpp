// Shared by bench_dds and bench_dds_echo: topics, messages and the bare Fast DDS endpoints.
//
// Two paths carry the same message types with the same XML QoS profiles (deploy/qos/nsteer.xml,
// class "command" for the twist, "image" for the image):
//  - nsteer: a DdsExecutor context (Context::writer / subscribe; the callback runs on the
//    executor thread, after the DDS listener handed the sample over),
//  - bare:   plain Fast DDS DataWriter / DataReader, the echo written from the listener.
// The echo copies each ping to the pong topic unchanged; the id travels in `stamp`.
#pragma once

#include <cstdint>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "control.h"
#include "controlPubSubTypes.h"
#include "imaging.h"
#include "imagingPubSubTypes.h"

namespace nsteer::bench {

namespace fdds = eprosima::fastdds::dds;

constexpr std::size_t kImageBytes = 64 * 1024;  // a 256 x 256 MONO8 frame

inline std::string ping_topic(const std::string& path, const std::string& msg) {
  return "bench/" + path + "/" + msg + "_ping";
}
inline std::string pong_topic(const std::string& path, const std::string& msg) {
  return "bench/" + path + "/" + msg + "_pong";
}

inline control::RobotTwist make_twist(std::int64_t id) {
  control::RobotTwist t;
  t.stamp(id);
  t.v_0_nid().x(0.001);
  t.w_0_nid().z(0.5);
  t.valid_for_ns(60'000'000);
  return t;
}

inline imaging::UsImage make_image(std::int64_t id) {
  imaging::UsImage m;
  m.stamp(id);
  m.width(256);
  m.height(256);
  m.pixel_spacing_u(1e-4);
  m.pixel_spacing_v(1e-4);
  m.encoding(imaging::ENCODING_MONO8);
  m.data().assign(kImageBytes, 0);
  for (std::size_t i = 0; i < kImageBytes; ++i) m.data()[i] = static_cast<std::uint8_t>(i * 7 + 3);
  return m;
}

// One participant for the bare path (profile from the XML file, as the DdsExecutor does).
class BareParticipant {
 public:
  BareParticipant(int domain, const std::string& qos_file, const std::string& profile) {
    auto* f = fdds::DomainParticipantFactory::get_instance();
    if (f->load_XML_profiles_file(qos_file) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw std::runtime_error(qos_file + ": cannot load");
    fdds::DomainParticipantQos q;
    if (f->get_participant_qos_from_profile(profile, q) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw std::runtime_error(qos_file + ": no participant profile " + profile);
    q.name("bench_dds bare");
    participant_ = f->create_participant(static_cast<fdds::DomainId_t>(domain), q);
    if (participant_ == nullptr) throw std::runtime_error("cannot create the bare participant");
    fdds::TypeSupport(new control::RobotTwistPubSubType()).register_type(participant_);
    fdds::TypeSupport(new imaging::UsImagePubSubType()).register_type(participant_);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~BareParticipant() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  BareParticipant(const BareParticipant&) = delete;
  BareParticipant& operator=(const BareParticipant&) = delete;

  fdds::Topic* topic(const std::string& name, const std::string& type) {
    if (auto* t = participant_->find_topic(name, {0, 0})) return t;
    return participant_->create_topic(name, type, fdds::TOPIC_QOS_DEFAULT);
  }
  fdds::DataWriter* writer(const std::string& name, const std::string& type, const std::string& qos_class) {
    auto* w = publisher_->create_datawriter_with_profile(topic(name, type), qos_class);
    if (w == nullptr) throw std::runtime_error("bare writer " + name);
    return w;
  }
  fdds::DataReader* reader(const std::string& name, const std::string& type, const std::string& qos_class,
                           fdds::DataReaderListener* listener) {
    auto* r = subscriber_->create_datareader_with_profile(topic(name, type), qos_class, listener);
    if (r == nullptr) throw std::runtime_error("bare reader " + name);
    return r;
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

inline const char* twist_type() { return "nsteer::control::RobotTwist"; }
inline const char* image_type() { return "nsteer::imaging::UsImage"; }

}  // namespace nsteer::bench
