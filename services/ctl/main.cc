// aero_ctl: the operator's handle on a running loop: who is in charge, and the run's status.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

#include "aero/service/cli.h"
#include "aero/service/run_watch.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"

using namespace aero;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

const char* kUsage =
    "usage: aero_ctl select ID[,NEXT,...] | status [--timeout S]\n\n"
    "  select ID,NEXT,...  put ID in charge; the rest is the failover order\n"
    "  status              who is in charge, the mode, deadline misses and failovers\n";

const char* mode_name(std::uint8_t m) {
  switch (m) {
    case service::kStarting:
      return "starting";
    case service::kRunning:
      return "running";
    case service::kSafe:
      return "safe output";
    case service::kFinished:
      return "finished";
    case service::kFailed:
      return "failed";
    default:
      return "?";
  }
}

void print_status(const msg::Status& s) {
  std::printf(
      "in charge:       %s\nmode:            %s\nperiod:          %llu\n"
      "deadline misses: %u\nfailovers:       %u\nlast event:      %s\n",
      s.active().size() == 0 ? "(none: safe output)" : s.active().c_str(), mode_name(s.mode()),
      static_cast<unsigned long long>(s.k()), s.deadline_misses(), s.failovers(),
      s.event().c_str());
}

// Waits until the plant's status writer is matched and its history is in.
bool latest_status(aero::dds::Reader<msg::Status, msg::StatusPubSubType>& reader, double timeout_s,
                   msg::Status* out, const std::string& wait_for = "") {
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3));
  bool got = false;
  bool found = false;
  while (Clock::now() < deadline) {
    // Every sample counts: the confirmation may be followed by a heartbeat in the same batch.
    reader.take_all([&](const msg::Status& s, const fdds::SampleInfo&) {
      if (found) return;
      *out = s;
      got = true;
      found = !wait_for.empty() && s.event().to_string().find(wait_for) != std::string::npos;
    });
    if (found || (got && wait_for.empty())) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return got && wait_for.empty();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string verb = argv[1];
  double timeout_s = 5.0;
  std::string ids;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--timeout" && i + 1 < argc) {
      timeout_s = std::atof(argv[++i]);
    } else if (verb == "select" && ids.empty()) {
      ids = a;
    } else {
      std::cerr << "aero_ctl: unexpected '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  service::init_logging("ctl", "warn");
  try {
    aero::dds::Participant participant("aero_ctl");
    aero::dds::Reader<msg::Status, msg::StatusPubSubType> status(
        participant, aero::dds::kStatusTopic, aero::dds::state_reader_qos(16));
    msg::Status s;
    if (verb == "status") {
      if (!latest_status(status, timeout_s, &s)) {
        std::cerr << "aero_ctl: no plant answered within " << timeout_s
                  << " s (is a run going? same AERO_DOMAIN_ID and network namespace?)\n";
        return 1;
      }
      print_status(s);
      return 0;
    }
    if (verb != "select" || ids.empty()) {
      std::cerr << kUsage;
      return 2;
    }
    msg::Select sel;
    std::stringstream ss(ids);
    std::string id;
    while (std::getline(ss, id, ',')) {
      if (!id.empty()) sel.order().push_back(id);
    }
    if (sel.order().empty() || sel.order().size() > 8) {
      std::cerr << "aero_ctl: select needs 1 to 8 controller ids\n";
      return 2;
    }
    aero::dds::Writer<msg::Select, msg::SelectPubSubType> writer(
        participant, aero::dds::kSelectTopic, aero::dds::state_writer_qos(1));
    const auto deadline =
        Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3));
    while (writer.matched_readers() == 0 && Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (writer.matched_readers() == 0) {
      std::cerr << "aero_ctl: no plant is listening (is a run going?)\n";
      return 1;
    }
    writer.write(sel);
    writer.raw()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    if (!latest_status(status, timeout_s, &s, "select")) {
      std::cerr << "aero_ctl: the plant did not confirm the select\n";
      return 1;
    }
    std::printf("%s\n", s.event().c_str());
    return s.event().to_string().find("refused") == std::string::npos ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "aero_ctl: " << e.what() << "\n";
    return 1;
  }
}
