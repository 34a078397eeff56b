#pragma once
// The start handshake: period 0 begins only when every process of the run has matched every
// peer it needs, on both ends of every link. Each process reports how many peers each of its
// endpoints has matched (aero/peers); the plant, which knows the run (its controllers), holds
// what each endpoint needs (the planner's, plan/topology.h) and waits until every report
// meets it. A sample written before
// both ends of a link have matched could reach its reader only through repairs; after, it is
// delivered like any other.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace aero::loop {

struct EndpointKey {
  std::string process;  // "estimator", "recorder", "setpoint", "plant", "controller/<id>"
  std::string topic;
  bool is_writer = false;
  bool operator<(const EndpointKey& o) const;
};

class StartBarrier {
 public:
  static std::string controller_process(const std::string& id) { return "controller/" + id; }

  // An endpoint that must have matched `peers` peers before the run starts.
  void expect(const EndpointKey& endpoint, std::uint32_t peers);
  const std::map<EndpointKey, std::uint32_t>& expected() const { return expected_; }
  // A process's report: its endpoints and how many peers each has matched.
  void report(const std::string& process, const std::map<EndpointKey, std::uint32_t>& matched);
  void report_one(const EndpointKey& endpoint, std::uint32_t matched);

  bool ready() const { return missing().empty(); }
  // What is still missing, in words: "recorder reads aero/state: 0 of 1 writers".
  std::vector<std::string> missing() const;

 private:
  std::map<EndpointKey, std::uint32_t> expected_;
  std::map<EndpointKey, std::uint32_t> matched_;
};

}  // namespace aero::loop
