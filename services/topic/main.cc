// aero_topic: what is on a running loop's DDS domain, as ros2's `topic` verbs show it:
// list (every topic with writers and who writes it), echo NAME (each sample as one line) and
// hz NAME (its rate). It only reads, best effort: it never slows a writer or asks for repairs.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <set>
#include <thread>

#include "aero/cli/args.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/service/args.h"
#include "aero/service/lifecycle.h"
#include "sample_text.h"

namespace aero {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

const std::vector<cli::Command> kCommands = {
    {"list", "", "every topic with a writer on the domain, its type and who writes it"},
    {"echo", "NAME", "every sample of NAME as one line"},
    {"hz", "NAME", "the rate NAME arrives at, once a second"},
};
constexpr const char* kNames =
    "NAME: aero/sensors, aero/state, aero/command, aero/applied, aero/setpoint, aero/status,\n"
    "aero/peers, aero/select (the aero/ may be left out).\n"
    "Exit: 0 done, 1 nothing came, 2 bad usage.";

struct Options {
  std::string verb, name, secure_dir, identity = "operator";
  double wait_s = 2.0, timeout_s = 5.0, seconds = 0.0;
  long count = 0;
  std::size_t window = 500;
};

// Best effort and volatile: matches every writer of the topic and costs it nothing.
template <class Topic>
fdds::DataReaderQos observer_qos() {
  fdds::DataReaderQos qos = dds::reader_qos<Topic>();
  qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  return qos;
}

// Waits on the reader's data, calls on_sample for each, until stop says so or nothing has
// come for timeout_s. Returns whether anything came.
template <class Topic, class F>
bool follow(dds::Participant& p, double timeout_s, F&& on_sample) {
  dds::Reader<Topic> reader(p, observer_qos<Topic>());
  auto& stop = service::StopSignal::instance();
  fdds::WaitSet waitset;
  waitset.attach_condition(reader.condition());
  waitset.attach_condition(stop.condition());
  bool any = false;
  auto last = Clock::now();
  while (!stop.requested()) {
    fdds::ConditionSeq active;
    waitset.wait(active, eprosima::fastrtps::Duration_t(0, 200000000u));
    bool more = true;
    reader.take_all([&](const typename Topic::Type& m, const fdds::SampleInfo&) {
      if (more) more = on_sample(m);
      any = true;
      last = Clock::now();
    });
    if (!more) break;
    if (Clock::now() - last > std::chrono::duration<double>(timeout_s)) {
      std::cerr << "aero_topic: nothing on the topic for " << timeout_s << " s\n";
      break;
    }
  }
  return any;
}

template <class Topic>
int echo(dds::Participant& p, const Options& o) {
  long printed = 0;
  const bool any = follow<Topic>(p, o.timeout_s, [&](const typename Topic::Type& m) {
    std::printf("%s\n", topic::text(m).c_str());
    std::fflush(stdout);
    return o.count <= 0 || ++printed < o.count;
  });
  return any ? 0 : 1;
}

template <class Topic>
int hz(dds::Participant& p, const Options& o) {
  std::deque<Clock::time_point> arrivals;
  const auto begin = Clock::now();
  auto next_report = begin + std::chrono::seconds(1);
  const auto report = [&] {
    if (arrivals.size() < 2) {
      std::printf("average rate: n/a (%zu samples)\n", arrivals.size());
      return;
    }
    double sum = 0, sum2 = 0, lo = INFINITY, hi = 0;
    for (std::size_t i = 1; i < arrivals.size(); ++i) {
      const double dt = std::chrono::duration<double>(arrivals[i] - arrivals[i - 1]).count();
      sum += dt;
      sum2 += dt * dt;
      lo = std::min(lo, dt);
      hi = std::max(hi, dt);
    }
    const double n = static_cast<double>(arrivals.size() - 1), mean = sum / n;
    std::printf("average rate: %.1f Hz  min %.3f ms  max %.3f ms  std dev %.3f ms  window %zu\n",
                1.0 / mean, lo * 1e3, hi * 1e3,
                std::sqrt(std::max(0.0, sum2 / n - mean * mean)) * 1e3, arrivals.size());
    std::fflush(stdout);
  };
  const bool any = follow<Topic>(p, o.timeout_s, [&](const typename Topic::Type&) {
    const auto now = Clock::now();
    arrivals.push_back(now);
    if (arrivals.size() > o.window) arrivals.pop_front();
    if (now >= next_report) {
      report();
      next_report += std::chrono::seconds(1);
    }
    return o.seconds <= 0 || now - begin < std::chrono::duration<double>(o.seconds);
  });
  if (any) report();
  return any ? 0 : 1;
}

int list(dds::Participant& p, const Options& o) {
  std::this_thread::sleep_for(std::chrono::duration<double>(o.wait_s));
  struct Entry {
    std::set<std::string> types, writers;
    int count = 0;
  };
  std::map<std::string, Entry> topics;
  for (const auto& w : p.remote_writers()) {
    if (!w.present) continue;
    auto& e = topics[w.topic];
    e.types.insert(w.type);
    e.writers.insert(w.participant.empty() ? "(unnamed)" : w.participant);
    ++e.count;
  }
  if (topics.empty()) {
    std::cerr << "aero_topic: no writer on domain " << dds::domain_id_from_env() << " within "
              << o.wait_s << " s (is a run going? same AERO_DOMAIN_ID and network namespace?)\n";
    return 1;
  }
  for (const auto& [name, e] : topics) {
    std::string types, writers;
    for (const auto& t : e.types) types += (types.empty() ? "" : ",") + t;
    for (const auto& w : e.writers) writers += (writers.empty() ? "" : ",") + w;
    std::printf("%-14s %-22s %d writer%s (%s)\n", name.c_str(), types.c_str(), e.count,
                e.count == 1 ? "" : "s", writers.c_str());
  }
  return 0;
}

// Calls verb<Topic> for the topic named.
template <template <class> class Verb>
int on_topic(const std::string& name, dds::Participant& p, const Options& o) {
  int rc = 0;
  const bool known = dds::any_topic([&](auto topic) {
    using Topic = decltype(topic);
    if (name != Topic::kName) return false;
    rc = Verb<Topic>::run(p, o);
    return true;
  });
  if (known) return rc;
  std::cerr << "aero_topic: unknown topic '" << name << "'\n" << kNames << "\n";
  return 2;
}
template <class Topic>
struct Echo {
  static int run(dds::Participant& p, const Options& o) { return echo<Topic>(p, o); }
};
template <class Topic>
struct Hz {
  static int run(dds::Participant& p, const Options& o) { return hz<Topic>(p, o); }
};

bool known_topic(const std::string& name) {
  return dds::any_topic([&](auto topic) { return name == decltype(topic)::kName; });
}

// The command and its options, from the arguments after it; exits 2 naming what it refuses.
Options parse(int argc, char** argv) {
  const cli::Command& command = cli::command(argc, argv, "aero_topic", kCommands, kNames);
  Options o;
  o.verb = command.name;
  std::vector<cli::Option> options = service::operator_security_options();
  std::vector<cli::Positional> positionals;
  if (o.verb == "list") {
    options.push_back({"--wait", "S", "2", "the time given to discovery"});
  } else {
    positionals.push_back({"NAME", "the topic"});
    options.push_back({"--timeout", "S", "5", "give up when nothing has come for S s"});
  }
  if (o.verb == "echo") {
    options.push_back({"--count", "N", "0", "stop after N samples (0: until Ctrl-C)"});
  } else if (o.verb == "hz") {
    options.push_back({"--window", "N", "500", "the rate over the last N samples"});
    options.push_back({"--seconds", "S", "0", "stop after S s (0: until Ctrl-C)"});
  }
  cli::Args args("aero_topic " + o.verb, command.summary, options, positionals, kNames);
  args.parse(argc, argv, 2);
  o.secure_dir = args.get("--secure");
  o.identity = args.get("--identity");
  if (o.verb == "list") {
    o.wait_s = args.number("--wait", 0.0, 3600.0);
    return o;
  }
  o.timeout_s = args.number("--timeout", 1e-3, 86400.0);
  if (o.verb == "echo") o.count = static_cast<long>(args.integer("--count", 0));
  if (o.verb == "hz") {
    o.window = static_cast<std::size_t>(args.integer("--window", 2, 1000000));
    o.seconds = args.number("--seconds", 0.0);
  }
  o.name = args.positional("NAME");
  if (o.name.rfind("aero/", 0) != 0) o.name = "aero/" + o.name;
  if (!known_topic(o.name)) args.fail("unknown topic '" + o.name + "'\n" + kNames);
  return o;
}

}  // namespace
}  // namespace aero

int main(int argc, char** argv) {
  const aero::Options o = aero::parse(argc, argv);
  aero::service::StopSignal::instance();
  aero::service::init_logging("topic", "warn");
  return aero::service::run_main([&] {
    aero::service::secure_as(o.secure_dir, o.identity);
    aero::dds::Participant participant("aero_topic");
    if (o.verb == "list") return aero::list(participant, o);
    if (o.verb == "echo") return aero::on_topic<aero::Echo>(o.name, participant, o);
    return aero::on_topic<aero::Hz>(o.name, participant, o);
  });
}
