// aero_pingpong: the floor our loop sits on. A bare Fast DDS ping-pong of the aero/sensors
// sample over the project's transport (loopback UDP + shared memory) and real-time QoS:
// one-way latency = round trip / 2. `tools/aero bench` runs it beside the loop benchmark.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"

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

// One end of the hop: writes OutTopic, reads InTopic (ping writes bench/ping, reads bench/pong).
template <class OutTopic, class InTopic>
int hop(bool ping, int count, const std::string& out, const std::string& role) {
  // The bare hop: the loop's real-time QoS, best effort on both ends (nothing repaired).
  const aero::dds::LoopTiming timing{aero::dds::TimingMode::kRealtime, 1'000'000'000};
  auto qos_w = aero::dds::writer_qos<OutTopic>(timing);
  qos_w.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  aero::dds::Participant p("aero_pingpong_" + role);
  aero::dds::Writer<OutTopic> w(p, qos_w);
  aero::dds::Reader<InTopic> r(p, aero::dds::reader_qos<InTopic>(timing));
  fdds::WaitSet ws;
  ws.attach_condition(r.condition());
  fdds::ConditionSeq active;
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while ((w.matched_readers() == 0 || r.matched_writers() == 0) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (w.matched_readers() == 0 || r.matched_writers() == 0) {
    std::cerr << "aero_pingpong: no peer\n";
    return 1;
  }
  if (!ping) {
    std::uint64_t echoed = 0;
    while (echoed < static_cast<std::uint64_t>(count) &&
           Clock::now() < deadline + std::chrono::seconds(60)) {
      ws.wait(active, eprosima::fastrtps::Duration_t(1, 0));
      r.take_all([&](const msg::Sensors& s, const fdds::SampleInfo&) {
        w.write(s);
        ++echoed;
      });
    }
    return 0;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the peer's reader matched too
  std::vector<double> one_way_us;
  msg::Sensors s;
  int lost = 0;
  for (int i = 0; i < count; ++i) {
    s.k(i);
    const auto t0 = Clock::now();
    w.write(s);
    bool got = false;
    while (!got && Clock::now() - t0 < std::chrono::milliseconds(100)) {
      ws.wait(active, eprosima::fastrtps::Duration_t(0, 100000000));
      r.take_all([&](const msg::Sensors& e, const fdds::SampleInfo&) { got |= e.k() == s.k(); });
    }
    if (!got) {
      ++lost;
      continue;
    }
    one_way_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / 2);
  }
  std::sort(one_way_us.begin(), one_way_us.end());
  const auto pct = [&](double q) {
    return one_way_us[static_cast<std::size_t>(q * (one_way_us.size() - 1))];
  };
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"samples\":%zu,\"lost\":%d,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f}\n",
                one_way_us.size(), lost, pct(0.5), pct(0.99), one_way_us.back());
  std::cout << buf;
  if (!out.empty()) std::ofstream(out) << buf;
  return 0;
}

int main(int argc, char** argv) {
  std::string role, out;
  int count = 5000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help") {
      std::cout << "usage: aero_pingpong --role ping|pong [--count N] [--out FILE.json]\n"
                   "Start pong first; ping sends N samples, each after the previous echo.\n";
      return 0;
    }
    if (i + 1 >= argc) return 2;
    if (a == "--role")
      role = argv[++i];
    else if (a == "--count")
      count = std::atoi(argv[++i]);
    else if (a == "--out")
      out = argv[++i];
  }
  if (role != "ping" && role != "pong") {
    std::cerr << "aero_pingpong: --role ping|pong\n";
    return 2;
  }
  return role == "ping" ? hop<PingTopic, PongTopic>(true, count, out, role)
                        : hop<PongTopic, PingTopic>(false, count, out, role);
}
