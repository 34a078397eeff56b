#pragma once
// A topic read as its samples and their CDR bytes as they came off the wire: the live Foxglove
// server sends those bytes as they are (docs/DESIGN.md, "Foxglove, live"), and every other
// reader of the observer takes the decoded sample as before. One pass over the payload: the
// type support decodes it with the generated code and keeps a copy of the bytes beside.
//
// RawPubSub<Topic> announces the generated type's name, key kind and boundedness, so it matches the
// topic's writers exactly as Topic::PubSub does (Fast DDS 2.9 pairs types by name here: the
// generated code carries no type object).
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <string>

#include "aero/dds/topics.h"

namespace aero::dds {

template <class T>
struct RawSample {
  T sample;
  std::string cdr;  // the serialized payload, its 4-byte encapsulation header first
};

template <class Topic>
class RawPubSub : public eprosima::fastdds::dds::TopicDataType {
 public:
  using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;
  using Raw = RawSample<typename Topic::Type>;

  RawPubSub() {
    setName(real_.getName());
    m_typeSize = real_.m_typeSize;
    m_isGetKeyDefined = real_.m_isGetKeyDefined;
  }
  bool serialize(void* data, Payload* payload) override {
    return real_.serialize(&static_cast<Raw*>(data)->sample, payload);
  }
  bool deserialize(Payload* payload, void* data) override {
    auto* raw = static_cast<Raw*>(data);
    raw->cdr.assign(reinterpret_cast<const char*>(payload->data), payload->length);
    return real_.deserialize(payload, &raw->sample);
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return real_.getSerializedSizeProvider(&static_cast<Raw*>(data)->sample);
  }
  // As the real type: a bounded one is read by data sharing (dds/data_sharing.h).
  bool is_bounded() const override { return real_.is_bounded(); }
  void* createData() override { return new Raw(); }
  void deleteData(void* data) override { delete static_cast<Raw*>(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override {
    return real_.getKey(&static_cast<Raw*>(data)->sample, handle, force_md5);
  }

 private:
  typename Topic::PubSub real_;
};

// The trait of dds/topics.h for the raw form of a topic: same name, kind and depth.
template <class Topic>
struct RawTopic {
  using Type = RawSample<typename Topic::Type>;
  using PubSub = RawPubSub<Topic>;
  static constexpr const char* kName = Topic::kName;
  static constexpr TopicKind kKind = Topic::kKind;
  static constexpr int kDepth = Topic::kDepth;
};

}  // namespace aero::dds
