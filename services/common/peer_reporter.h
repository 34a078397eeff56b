#pragma once
// This process's part of the start handshake (loop/start_barrier.h): it says on aero/peers
// how many peers each of its endpoints has matched, again whenever a count changes, until
// the run has begun. The recorder also says there how far it has recorded. Secured, a
// handshake left stuck until then starts the process again (lifecycle.h, HandshakeStuck).
//
// While an endpoint has no peer at all, it says every 10 s which processes it waits for and
// where ("waiting for the plant on domain 3 (profile loopback)"): a process started by hand on
// another domain or profile would otherwise wait in silence. Past --start-timeout it gives up.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "aero/dds/data_sharing.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/loop/start_barrier.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/plan/topology.h"
#include "aero/service/args.h"
#include "aero/service/lifecycle.h"

namespace aero::service {

class PeerReporter {
 public:
  PeerReporter(dds::Participant& p, std::string process, msg::ProcessRole role)
      : participant_(p), writer_(p), process_(std::move(process)), role_(role) {}

  // How long a process may wait for a peer it has none of before it gives up: 0, forever.
  static double& start_timeout_s() {
    static double s = 0.0;
    return s;
  }

  template <class Topic>
  void watch(dds::Writer<Topic>& w) {
    endpoints_.push_back({Topic::kName, true, [&w] { return w.matched_readers(); }, ~0u});
  }
  template <class Topic>
  void watch(dds::Reader<Topic>& r) {
    endpoints_.push_back({Topic::kName, false, [&r] { return r.matched_writers(); }, ~0u});
  }

  // Publishes a report if a count changed since the last one.
  void update() {
    restart_if_handshake_stuck(participant_);
    bool changed = false;
    for (auto& e : endpoints_) {
      const std::uint32_t now = e.matched();
      changed |= now != e.last;
      e.last = now;
    }
    if (changed) {
      publish();
      log_delivery();
    }
    say_if_waiting();
  }
  // The recorder: every expected stream is in through period k.
  void recorded(std::uint64_t k) {
    recording_ = true;
    recorded_k_ = k;
    publish();
  }

 private:
  struct Endpoint {
    const char* topic;
    bool is_writer;
    std::function<std::uint32_t()> matched;
    std::uint32_t last;
  };
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kSayEvery{10};

  // "the plant and the recorder": the processes an endpoint with no peer waits for.
  std::string awaited() const {
    std::vector<std::string> who;
    for (const auto& e : endpoints_) {
      if (e.last != 0 && e.last != ~0u) continue;
      for (auto& p : plan::counterparts(e.topic, e.is_writer)) {
        if (std::find(who.begin(), who.end(), p) == who.end()) who.push_back(std::move(p));
      }
    }
    std::string out;
    for (std::size_t i = 0; i < who.size(); ++i) {
      out += (i == 0 ? "" : i + 1 == who.size() ? " and " : ", ") + who[i];
    }
    return out;
  }

  void say_if_waiting() {
    const std::string who = awaited();
    if (who.empty()) return;
    const auto now = Clock::now();
    const std::string where = "on domain " + std::to_string(participant_.domain_id()) +
                              " (profile " + dds::profile_label() + ")";
    const double limit_s = start_timeout_s();
    if (limit_s > 0 && now - created_ >= std::chrono::duration<double>(limit_s)) {
      throw std::runtime_error("found no peers within " + std::to_string(int(limit_s)) +
                               " s (--start-timeout): no sign of " + who + " " + where);
    }
    if (now < next_say_) return;
    spdlog::info("waiting for {} {}", who, where);
    next_say_ = now + kSayEvery;
  }

  void publish() {
    msg::PeerReport r;
    r.process(process_);
    r.role(role_);
    for (const auto& e : endpoints_) {
      msg::EndpointMatch m;
      m.topic(e.topic);
      m.is_writer(e.is_writer);
      m.matched(e.last == ~0u ? 0 : e.last);
      r.endpoints().push_back(m);
    }
    r.recording(recording_);
    r.recorded_k(recorded_k_);
    writer_.write(r);
  }

  // How its readers are served now (logs, and integration.data_sharing checks it): the remote
  // writers it reads by data sharing and the remote readers it serves so.
  void log_delivery() {
    const dds::DataSharingUse use = dds::data_sharing_use();
    if (use.writers_read == last_use_.writers_read &&
        use.readers_served == last_use_.readers_served)
      return;
    last_use_ = use;
    spdlog::info("data sharing: reads {} writers, serves {} readers", use.writers_read,
                 use.readers_served);
  }

  const dds::Participant& participant_;
  dds::DataSharingUse last_use_;
  dds::Writer<dds::PeersTopic> writer_;
  std::string process_;
  msg::ProcessRole role_;
  std::vector<Endpoint> endpoints_;
  Clock::time_point created_ = Clock::now();
  Clock::time_point next_say_ = created_ + kSayEvery;
  bool recording_ = false;
  std::uint64_t recorded_k_ = 0;
};

}  // namespace aero::service
