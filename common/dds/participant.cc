#include "aero/dds/participant.h"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

namespace aero::dds {
namespace {

// Enough unicast discovery ports for every process of a run (plant, estimator, setpoint,
// recorder, up to 8 controllers, the operator CLI) to find every other one without multicast.
constexpr std::uint32_t kDiscoveryPeers = 24;
// A reader's shared-memory port holds this many messages while its receive thread is held up
// (Fast DDS's default, 512, is half a second of the recorder's seven streams at 1 kHz: a
// recorder starved of CPU for that long lost samples before any repair could reach it). The
// messages live in the writer's segment until read, so the segment holds as many.
constexpr std::uint32_t kShmPortQueue = 4096;
constexpr std::uint32_t kShmSegmentBytes = 4u << 20;

fdds::DomainParticipantQos loopback_qos(const std::string& name) {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  fdds::DomainParticipantQos qos;
  qos.name(name);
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

}  // namespace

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

Participant::Participant(const std::string& name, int domain_id) : name_(name) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant(domain_id, loopback_qos(name));
  if (participant_ == nullptr) {
    throw DdsError("cannot create the DDS participant '" + name + "' on domain " +
                   std::to_string(domain_id) +
                   " (is the shared-memory directory /dev/shm writable and are UDP ports "
                   "7400+ on 127.0.0.1 free?)");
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
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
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
