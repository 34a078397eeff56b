#include "aero/loop/start_barrier.h"

#include <tuple>

namespace aero::loop {

bool EndpointKey::operator<(const EndpointKey& o) const {
  return std::tie(process, topic, is_writer) < std::tie(o.process, o.topic, o.is_writer);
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
