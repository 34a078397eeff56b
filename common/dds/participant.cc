#include "aero/dds/participant.h"

#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fstream>
#include <sstream>

#include "aero/dds/data_sharing.h"
#include "aero/dds/shm_ports.h"

namespace aero::dds {
namespace {

std::optional<secure::SecurityFiles>& security_files() {
  static std::optional<secure::SecurityFiles> files;
  return files;
}

loop::WriterId id_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  loop::WriterId id{};
  std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, id.begin());
  std::copy(guid.entityId.value, guid.entityId.value + 4, id.begin() + 12);
  return id;
}

// Enough unicast discovery ports for every process of a run (plant, estimator, setpoint,
// recorder, up to 8 controllers, the operator CLI) to find every other one without multicast.
constexpr std::uint32_t kDiscoveryPeers = 24;
// A reader's shared-memory port holds this many messages while its receive thread is held up
// (Fast DDS's default, 512, is half a second of the recorder's seven streams at 1 kHz: a
// recorder starved of CPU for that long lost samples before any repair could reach it). The
// messages live in the writer's segment until read, so the segment holds as many.
constexpr std::uint32_t kShmPortQueue = 4096;
constexpr std::uint32_t kShmSegmentBytes = 4u << 20;

fdds::DomainParticipantQos loopback_qos() {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  fdds::DomainParticipantQos qos;
  qos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  udp->maxInitialPeersRange = kDiscoveryPeers;
  qos.transport().user_transports.push_back(udp);
  auto shm = std::make_shared<SharedMemTransportDescriptor>();
  shm->maxInitialPeersRange = kDiscoveryPeers;
  shm->port_queue_capacity(kShmPortQueue);
  shm->segment_size(kShmSegmentBytes);
  qos.transport().user_transports.push_back(shm);
  eprosima::fastrtps::rtps::Locator_t peer;
  peer.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  qos.wire_protocol().builtin.initialPeersList.push_back(peer);
  // No multicast announcements: they could leave the host on a misconfigured machine.
  qos.wire_protocol().builtin.avoid_builtin_multicast = true;
  qos.wire_protocol().builtin.discovery_config.leaseDuration = {3, 0};
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = {0, 500000000};
  return qos;
}

// The participant profile every deployment file names (deploy/dds/*.xml).
constexpr const char* kXmlProfile = "aero";

std::string profile_path() {
  const char* env = std::getenv("AERO_DDS_PROFILE");
  const std::string path = env == nullptr ? "" : env;
  return path == "loopback" ? "" : path;
}

}  // namespace

std::string profile_label() {
  const std::string path = profile_path();
  return path.empty() ? "loopback" : path;
}

namespace {

// Loaded once per process: Fast DDS keeps the profiles of a file it has loaded.
const fdds::DomainParticipantQos& profile_qos() {
  static const fdds::DomainParticipantQos qos = [] {
    const std::string path = profile_path();
    if (path.empty()) return loopback_qos();
    using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    if (!std::ifstream(path)) {
      throw DdsError("AERO_DDS_PROFILE " + path + ": cannot read the file");
    }
    if (factory->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("AERO_DDS_PROFILE " + path +
                     ": Fast DDS refused the XML (its reason is in the log above)");
    }
    fdds::DomainParticipantQos q;
    if (factory->get_participant_qos_from_profile(kXmlProfile, q) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("AERO_DDS_PROFILE " + path + ": no <participant profile_name=\"" +
                     kXmlProfile + "\">");
    }
    return q;
  }();
  return qos;
}

bool uses_shared_memory(const fdds::DomainParticipantQos& qos) {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<SharedMemTransportDescriptor>(t)) return true;
  }
  return false;
}

// An id no killed process left its shared-memory ports on (dds/shm_ports.h says why); Fast
// DDS's own choice when every one we would try is taken.
void choose_participant_id(fdds::DomainParticipantQos& qos, int domain_id) {
  if (!uses_shared_memory(qos) || qos.wire_protocol().participant_id >= 0) return;
  ShmPortScan scan;
  const auto id = first_free_participant_id(static_cast<std::uint32_t>(domain_id), kDiscoveryPeers,
                                            qos.wire_protocol().port,
                                            [&](std::uint32_t port) { return scan.taken(port); });
  if (!id) {
    spdlog::warn(
        "every participant id 0-{} of domain {} has its shared-memory ports in use; "
        "Fast DDS chooses one (a process restarted after a kill may not hear others)",
        kDiscoveryPeers - 1, domain_id);
    return;
  }
  qos.wire_protocol().participant_id = static_cast<std::int32_t>(*id);
  spdlog::debug("participant id {} on domain {} (its shared-memory ports are free)", *id,
                domain_id);
}

// The profile's transports without shared memory (Fast DDS's built-in ones are UDPv4 and
// shared memory: UDPv4 alone stays).
void udp_only(fdds::DomainParticipantQos& qos) {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  auto& transports = qos.transport().user_transports;
  transports.erase(
      std::remove_if(transports.begin(), transports.end(),
                     [](const auto& t) {
                       return std::dynamic_pointer_cast<SharedMemTransportDescriptor>(t) != nullptr;
                     }),
      transports.end());
  if (qos.transport().use_builtin_transports) {
    qos.transport().use_builtin_transports = false;
    transports.push_back(std::make_shared<UDPv4TransportDescriptor>());
  }
}

fdds::DomainParticipantQos participant_qos(const std::string& name, Transport transport,
                                           int domain_id) {
  fdds::DomainParticipantQos qos = profile_qos();
  qos.name(name);
  if (transport == Transport::kUdpOnly) udp_only(qos);
  choose_participant_id(qos, domain_id);
  if (const auto& files = security()) {
    for (const auto& [key, value] : secure::dds_properties(*files)) {
      qos.properties().properties().emplace_back(key, value);
    }
  }
  return qos;
}

}  // namespace

void use_security(const secure::SecurityFiles& files) {
  secure::check(files, std::time(nullptr));
  security_files() = files;
}

const std::optional<secure::SecurityFiles>& security() { return security_files(); }

loop::WriterId writer_id(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  loop::WriterId id{};
  const eprosima::fastrtps::rtps::octet* v = handle.value;
  std::copy(v, v + 16, id.begin());
  return id;
}

namespace {
secure::HandshakeWatch::Prefix prefix_of(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
  secure::HandshakeWatch::Prefix prefix{};
  std::copy(p.value, p.value + 12, prefix.begin());
  return prefix;
}
}  // namespace

void Participant::Directory::on_participant_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  const Prefix prefix = prefix_of(info.info.m_guid.guidPrefix);
  const std::string name = info.info.m_participantName.to_string();
  std::lock_guard<std::mutex> lock(mutex_);
  spdlog::debug("discovery: participant '{}' status {}", name, static_cast<int>(info.status));
  if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
    participants_.erase(prefix);
    if (handshakes_) handshakes_->removed(prefix);
  } else {
    participants_[prefix] = name;
    if (handshakes_) handshakes_->discovered(prefix, name, std::chrono::steady_clock::now());
  }
}

void Participant::Directory::watch_handshakes(double stuck_after_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  handshakes_.emplace(stuck_after_s);
  // Fault injection for the tests (tools/lib/launch.sh, AERO_FAULT_HANDSHAKE): every handshake
  // looks stuck to this process, so it starts again however its handshakes went.
  const char* fault = std::getenv("AERO_FAULT_NO_VERDICTS");
  disregard_verdicts_ = fault != nullptr && std::string(fault) == "1";
}

void Participant::Directory::set_own(const eprosima::fastrtps::rtps::GuidPrefix_t& own) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (handshakes_) handshakes_->set_own(prefix_of(own));
}

std::optional<secure::HandshakeWatch::Stuck> Participant::Directory::stuck_handshake() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!handshakes_) return std::nullopt;
  return handshakes_->stuck(std::chrono::steady_clock::now());
}

void Participant::Directory::onParticipantAuthentication(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHENTICATION_STATUS;
  std::ostringstream guid;
  guid << info.guid;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (handshakes_ && !disregard_verdicts_)
      handshakes_->concluded(prefix_of(info.guid.guidPrefix));
  }
  if (info.status == Status::UNAUTHORIZED_PARTICIPANT) {
    spdlog::warn("DDS-Security: participant {} was not authenticated: it cannot match anything",
                 guid.str());
  } else {
    spdlog::info("DDS-Security: participant {} authenticated", guid.str());
  }
}

void Participant::Directory::on_publisher_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
  const loop::WriterId id = id_of(info.info.guid());
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::REMOVED_WRITER) {
    const auto it = writers_.find(id);
    if (it != writers_.end()) it->second.present = false;
    return;
  }
  // Discovered, or its QoS changed: a writer's partitions can change while it lives.
  RemoteWriter w;
  w.topic = info.info.topicName().to_string();
  w.type = info.info.typeName().to_string();
  w.partitions = info.info.m_qos.m_partition.getNames();
  writers_[id] = std::move(w);
}

std::optional<RemoteWriter> Participant::Directory::find(const loop::WriterId& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = writers_.find(id);
  if (it == writers_.end()) return std::nullopt;
  return named(id, it->second);
}

std::vector<RemoteWriter> Participant::Directory::all() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<RemoteWriter> out;
  for (const auto& [id, w] : writers_) out.push_back(named(id, w));
  return out;
}

// Its participant's name as known now: looked up when asked, not when the writer was
// discovered, so the order in which discovery's threads call us does not matter.
RemoteWriter Participant::Directory::named(const loop::WriterId& id, RemoteWriter w) const {
  Prefix prefix{};
  std::copy(id.begin(), id.begin() + 12, prefix.begin());
  const auto it = participants_.find(prefix);
  if (it != participants_.end()) w.participant = it->second;
  return w;
}

void check_profile() { profile_qos(); }

double handshake_timeout_s_from_env() {
  const char* env = std::getenv("AERO_SECURE_HANDSHAKE_S");
  if (env == nullptr || *env == '\0') return 5.0;
  char* end = nullptr;
  const double s = std::strtod(env, &end);
  if (*end != '\0' || !std::isfinite(s) || s <= 0) {
    throw DdsError(std::string("AERO_SECURE_HANDSHAKE_S must be a number of seconds > 0, got '") +
                   env + "'");
  }
  return s;
}

int domain_id_from_env() {
  const char* env = std::getenv("AERO_DOMAIN_ID");
  if (env == nullptr || *env == '\0') return 0;
  char* end = nullptr;
  const long id = std::strtol(env, &end, 10);
  if (*end != '\0' || id < 0 || id > 232) {
    throw DdsError(std::string("AERO_DOMAIN_ID must be an integer in [0, 232], got '") + env + "'");
  }
  return static_cast<int>(id);
}

// A data-sharing segment lives in /dev/shm as long as its writer or reader; one killed with -9
// leaves it there for good (Fast DDS removes its own on a clean exit only). Every process
// sweeps those of the dead as it starts, so kills and restarts do not fill /dev/shm; a
// restarted process's endpoints have new GUIDs, so new segments, whatever was left.
// and as it ends (by then a peer killed long ago is unmapped everywhere: a live reader or
// writer lets go of a dead one's segment once its lease has ended, 3 s).
void sweep_dead_data_sharing_segments() {
  if (delivery_from_env() == Delivery::kTransport) return;
  const int removed = remove_dead_data_sharing_segments("/dev/shm", "/proc", 2.0);
  if (removed > 0) {
    spdlog::info("removed {} data-sharing segments of processes that are gone", removed);
  }
}

Participant::Participant(const std::string& name, Transport transport, int domain_id)
    : name_(name), transport_(transport) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // aero_ctl (UDP only, called again and again) reads no loop stream: it leaves the sweep to
  // the processes that do.
  if (transport == Transport::kSharedMemory) sweep_dead_data_sharing_segments();
  if (security()) directory_.watch_handshakes(handshake_timeout_s_from_env());
  // The directory listens from the start: a writer is in it before it can match (Fast DDS
  // adds a discovered writer's data, and calls us, before pairing it with our readers).
  participant_ = factory->create_participant(domain_id, participant_qos(name, transport, domain_id),
                                             &directory_, fdds::StatusMask::none());
  if (participant_ == nullptr) {
    if (const auto& files = security()) {
      throw DdsError("DDS-Security refused the participant '" + name + "' as identity '" +
                     files->identity + "' (files " + files->certificate + ", " +
                     files->permissions + ", " + files->governance +
                     "; Fast DDS's reason is in the log above)");
    }
    throw DdsError("cannot create the DDS participant '" + name + "' on domain " +
                   std::to_string(domain_id) +
                   " (is the shared-memory directory /dev/shm writable and are UDP ports "
                   "7400+ on 127.0.0.1 free?)");
  }
  directory_.set_own(participant_->guid().guidPrefix);
  {
    std::ostringstream prefix;
    prefix << participant_->guid().guidPrefix;
    register_own_prefix(prefix.str());
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw DdsError("cannot create the publisher/subscriber of '" + name + "'");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  // The directory (a member) outlives this: discovery may call it until the participant is gone.
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  if (transport_ == Transport::kSharedMemory) sweep_dead_data_sharing_segments();
}

fdds::Publisher* Participant::publisher(const std::string& partition) {
  if (partition.empty()) return publisher_;
  auto& p = partition_publishers_[partition];
  if (p == nullptr) {
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    p = participant_->create_publisher(qos);
    if (p == nullptr) throw DdsError("cannot create a publisher in partition " + partition);
  }
  return p;
}

fdds::Subscriber* Participant::subscriber(const std::string& partition) {
  if (partition.empty()) return subscriber_;
  auto& s = partition_subscribers_[partition];
  if (s == nullptr) {
    fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    s = participant_->create_subscriber(qos);
    if (s == nullptr) throw DdsError("cannot create a subscriber in partition " + partition);
  }
  return s;
}

std::optional<RemoteWriter> Participant::remote_writer(const loop::WriterId& id) const {
  return directory_.find(id);
}

bool Participant::writer_present(const loop::WriterId& id) const {
  const auto w = directory_.find(id);
  return w && w->present;
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TypeSupport type) {
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  type.register_type(participant_);
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create topic " + name);
  topics_[name] = t;
  return t;
}

}  // namespace aero::dds
