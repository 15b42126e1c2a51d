#include <nsteer/msgs/types.hpp>

#include <nsteer/msgs/idl_texts.hpp>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>

#include "actuationPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "estimationPubSubTypes.h"
#include "imagingPubSubTypes.h"
#include "sensingPubSubTypes.h"
#include "simPubSubTypes.h"
#include "systemPubSubTypes.h"

namespace nsteer::msgs {

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <class T, class PubSub>
class PubSubCodec final : public runtime::Codec {
 public:
  PubSubCodec() : name_(PubSub().getName()) {}
  const std::string& type_name() const override { return name_; }

  bool serialize(const void* message, std::vector<std::uint8_t>& bytes) const override {
    PubSub support;
    void* data = const_cast<void*>(message);  // the generated API takes void*; it does not write
    const std::uint32_t size = support.getSerializedSizeProvider(data)();
    SerializedPayload_t payload(size);
    try {
      if (!support.serialize(data, &payload)) return false;
    } catch (...) {
      return false;
    }
    bytes.assign(payload.data, payload.data + payload.length);
    return true;
  }

  std::shared_ptr<void> deserialize(const std::vector<std::uint8_t>& bytes) const override {
    PubSub support;
    SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    std::copy(bytes.begin(), bytes.end(), payload.data);
    payload.length = static_cast<std::uint32_t>(bytes.size());
    auto out = std::make_shared<T>();
    try {
      if (!support.deserialize(&payload, out.get())) return nullptr;
    } catch (...) {
      return nullptr;
    }
    return out;
  }

 private:
  std::string name_;
};

template <class T, class PubSub>
TypeInfo entry(const char* module) {
  static const PubSubCodec<T, PubSub> codec;
  return TypeInfo{std::type_index(typeid(T)), codec.type_name(), module,
                  [] { return new PubSub(); }, [] { return std::make_shared<T>(); }, &codec};
}

class Codecs final : public runtime::CodecRegistry {
 public:
  const runtime::Codec* find(std::type_index type) const override {
    const TypeInfo* t = find_type(type);
    return t == nullptr ? nullptr : t->codec;
  }
};

}  // namespace

const std::vector<TypeInfo>& all_types() {
  static const std::vector<TypeInfo> types = {
      entry<imaging::UsImage, imaging::UsImagePubSubType>("imaging"),
      entry<imaging::Target, imaging::TargetPubSubType>("imaging"),
      entry<sensing::TipPose, sensing::TipPosePubSubType>("sensing"),
      entry<sensing::Wrench, sensing::WrenchPubSubType>("sensing"),
      entry<actuation::RobotState, actuation::RobotStatePubSubType>("actuation"),
      entry<actuation::NidState, actuation::NidStatePubSubType>("actuation"),
      entry<estimation::NeedleEstimate, estimation::NeedleEstimatePubSubType>("estimation"),
      entry<control::RobotTwist, control::RobotTwistPubSubType>("control"),
      entry<control::NidCommand, control::NidCommandPubSubType>("control"),
      entry<control::ControllerStatus, control::ControllerStatusPubSubType>("control"),
      entry<system::Command, system::CommandPubSubType>("system"),
      entry<system::Heartbeat, system::HeartbeatPubSubType>("system"),
      entry<system::Event, system::EventPubSubType>("system"),
      entry<sim::SimTruth, sim::SimTruthPubSubType>("sim"),
  };
  return types;
}

const TypeInfo* find_type(std::type_index type) {
  for (const auto& t : all_types()) {
    if (t.cpp_type == type) return &t;
  }
  return nullptr;
}

const TypeInfo* find_type(std::string_view dds_name) {
  for (const auto& t : all_types()) {
    if (t.name == dds_name) return &t;
  }
  return nullptr;
}

const runtime::CodecRegistry& codecs() {
  static const Codecs registry;
  return registry;
}

std::string resolved_idl(const std::string& module) {
  const auto& texts = idl_texts();
  std::vector<std::string> done;
  std::function<std::string(const std::string&)> resolve = [&](const std::string& m) -> std::string {
    for (const auto& d : done) {
      if (d == m) return {};
    }
    for (const auto& t : texts) {
      if (t.module != m) continue;
      done.push_back(m);
      std::string out;
      std::size_t pos = 0;
      while (pos < t.text.size()) {
        std::size_t end = t.text.find('\n', pos);
        if (end == std::string::npos) end = t.text.size();
        const std::string line = t.text.substr(pos, end - pos);
        const std::string inc = "#include \"";
        if (line.rfind(inc, 0) == 0) {
          const std::size_t close = line.find(".idl\"", inc.size());
          out += resolve(line.substr(inc.size(), close - inc.size()));
        } else {
          out += line + "\n";
        }
        pos = end + 1;
      }
      return out;
    }
    return {};
  };
  return resolve(module);
}

}  // namespace nsteer::msgs
