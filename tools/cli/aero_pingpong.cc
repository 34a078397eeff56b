// aero_pingpong: the floor our loop sits on. A bare Fast DDS ping-pong of the aero/sensors
// sample over the project's transport (loopback UDP + shared memory) and real-time QoS:
// one-way latency = round trip / 2. `tools/aero bench` runs it beside the loop benchmark,
// both ends answering where the sample lands, as the loop's processes do (--answer listener),
// and through a waitset hand-off (--answer waitset) for what that hand-off costs.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "aero/cli/args.h"
#include "aero/config/bench.pb.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/report/json.h"

using namespace aero;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct PingTopic {
  using Type = msg::Sensors;
  using PubSub = msg::SensorsPubSubType;
  static constexpr const char* kName = "bench/ping";
  static constexpr aero::dds::TopicKind kKind = aero::dds::TopicKind::kLoop;
  static constexpr int kDepth = 1;
};
struct PongTopic : PingTopic {
  static constexpr const char* kName = "bench/pong";
};

// How each end takes a sample: on Fast DDS's receive thread where it lands (a listener, one
// wake-up a hop, as every process of the loop answers) or on its own thread after a waitset
// hand-off (two wake-ups a hop, as the loop once did).
enum class Answer { kListener, kWaitset };

struct Percentiles {
  std::vector<double> one_way_us;
  int lost = 0;
  aero::report::BareHop report() const {
    std::vector<double> v = one_way_us;
    std::sort(v.begin(), v.end());
    const auto pct = [&](double q) { return v[static_cast<std::size_t>(q * (v.size() - 1))]; };
    aero::report::BareHop out;
    out.set_samples(v.size());
    out.set_lost(lost);
    out.set_p50_us(pct(0.5));
    out.set_p99_us(pct(0.99));
    out.set_max_us(v.back());
    return out;
  }
};

constexpr auto kLostAfter = std::chrono::milliseconds(100);  // best effort: a ping may be lost

// The echo end: every ping is written back as it is taken.
template <class Reader, class Writer>
void pong(Answer answer, Reader& r, Writer& w, int count, Clock::time_point deadline) {
  std::atomic<int> echoed{0};
  const auto echo = [&] {
    r.take_all([&](const msg::Sensors& s, const fdds::SampleInfo&) {
      w.write(s);
      ++echoed;
    });
  };
  fdds::WaitSet ws;
  ws.attach_condition(r.condition());
  fdds::ConditionSeq active;
  if (answer == Answer::kListener) r.on_data(echo);
  while (echoed < count && Clock::now() < deadline) {
    if (answer == Answer::kListener) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } else {
      ws.wait(active, eprosima::fastrtps::Duration_t(1, 0));
      echo();
    }
  }
  r.stop_listening();
}

// The timing end, with a waitset: write, wait for the echo on this thread, write the next.
template <class Reader, class Writer>
Percentiles ping_waitset(Reader& r, Writer& w, int count) {
  fdds::WaitSet ws;
  ws.attach_condition(r.condition());
  fdds::ConditionSeq active;
  Percentiles p;
  msg::Sensors s;
  for (int i = 0; i < count; ++i) {
    s.k(i);
    const auto t0 = Clock::now();
    w.write(s);
    bool got = false;
    while (!got && Clock::now() - t0 < kLostAfter) {
      ws.wait(active, eprosima::fastrtps::Duration_t(0, 100000000));
      r.take_all([&](const msg::Sensors& e, const fdds::SampleInfo&) { got |= e.k() == s.k(); });
    }
    if (got)
      p.one_way_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() /
                             2);
    else
      ++p.lost;
  }
  return p;
}

// The timing end, with a listener: the echo is timed and the next ping written on the
// receive thread; this thread only steps in when a ping is lost.
template <class Reader, class Writer>
Percentiles ping_listener(Reader& r, Writer& w, int count) {
  std::mutex m;
  std::condition_variable cv;
  Percentiles p;
  msg::Sensors s;
  int next = 0;
  Clock::time_point t0;
  const auto send = [&] {  // under m
    s.k(next);
    t0 = Clock::now();
    w.write(s);
  };
  r.on_data([&] {
    std::lock_guard<std::mutex> lock(m);
    r.take_all([&](const msg::Sensors& e, const fdds::SampleInfo&) {
      if (next >= count || e.k() != static_cast<std::uint64_t>(next)) return;
      p.one_way_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() /
                             2);
      if (++next < count) send();
    });
    cv.notify_one();
  });
  std::unique_lock<std::mutex> lock(m);
  send();
  while (next < count) {
    const int waiting_on = next;
    if (cv.wait_for(lock, kLostAfter, [&] { return next != waiting_on; })) continue;
    ++p.lost;
    if (++next < count) send();
  }
  lock.unlock();
  r.stop_listening();
  return p;
}

// One end of the hop: writes OutTopic, reads InTopic (ping writes bench/ping, reads bench/pong).
template <class OutTopic, class InTopic>
int hop(bool is_ping, Answer answer, int count, const std::string& out, const std::string& role) {
  // The bare hop: the loop's real-time QoS, best effort on both ends (nothing repaired).
  const aero::dds::LoopTiming timing{aero::dds::TimingMode::kRealtime, 1'000'000'000};
  auto qos_w = aero::dds::writer_qos<OutTopic>(timing);
  qos_w.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  aero::dds::Participant p("aero_pingpong_" + role);
  aero::dds::Writer<OutTopic> w(p, qos_w);
  aero::dds::Reader<InTopic> r(p, aero::dds::reader_qos<InTopic>(timing));
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while ((w.matched_readers() == 0 || r.matched_writers() == 0) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (w.matched_readers() == 0 || r.matched_writers() == 0) {
    std::cerr << "aero_pingpong: no peer\n";
    return 1;
  }
  if (!is_ping) {
    pong(answer, r, w, count, deadline + std::chrono::seconds(60));
    return 0;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the peer's reader matched too
  const Percentiles result =
      answer == Answer::kListener ? ping_listener(r, w, count) : ping_waitset(r, w, count);
  if (result.one_way_us.empty()) {
    std::cerr << "aero_pingpong: every ping was lost\n";
    return 1;
  }
  std::cout << aero::report::to_json(result.report(), aero::report::JsonLayout::kCompact) << "\n";
  if (!out.empty()) aero::report::write_json(out, result.report());
  return 0;
}

int main(int argc, char** argv) {
  const aero::cli::Args args(
      argc, argv, "aero_pingpong",
      "Start pong first; ping sends N samples, each after the previous echo, and prints the "
      "one-way latency's percentiles as JSON.",
      {
          {"--role", "ping|pong", "", "this end; required"},
          {"--count", "N", "5000", "samples ping sends"},
          {"--answer", "listener|waitset", "listener",
           "take each sample on the receive thread (listener: one wake-up a hop, as the loop) or "
           "after a waitset hand-off (two). Both ends must be given the same"},
          {"--out", "FILE.json", "", "also write the JSON here"},
      });
  const std::string& role = args.choice("--role", {"ping", "pong"});
  const Answer answer = args.choice("--answer", {"listener", "waitset"}) == "listener"
                            ? Answer::kListener
                            : Answer::kWaitset;
  const auto count = static_cast<int>(args.integer("--count", 1, 100000000));
  const std::string& out = args.get("--out");
  return role == "ping" ? hop<PingTopic, PongTopic>(true, answer, count, out, role)
                        : hop<PongTopic, PingTopic>(false, answer, count, out, role);
}
