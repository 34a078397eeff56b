#pragma once
// A DDS participant with the project's loopback-only profile, and typed topic endpoints.
//
// Loopback only (docs/DESIGN.md, ARCHITECTURE.md): builtin transports off; UDPv4 restricted
// to 127.0.0.1 plus shared memory; unicast discovery to 127.0.0.1. No packet leaves the host.
// The domain is AERO_DOMAIN_ID (default 0), so parallel test runs do not see each other.
//
// Off one host (deploy/dds/, README "Deploying"): AERO_DDS_PROFILE names a Fast DDS XML file
// whose participant profile "aero" replaces the loopback one (transports, peers, discovery);
// the name, the security properties and the directory below are added to it as to the other.
//
// DDS-Security: once use_security() has been called (a process's --secure DIR), every
// participant of the process authenticates with its role's certificate and is held to its
// permissions (docs/DESIGN.md, "DDS-Security"). Every participant also keeps a directory of
// the remote writers it discovered (topic, partitions, still there?): the plant binds a command
// to its writer's partition (loop/command_authority.h), a reader of a one-writer stream takes
// one writer at a time (dds/one_writer.h).
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "aero/dds/topics.h"
#include "aero/loop/sole_writer.h"
#include "aero/secure/handshake_watch.h"
#include "aero/secure/security_files.h"

namespace aero::dds {

namespace fdds = eprosima::fastdds::dds;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Domain id from AERO_DOMAIN_ID, checked to be within [0, 232].
int domain_id_from_env();

// DDS-Security: how long a handshake may go without a verdict before it counts as stuck,
// AERO_SECURE_HANDSHAKE_S (default 5 s; secure/handshake_watch.h). Throws DdsError on a value
// that is not a number of seconds > 0.
double handshake_timeout_s_from_env();

// The participant profile named by AERO_DDS_PROFILE ("" or "loopback": the built-in
// loopback-only one), loaded once; throws DdsError naming the file and what is wrong with it.
void check_profile();
// What a process says of the profile it uses: "loopback" or the file AERO_DDS_PROFILE names.
std::string profile_label();

inline eprosima::fastrtps::Duration_t to_duration(double seconds) {
  if (!(seconds > 0)) return eprosima::fastrtps::Duration_t(0, 0);
  const auto ns = static_cast<std::int64_t>(seconds * 1e9);
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                        static_cast<std::uint32_t>(ns % 1000000000));
}

// Every participant this process creates from now on authenticates as `files.identity` with
// DDS-Security's built-in plugins. Checks the files first (secure::check) and throws
// secure::SecurityError naming the file and field that would be refused.
void use_security(const secure::SecurityFiles& files);
// The files in use, or none (the plain, unsecured profile).
const std::optional<secure::SecurityFiles>& security();

// The participant names of the processes whose streams have one writer (dds/one_writer.h).
inline constexpr const char* kPlantParticipant = "aero_plant";
inline constexpr const char* kEstimatorParticipant = "aero_estimator";

// A remote writer as discovery described it.
struct RemoteWriter {
  std::string participant;  // the name its participant gave itself ("aero_plant", ...)
  std::string topic;
  std::string type;  // the type name it announced
  std::vector<std::string> partitions;
  bool present = true;  // false once it (or its participant) has left the domain
};

loop::WriterId writer_id(const eprosima::fastrtps::rtps::InstanceHandle_t& handle);
inline loop::WriterId writer_of(const fdds::SampleInfo& info) {
  return writer_id(info.publication_handle);
}

// What a participant sends over on this host. The loop's processes use shared memory beside
// UDP. aero_ctl, called again and again by scripts, uses UDP only: every live process keeps
// the shared-memory port of each participant it ever talked to mapped, so each call held one
// of the 24 participant ids (dds/shm_ports.h) until the run ended; 18 `aero ctl status`
// calls used them all, and a controller restarted after that could get a dead one's port and
// hear nobody. The viewers (aero_topic, the live view) keep shared memory: they read the
// loop's streams, and over UDP each writer would pay a send for every sample to them.
enum class Transport { kSharedMemory, kUdpOnly };

class Participant {
 public:
  // Throws DdsError saying why when the participant cannot be created.
  explicit Participant(const std::string& name, Transport transport = Transport::kSharedMemory,
                       int domain_id = domain_id_from_env());
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // The topic of that name, registering the type on first use.
  fdds::Topic* topic(const std::string& name, fdds::TypeSupport type);

  fdds::DomainParticipant* raw() { return participant_; }
  fdds::Publisher* publisher() { return publisher_; }
  fdds::Subscriber* subscriber() { return subscriber_; }
  // A publisher / subscriber in one DDS partition ("" : the default ones), made on first use.
  fdds::Publisher* publisher(const std::string& partition);
  fdds::Subscriber* subscriber(const std::string& partition);
  const std::string& name() const { return name_; }
  int domain_id() const { return participant_->get_domain_id(); }

  // What discovery said of a remote writer; none when it never was discovered.
  std::optional<RemoteWriter> remote_writer(const loop::WriterId& id) const;
  bool writer_present(const loop::WriterId& id) const;
  // Every remote writer discovery has told of so far, present or gone (`aero topic list`).
  std::vector<RemoteWriter> remote_writers() const { return directory_.all(); }
  // DDS-Security: a peer discovered whose handshake has had no verdict for longer than
  // AERO_SECURE_HANDSHAKE_S (default 5 s; secure/handshake_watch.h). None when not secured.
  std::optional<secure::HandshakeWatch::Stuck> stuck_handshake() const {
    return directory_.stuck_handshake();
  }

 private:
  // Discovery's callbacks come on Fast DDS's threads: the directory has its own lock.
  class Directory : public fdds::DomainParticipantListener {
   public:
    void on_participant_discovery(
        fdds::DomainParticipant*,
        eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
    void on_publisher_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
    // DDS-Security's verdict on a remote participant: a refusal is said (a peer that never
    // matches would otherwise show only as a link missing at the start).
    void onParticipantAuthentication(
        fdds::DomainParticipant*,
        eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;
    std::optional<RemoteWriter> find(const loop::WriterId& id) const;
    std::vector<RemoteWriter> all() const;
    // Before the participant exists (its discovery calls us from then on).
    void watch_handshakes(double stuck_after_s);
    void set_own(const eprosima::fastrtps::rtps::GuidPrefix_t& own);
    std::optional<secure::HandshakeWatch::Stuck> stuck_handshake() const;

   private:
    using Prefix = secure::HandshakeWatch::Prefix;  // a participant's GUID prefix
    RemoteWriter named(const loop::WriterId& id, RemoteWriter w) const;  // holds mutex_
    mutable std::mutex mutex_;
    std::map<Prefix, std::string> participants_;  // by GUID prefix: the name it announced
    std::map<loop::WriterId, RemoteWriter> writers_;
    std::optional<secure::HandshakeWatch> handshakes_;  // secured only
    bool disregard_verdicts_ = false;                   // fault injection
  };

  std::string name_;
  Transport transport_;
  Directory directory_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Publisher*> partition_publishers_;
  std::map<std::string, fdds::Subscriber*> partition_subscribers_;
  std::map<std::string, fdds::Topic*> topics_;
};

// A writer of one topic of dds/topics.h: its name, type and QoS come from the trait.
template <class Topic>
class Writer {
 public:
  using T = typename Topic::Type;
  explicit Writer(Participant& p, const LoopTiming& timing = {})
      : Writer(p, writer_qos<Topic>(timing)) {}
  // In DDS partition `partition` ("": the default one).
  Writer(Participant& p, const LoopTiming& timing, const std::string& partition)
      : Writer(p, writer_qos<Topic>(timing), partition) {}
  Writer(Participant& p, const fdds::DataWriterQos& qos, const std::string& partition = "")
      : writer_(p.publisher(partition)->create_datawriter(
            p.topic(Topic::kName, fdds::TypeSupport(new typename Topic::PubSub)), qos)),
        publisher_(p.publisher(partition)) {
    if (writer_ == nullptr) {
      throw DdsError(std::string("cannot create the writer of ") + Topic::kName +
                     (partition.empty() ? "" : " in partition " + partition) +
                     (security()
                          ? " (not allowed by the permissions of '" + security()->identity + "'?)"
                          : ""));
    }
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
  // Readers matched since the writer was made, those gone included: it grows with each new one.
  std::uint32_t matches_ever() const {
    fdds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return static_cast<std::uint32_t>(s.total_count);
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
                  ReaderRole role = ReaderRole::kLoop, const std::string& partition = "")
      : Reader(p, reader_qos<Topic>(timing, role), partition) {}
  Reader(Participant& p, const fdds::DataReaderQos& qos, const std::string& partition = "")
      : reader_(p.subscriber(partition)->create_datareader(
            p.topic(Topic::kName, fdds::TypeSupport(new typename Topic::PubSub)), qos)),
        subscriber_(p.subscriber(partition)) {
    if (reader_ == nullptr) {
      throw DdsError(std::string("cannot create the reader of ") + Topic::kName +
                     (partition.empty() ? "" : " in partition " + partition) +
                     (security()
                          ? " (not allowed by the permissions of '" + security()->identity + "'?)"
                          : ""));
    }
    reader_->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  }
  ~Reader() {
    stop_listening();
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

  // Calls f() on Fast DDS's receive thread as data arrives, so a sample is answered where it
  // lands: one wake-up a hop, not two (the receive thread's, then the waitset's thread's).
  // f takes the samples itself and holds whatever lock its state needs; calls never overlap.
  void on_data(std::function<void()> f) {
    {
      std::lock_guard<std::mutex> lock(listener_.mutex);
      listener_.f = std::move(f);
    }
    reader_->set_listener(&listener_, fdds::StatusMask::data_available());
  }
  // After this returns, f is not running and never runs again.
  void stop_listening() {
    std::lock_guard<std::mutex> lock(listener_.mutex);
    listener_.f = nullptr;
  }

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  struct Listener : fdds::DataReaderListener {
    std::mutex mutex;
    std::function<void()> f;
    void on_data_available(fdds::DataReader*) override {
      std::lock_guard<std::mutex> lock(mutex);
      if (f) f();
    }
  };
  Listener listener_;  // outlives reader_: declared first, destroyed last
  fdds::DataReader* reader_;
  fdds::Subscriber* subscriber_;
  T sample_;  // reused: taking a sample allocates nothing per call
};

}  // namespace aero::dds
