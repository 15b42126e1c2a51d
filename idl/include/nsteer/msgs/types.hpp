// Every nsteer message type with its wire type support: the one place that maps a generated
// C++ type to its Fast DDS TopicDataType, its CDR codec and the IDL module it comes from.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <typeindex>
#include <vector>

#include <nsteer/runtime/codec.hpp>

#include "actuation.h"
#include "common.h"
#include "control.h"
#include "estimation.h"
#include "imaging.h"
#include "sensing.h"
#include "sim.h"
#include "system.h"

namespace eprosima::fastdds::dds {
class TopicDataType;
}

namespace nsteer::msgs {

struct TypeInfo {
  std::type_index cpp_type;
  std::string name;        // DDS type name, e.g. "nsteer::imaging::UsImage"
  std::string idl_module;  // e.g. "imaging"
  std::function<eprosima::fastdds::dds::TopicDataType*()> make_type_support;  // new'd, caller owns
  std::function<std::shared_ptr<void>()> make_sample;                          // default-constructed
  const runtime::Codec* codec;
};

const std::vector<TypeInfo>& all_types();
const TypeInfo* find_type(std::type_index type);
const TypeInfo* find_type(std::string_view dds_name);

// CDR codecs over the generated type supports, for SimExecutor round trips.
const runtime::CodecRegistry& codecs();

}  // namespace nsteer::msgs
