#pragma once
// A DDS participant with the project's loopback-only profile, and typed topic endpoints.
//
// Loopback only (docs/DESIGN.md, ARCHITECTURE.md): builtin transports off; UDPv4 restricted
// to 127.0.0.1 plus shared memory; unicast discovery to 127.0.0.1. No packet leaves the host.
// The domain is AERO_DOMAIN_ID (default 0), so parallel test runs do not see each other.
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "aero/dds/topics.h"

namespace aero::dds {

namespace fdds = eprosima::fastdds::dds;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Domain id from AERO_DOMAIN_ID, checked to be within [0, 232].
int domain_id_from_env();

inline eprosima::fastrtps::Duration_t to_duration(double seconds) {
  if (!(seconds > 0)) return eprosima::fastrtps::Duration_t(0, 0);
  const auto ns = static_cast<std::int64_t>(seconds * 1e9);
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                        static_cast<std::uint32_t>(ns % 1000000000));
}

class Participant {
 public:
  // Throws DdsError saying why when the participant cannot be created.
  explicit Participant(const std::string& name, int domain_id = domain_id_from_env());
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // The topic of that name, registering the type on first use.
  fdds::Topic* topic(const std::string& name, fdds::TypeSupport type);

  fdds::DomainParticipant* raw() { return participant_; }
  fdds::Publisher* publisher() { return publisher_; }
  fdds::Subscriber* subscriber() { return subscriber_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
};

// A writer of one topic of dds/topics.h: its name, type and QoS come from the trait.
template <class Topic>
class Writer {
 public:
  using T = typename Topic::Type;
  explicit Writer(Participant& p, const LoopTiming& timing = {})
      : Writer(p, writer_qos<Topic>(timing)) {}
  Writer(Participant& p, const fdds::DataWriterQos& qos)
      : writer_(p.publisher()->create_datawriter(
            p.topic(Topic::kName, fdds::TypeSupport(new typename Topic::PubSub)), qos)),
        publisher_(p.publisher()) {
    if (writer_ == nullptr)
      throw DdsError(std::string("cannot create the writer of ") + Topic::kName);
  }
  ~Writer() { publisher_->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool write(const T& sample) { return writer_->write(const_cast<T*>(&sample)); }
  std::uint32_t matched_readers() const {
    fdds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return static_cast<std::uint32_t>(s.current_count);
  }
  // Waits (at most timeout_s) until every matched reader has acknowledged every sample.
  bool wait_acknowledged(double timeout_s) {
    return writer_->wait_for_acknowledgments(to_duration(timeout_s)) == ReturnCode_t::RETCODE_OK;
  }
  fdds::DataWriter* raw() { return writer_; }

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  fdds::DataWriter* writer_;
  fdds::Publisher* publisher_;
};

// A reader of one topic of dds/topics.h: its name, type and QoS come from the trait.
template <class Topic>
class Reader {
 public:
  using T = typename Topic::Type;
  explicit Reader(Participant& p, const LoopTiming& timing = {},
                  ReaderRole role = ReaderRole::kLoop)
      : Reader(p, reader_qos<Topic>(timing, role)) {}
  Reader(Participant& p, const fdds::DataReaderQos& qos)
      : reader_(p.subscriber()->create_datareader(
            p.topic(Topic::kName, fdds::TypeSupport(new typename Topic::PubSub)), qos)),
        subscriber_(p.subscriber()) {
    if (reader_ == nullptr)
      throw DdsError(std::string("cannot create the reader of ") + Topic::kName);
    reader_->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  }
  ~Reader() {
    reader_->delete_contained_entities();
    subscriber_->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Calls f(sample, info) for every valid sample waiting; returns how many.
  template <class F>
  int take_all(F&& f) {
    int n = 0;
    fdds::SampleInfo info;
    while (reader_->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        f(sample_, info);
        ++n;
      }
    }
    return n;
  }
  std::uint32_t matched_writers() const {
    fdds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return static_cast<std::uint32_t>(s.current_count);
  }
  fdds::Condition& condition() { return reader_->get_statuscondition(); }
  fdds::DataReader* raw() { return reader_; }

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  fdds::DataReader* reader_;
  fdds::Subscriber* subscriber_;
  T sample_;  // reused: taking a sample allocates nothing per call
};

}  // namespace aero::dds
