#pragma once
// The start handshake: period 0 begins only when every process of the run has matched every
// peer it needs, on both ends of every link. Each process reports how many peers each of its
// endpoints has matched (aero/peers); the plant, which knows the run (its controllers), holds
// what each endpoint needs and waits until every report meets it. A sample written before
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
  // The links of the standard loop for these controller ids: plant, estimator, setpoint,
  // recorder and one process per controller, each endpoint with the peers it must match.
  static StartBarrier for_loop(const std::vector<std::string>& controller_ids);

  static std::string controller_process(const std::string& id) { return "controller/" + id; }
  // Who reads a controller's commands: the plant and the recorder.
  static constexpr std::uint32_t kCommandReaders = 2;

  void expect(const EndpointKey& endpoint, std::uint32_t peers);
  // A process's report: its endpoints and how many peers each has matched.
  void report(const std::string& process, const std::map<EndpointKey, std::uint32_t>& matched);
  void report_one(const EndpointKey& endpoint, std::uint32_t matched);

  // The processes on the other end of `topic` from a writer (its readers) or a reader (its
  // writers), from the standard loop's links: "the plant", "the recorder", "a controller".
  static std::vector<std::string> counterparts(const std::string& topic, bool is_writer);

  bool ready() const { return missing().empty(); }
  // What is still missing, in words: "recorder reads aero/state: 0 of 1 writers".
  std::vector<std::string> missing() const;

 private:
  std::map<EndpointKey, std::uint32_t> expected_;
  std::map<EndpointKey, std::uint32_t> matched_;
};

}  // namespace aero::loop
