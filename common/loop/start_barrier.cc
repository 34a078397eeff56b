#include "aero/loop/start_barrier.h"

#include <tuple>

namespace aero::loop {

bool EndpointKey::operator<(const EndpointKey& o) const {
  return std::tie(process, topic, is_writer) < std::tie(o.process, o.topic, o.is_writer);
}

StartBarrier StartBarrier::for_loop(const std::vector<std::string>& controller_ids) {
  const auto n = static_cast<std::uint32_t>(controller_ids.size());
  StartBarrier b;
  const auto writes = [&](const std::string& p, const std::string& t, std::uint32_t readers) {
    b.expect({p, t, true}, readers);
  };
  const auto reads = [&](const std::string& p, const std::string& t, std::uint32_t writers) {
    b.expect({p, t, false}, writers);
  };
  // The processes that follow the run's status: estimator, setpoint, recorder, controllers.
  const std::uint32_t followers = n + 3;
  writes("plant", "aero/sensors", 2);  // estimator, recorder
  writes("plant", "aero/applied", 1);  // recorder
  writes("plant", "aero/status", followers);
  reads("plant", "aero/command", n);
  reads("estimator", "aero/sensors", 1);
  writes("estimator", "aero/state", n + 1);
  reads("estimator", "aero/status", 1);
  writes("setpoint", "aero/setpoint", n + 1);
  reads("setpoint", "aero/status", 1);
  for (const char* t :
       {"aero/sensors", "aero/state", "aero/applied", "aero/setpoint", "aero/status"}) {
    reads("recorder", t, 1);
  }
  reads("recorder", "aero/command", n);
  for (const auto& id : controller_ids) {
    const std::string p = controller_process(id);
    for (const char* t : {"aero/state", "aero/setpoint", "aero/status"}) {
      reads(p, t, 1);
    }
    writes(p, "aero/command", kCommandReaders);
  }
  return b;
}

std::vector<std::string> StartBarrier::counterparts(const std::string& topic, bool is_writer) {
  static const std::string kAny = "\x01";  // a controller id no run can have
  const StartBarrier loop = for_loop({kAny});
  std::vector<std::string> out;
  for (const auto& [key, peers] : loop.expected_) {
    if (key.topic != topic || key.is_writer == is_writer) continue;
    out.push_back(key.process == controller_process(kAny) ? "a controller" : "the " + key.process);
  }
  return out;
}

void StartBarrier::expect(const EndpointKey& endpoint, std::uint32_t peers) {
  expected_[endpoint] = peers;
}

void StartBarrier::report(const std::string& process,
                          const std::map<EndpointKey, std::uint32_t>& matched) {
  for (const auto& [key, n] : matched) {
    if (key.process == process) matched_[key] = n;
  }
}

void StartBarrier::report_one(const EndpointKey& endpoint, std::uint32_t matched) {
  matched_[endpoint] = matched;
}

std::vector<std::string> StartBarrier::missing() const {
  std::vector<std::string> out;
  for (const auto& [key, need] : expected_) {
    const auto it = matched_.find(key);
    const std::uint32_t have = it == matched_.end() ? 0 : it->second;
    if (have >= need) continue;
    const std::string link = key.process + (key.is_writer ? " writes " : " reads ") + key.topic;
    out.push_back(it == matched_.end()
                      ? link + ": not reported"
                      : link + ": " + std::to_string(have) + " of " + std::to_string(need) +
                            (key.is_writer ? " readers" : " writers"));
  }
  return out;
}

}  // namespace aero::loop
