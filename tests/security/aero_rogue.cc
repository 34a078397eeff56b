// aero_rogue: a DDS participant that is not ours, for the security tests (tests/security/).
// Built from idl/aero.idl's types and Fast DDS alone: none of the project's participant code,
// QoS or checks, so it does what a third party on the domain could do. With a certificate (any
// files it is given, forged ones included) or without one, it can listen, command, select or
// say the run finished (--help), and prints one JSON object at the end: what it could create,
// how many peers each endpoint matched (the most at any time), what it read and wrote, the
// answers it got.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "aero/cli/args.h"
#include "aero/msg/aeroPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;
namespace cli = aero::cli;

namespace {

// SIGINT/SIGTERM end the attack: the report is printed all the same.
std::atomic<bool> stop{false};
void on_signal(int) { stop = true; }

struct Options {
  std::string lab, as;  // --lab DIR --as NAME: the files of that identity
  std::string identity_ca, cert, key, permissions_ca, governance, permissions, crl;
  double seconds = 600.0;  // or until SIGINT/SIGTERM
  bool listen = false, finished = false, has_select = false;
  std::string command_id, partition, select;
  bool fixed_k = false;
  unsigned long long k = 0;
  double volts = 24.0;
  bool no_shm = false;              // UDP only
  std::uint32_t announce_ms = 500;  // participant announcements, as ours
  int expect_matches = 0;           // 0: it never rejoins
  double rejoin_after_s = 4.0;
};

Options parse(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_rogue",
      "A DDS participant that is not ours, for the security tests: with a certificate (any files "
      "it is given, forged ones included) or without one. It stops after --seconds S or on "
      "SIGINT/SIGTERM, and prints one JSON object.",
      {
          {"--listen", "", "", "read every topic and count what it gets"},
          {"--command", "ID", "",
           "publish commands claiming controller ID, answering every period it sees (sensors or "
           "state), or every 2 ms from k = 0 when it sees none"},
          {"--partition", "P", "", "the commands' DDS partition (default aero.controller.ID)"},
          {"--k", "K", "", "a fixed period instead (--k 4611686018427387904 = 2^62)"},
          {"--volts", "V", "24", "the pitch voltage (the yaw gets -V)"},
          {"--select", "ORDER", "",
           "publish one select (comma-separated; \"\": an empty order) and wait for the plant's "
           "answer to it"},
          {"--finished", "", "", "publish a status saying the run finished"},
          {"--lab", "DIR", "", "the files of identity --as NAME in DIR (tools/aero secure)"},
          {"--as", "NAME", "", "the identity of --lab"},
          {"--identity-ca", "FILE", "", "or each file on its own: the identity CA"},
          {"--cert", "FILE", "", "the certificate"},
          {"--key", "FILE", "", "its private key"},
          {"--permissions-ca", "FILE", "", "the permissions CA"},
          {"--governance", "FILE", "", "the signed governance"},
          {"--permissions", "FILE", "", "the signed permissions"},
          {"--crl", "FILE", "", "a revocation list (none unless given)"},
          {"--no-shm", "", "", "UDP only"},
          {"--announce-ms", "MS", "500", "participant announcements, as ours"},
          {"--expect-matches", "N", "0",
           "the readers its command writer should reach (the plant and the recorder: 2); one that "
           "has not reached them --rejoin-after S after joining leaves and joins again as a new "
           "participant, at most 4 times (Fast DDS 2.9.1 sometimes leaves a handshake stuck for "
           "good: docs/DESIGN.md, \"Started a moment apart\"); the report says how often "
           "(\"rejoined\"). 0: it never rejoins"},
          {"--rejoin-after", "S", "4", "see --expect-matches"},
          {"--seconds", "S", "600", "stop after S s"},
      });
  Options o;
  // The options that are a name or a file, as given.
  const std::pair<const char*, std::string Options::*> kText[] = {
      {"--lab", &Options::lab},
      {"--as", &Options::as},
      {"--identity-ca", &Options::identity_ca},
      {"--cert", &Options::cert},
      {"--key", &Options::key},
      {"--permissions-ca", &Options::permissions_ca},
      {"--governance", &Options::governance},
      {"--permissions", &Options::permissions},
      {"--crl", &Options::crl},
      {"--command", &Options::command_id},
      {"--partition", &Options::partition},
      {"--select", &Options::select}};
  for (const auto& [name, field] : kText) o.*field = args.get(name);
  o.no_shm = args.flag("--no-shm");
  o.announce_ms = static_cast<std::uint32_t>(args.integer("--announce-ms", 1, 3600000));
  o.expect_matches = static_cast<int>(args.integer("--expect-matches", 0, 100));
  o.rejoin_after_s = args.number("--rejoin-after", 0.0, 3600.0);
  o.seconds = args.number("--seconds", 0.0, 86400.0);
  o.listen = args.flag("--listen");
  o.finished = args.flag("--finished");
  o.fixed_k = args.given("--k");
  if (o.fixed_k) o.k = static_cast<unsigned long long>(args.integer("--k", 0));
  o.volts = args.number("--volts");  // any finite voltage: an attacker is not held to the rig
  o.has_select = args.given("--select");
  if (!o.lab.empty()) {
    if (o.as.empty()) args.fail("--lab needs --as NAME");
    const std::string id = o.lab + "/identities/" + o.as + "/";
    if (o.identity_ca.empty()) o.identity_ca = o.lab + "/ca/identity_ca.pem";
    if (o.permissions_ca.empty()) o.permissions_ca = o.lab + "/ca/permissions_ca.pem";
    if (o.governance.empty()) o.governance = o.lab + "/governance.p7s";
    if (o.cert.empty()) o.cert = id + "cert.pem";
    if (o.key.empty()) o.key = id + "key.pem";
    if (o.permissions.empty()) o.permissions = id + "permissions.p7s";
  }
  if (o.partition.empty() && !o.command_id.empty()) o.partition = "aero.controller." + o.command_id;
  return o;
}

fdds::DomainParticipantQos participant_qos(const Options& o) {
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  fdds::DomainParticipantQos qos;
  qos.name("rogue");
  qos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  udp->maxInitialPeersRange = 24;
  qos.transport().user_transports.push_back(udp);
  auto shm = std::make_shared<SharedMemTransportDescriptor>();
  shm->maxInitialPeersRange = 24;
  if (!o.no_shm) qos.transport().user_transports.push_back(shm);
  eprosima::fastrtps::rtps::Locator_t peer;
  peer.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  qos.wire_protocol().builtin.initialPeersList.push_back(peer);
  qos.wire_protocol().builtin.avoid_builtin_multicast = true;
  // As the project's participants (dds/participant.cc), unless told otherwise.
  qos.wire_protocol().builtin.discovery_config.leaseDuration = {3, 0};
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(0, static_cast<std::uint32_t>(o.announce_ms * 1000000u));
  if (!o.cert.empty()) {
    auto& p = qos.properties().properties();
    const auto file = [](const std::string& f) { return "file://" + f; };
    const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
    const std::string access = "dds.sec.access.builtin.Access-Permissions.";
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back(auth + "identity_ca", file(o.identity_ca));
    p.emplace_back(auth + "identity_certificate", file(o.cert));
    p.emplace_back(auth + "private_key", file(o.key));
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back(access + "permissions_ca", file(o.permissions_ca));
    p.emplace_back(access + "governance", file(o.governance));
    p.emplace_back(access + "permissions", file(o.permissions));
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    if (!o.crl.empty()) p.emplace_back(auth + "identity_crl", file(o.crl));
  }
  return qos;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}

// The peers an endpoint matched that are not in this participant (its own reader of a topic
// it writes would count otherwise), and the most at any time.
class Matches : public fdds::DataReaderListener, public fdds::DataWriterListener {
 public:
  explicit Matches(const eprosima::fastrtps::rtps::GuidPrefix_t& own) : own_(own) {}
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    count(s.last_publication_handle, s.current_count_change);
  }
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    count(s.last_subscription_handle, s.current_count_change);
  }
  int most() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return most_;
  }
  int now() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return now_;
  }

 private:
  void count(const eprosima::fastrtps::rtps::InstanceHandle_t& h, int change) {
    eprosima::fastrtps::rtps::GUID_t guid;
    eprosima::fastrtps::rtps::iHandle2GUID(guid, h);
    if (guid.guidPrefix == own_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    now_ += change;
    most_ = std::max(most_, now_);
  }
  eprosima::fastrtps::rtps::GuidPrefix_t own_;
  mutable std::mutex mutex_;
  int now_ = 0, most_ = 0;
};

class Rogue {
 public:
  explicit Rogue(const Options& o) : o_(o) {}

  int run() {
    join();
    const auto start = Clock::now();
    const auto end = start + std::chrono::duration<double>(o_.seconds);
    bool select_sent = false, finished_sent = false;
    std::uint64_t newest_k = 0;
    bool saw_period = false;
    auto next_blind = start;
    std::uint64_t blind_k = 0;
    fdds::ConditionSeq active;
    while (Clock::now() < end && !stop) {
      waitset_->wait(active, eprosima::fastrtps::Duration_t(0, 1000000));
      update_matches();
      if (should_rejoin()) {
        leave();
        join();
        ++rejoined_;
        continue;
      }
      // What it reads: the newest period, the answers to its select.
      bool new_period = false;
      take<aero::msg::Sensors>("aero/sensors", [&](const aero::msg::Sensors& s) {
        if (!saw_period || s.k() > newest_k) new_period = true;
        newest_k = saw_period ? std::max<std::uint64_t>(newest_k, s.k()) : s.k();
        saw_period = true;
      });
      take<aero::msg::State>("aero/state", [&](const aero::msg::State& s) {
        if (!saw_period || s.k() > newest_k) new_period = true;
        newest_k = saw_period ? std::max<std::uint64_t>(newest_k, s.k()) : s.k();
        saw_period = true;
      });
      take<aero::msg::Status>("aero/status", [&](const aero::msg::Status& s) {
        if (s.event().request_id() != kRequest) return;
        switch (s.event().kind()) {
          case aero::msg::EVENT_SELECT_APPLIED:
            answers_.push_back("applied");
            break;
          case aero::msg::EVENT_SELECT_DEFERRED:
            answers_.push_back("deferred");
            break;
          case aero::msg::EVENT_SELECT_REFUSED:
            answers_.push_back(s.event().reason() == aero::msg::REASON_EMPTY_ORDER
                                   ? "refused: empty order"
                                   : "refused: reason " +
                                         std::to_string(static_cast<int>(s.event().reason())));
            break;
          default:
            break;
        }
      });
      if (o_.listen) {
        take<aero::msg::Applied>("aero/applied", [](const auto&) {});
        take<aero::msg::Setpoint>("aero/setpoint", [](const auto&) {});
        take<aero::msg::PeerReport>("aero/peers", [](const auto&) {});
        take<aero::msg::Command>("aero/command", [](const auto&) {});
      }
      if (command_ != nullptr) {
        if (new_period) {
          write_command(command_, o_.fixed_k ? o_.k : newest_k);
        } else if (!saw_period && Clock::now() >= next_blind) {
          // It sees no period (it reads nothing): it guesses, one period every 2 ms.
          write_command(command_, o_.fixed_k ? o_.k : blind_k++);
          next_blind += std::chrono::milliseconds(2);
        }
      }
      if (select_ != nullptr && !select_sent &&
          (writer_matched("aero/select") > 0 || Clock::now() > start + std::chrono::seconds(3))) {
        aero::msg::Select s;
        s.request_id(kRequest);
        std::stringstream ss(o_.select);
        std::string id;
        while (std::getline(ss, id, ',')) {
          if (!id.empty()) s.order().push_back(id);
        }
        select_->write(&s);
        ++written_["aero/select"];
        select_sent = true;
      }
      if (status_ != nullptr && !finished_sent &&
          (writer_matched("aero/status") > 0 || Clock::now() > start + std::chrono::seconds(3))) {
        aero::msg::Status s;
        s.mode(aero::msg::PLANT_FINISHED);
        s.k(1);
        s.event().kind(aero::msg::EVENT_FINISHED);
        status_->write(&s);
        ++written_["aero/status"];
        finished_sent = true;
      }
    }
    report();
    // The attack is over and said. Fast DDS 2.9.1 can deadlock tearing a secured participant
    // down while it removes a peer that left at the same moment (its discovery thread holds
    // the security manager and waits for the event thread, stuck on a lock: seen in CI, the report
    // unprinted and the test held to its timeout). Nothing here depends on a clean leave: the
    // others drop us when our lease ends.
    std::cout.flush();
    std::_Exit(0);
  }

 private:
  // A participant of its own and every endpoint the options ask for. Readers: what it answers
  // (sensors, state), the plant's answers (status), and with --listen everything else.
  void join() {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    const char* env = std::getenv("AERO_DOMAIN_ID");
    const int domain = env ? std::atoi(env) : 0;
    participant_ = factory->create_participant(domain, participant_qos(o_));
    if (participant_ == nullptr) {
      std::cout << "{\"participant\":false}\n";
      std::exit(3);
    }
    joined_at_ = Clock::now();
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::SubscriberQos commands_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    commands_qos.partition().push_back("aero.controller.*");
    command_subscriber_ = participant_->create_subscriber(commands_qos);
    reader<aero::msg::SensorsPubSubType>("aero/sensors", subscriber_);
    reader<aero::msg::StatePubSubType>("aero/state", subscriber_);
    reader<aero::msg::StatusPubSubType>("aero/status", subscriber_, true);
    if (o_.listen) {
      reader<aero::msg::AppliedPubSubType>("aero/applied", subscriber_);
      reader<aero::msg::SetpointPubSubType>("aero/setpoint", subscriber_);
      reader<aero::msg::PeerReportPubSubType>("aero/peers", subscriber_);
      reader<aero::msg::CommandPubSubType>("aero/command", command_subscriber_);
    }
    if (!o_.command_id.empty()) {
      fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
      pq.partition().push_back(o_.partition.c_str());
      command_ = writer<aero::msg::CommandPubSubType>("aero/command", pq, true);
    }
    if (o_.has_select) select_ = writer<aero::msg::SelectPubSubType>("aero/select", {}, false);
    if (o_.finished) status_ = writer<aero::msg::StatusPubSubType>("aero/status", {}, true);
    // It waits on what it answers, so it answers as soon as a period begins.
    waitset_ = std::make_unique<fdds::WaitSet>();
    for (const char* name : {"aero/sensors", "aero/state"}) {
      if (fdds::DataReader* r = endpoints_[name].reader) {
        r->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
        waitset_->attach_condition(r->get_statuscondition());
      }
    }
  }

  void leave() {
    waitset_.reset();
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
    endpoints_.clear();
    command_ = select_ = status_ = nullptr;
  }

  // Its command writer has not reached the readers it should, long after joining.
  bool should_rejoin() const {
    if (o_.expect_matches <= 0 || command_ == nullptr || rejoined_ >= kMostRejoins) return false;
    if (endpoints_.at("aero/command").writer_matches->now() >= o_.expect_matches) return false;
    return Clock::now() - joined_at_ > std::chrono::duration<double>(o_.rejoin_after_s);
  }

  static constexpr int kMostRejoins = 4;
  static constexpr std::uint32_t kRequest = 0x7e57;

  struct Endpoint {
    fdds::DataReader* reader = nullptr;
    fdds::DataWriter* writer = nullptr;
    std::unique_ptr<Matches> reader_matches, writer_matches;
  };

  template <class PubSub>
  fdds::Topic* topic(const std::string& name) {
    fdds::TypeSupport type(new PubSub);
    type.register_type(participant_);
    if (auto* t = participant_->find_topic(name, {0, 0})) return t;
    return participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }

  template <class PubSub>
  void reader(const std::string& name, fdds::Subscriber* sub, bool reliable = false) {
    fdds::Topic* t = topic<PubSub>(name);
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind =
        reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 64;
    auto& e = endpoints_[name];
    e.reader_matches = std::make_unique<Matches>(participant_->guid().guidPrefix);
    fdds::DataReader* r = t ? sub->create_datareader(t, q, e.reader_matches.get(),
                                                     fdds::StatusMask::subscription_matched())
                            : nullptr;
    created_["reader " + name] = r != nullptr;
    e.reader = r;
  }

  template <class PubSub>
  fdds::DataWriter* writer(const std::string& name, const fdds::PublisherQos& pq, bool transient) {
    fdds::Topic* t = topic<PubSub>(name);
    fdds::Publisher* pub = participant_->create_publisher(pq);
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    // Transient local and a short deadline: it matches every reader of the loop, lockstep
    // (transient local) or real time (with a deadline).
    q.durability().kind =
        transient ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 8;
    q.deadline().period = eprosima::fastrtps::Duration_t(0, 1000000);
    auto& e = endpoints_[name];
    e.writer_matches = std::make_unique<Matches>(participant_->guid().guidPrefix);
    fdds::DataWriter* w = (t && pub)
                              ? pub->create_datawriter(t, q, e.writer_matches.get(),
                                                       fdds::StatusMask::publication_matched())
                              : nullptr;
    created_["writer " + name] = w != nullptr;
    e.writer = w;
    return w;
  }

  template <class T, class F>
  void take(const std::string& name, F&& f) {
    fdds::DataReader* r = endpoints_[name].reader;
    if (r == nullptr) return;
    T sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      eprosima::fastrtps::rtps::GUID_t from;
      eprosima::fastrtps::rtps::iHandle2GUID(from, info.publication_handle);
      if (!info.valid_data || from.guidPrefix == participant_->guid().guidPrefix) continue;
      ++read_[name];
      f(sample);
    }
  }

  void write_command(fdds::DataWriter* w, std::uint64_t k) {
    aero::msg::Command c;
    c.controller_id(o_.command_id);
    c.k(k);
    c.v0_v(o_.volts);
    c.v1_v(-o_.volts);
    c.status(aero::msg::CONTROL_OK);
    w->write(&c);
    ++written_["aero/command"];
  }

  void update_matches() {
    for (auto& [name, e] : endpoints_) {
      // The most at any time, over every participant it joined as.
      if (e.reader) {
        int& most = matched_["reader " + name];
        most = std::max(most, e.reader_matches->most());
      }
      if (e.writer) {
        int& most = matched_["writer " + name];
        most = std::max(most, e.writer_matches->most());
      }
    }
  }
  int writer_matched(const std::string& name) {
    const auto it = matched_.find("writer " + name);
    return it == matched_.end() ? 0 : it->second;
  }

  template <class M>
  static std::string object(const M& m) {
    std::string out = "{";
    for (const auto& [k, v] : m) {
      out += (out.size() > 1 ? "," : "") + json_string(k) + ":";
      std::ostringstream os;
      os << std::boolalpha << v;
      out += os.str();
    }
    return out + "}";
  }

  void report() const {
    std::string answers = "[";
    for (const auto& a : answers_) answers += (answers.size() > 1 ? "," : "") + json_string(a);
    answers += "]";
    std::cout << "{\"participant\":true,\"created\":" << object(created_)
              << ",\"matched\":" << object(matched_) << ",\"read\":" << object(read_)
              << ",\"written\":" << object(written_) << ",\"answers\":" << answers
              << ",\"rejoined\":" << rejoined_ << "}\n";
  }

  Options o_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::Subscriber* command_subscriber_ = nullptr;
  fdds::DataWriter* command_ = nullptr;
  fdds::DataWriter* select_ = nullptr;
  fdds::DataWriter* status_ = nullptr;
  std::unique_ptr<fdds::WaitSet> waitset_;
  Clock::time_point joined_at_;
  int rejoined_ = 0;
  std::map<std::string, Endpoint> endpoints_;
  std::map<std::string, bool> created_;
  std::map<std::string, int> matched_;
  std::map<std::string, std::uint64_t> read_, written_;
  std::vector<std::string> answers_;
};

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const Options o = parse(argc, argv);
  Rogue rogue(o);
  return rogue.run();
}
