// aero_ctl: the operator's handle on a running loop: who is in charge, and the run's status.
// Every reply is the plant's own: a select waits for the plant's answer to that very request.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

#include "aero/dds/convert.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/service/cli.h"

namespace aero {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

const char* kUsage =
    "usage: aero_ctl select ID[,NEXT,...] [--only] [--timeout S] | status [--timeout S]\n"
    "       [--secure DIR [--identity NAME]]\n\n"
    "  select ID,NEXT,...  put ID in charge, then NEXT...; the controllers of the current\n"
    "                      order not named stay behind them as backups (--only: drop them)\n"
    "  status              who is in charge, the mode, deadline misses and failovers\n"
    "  --secure DIR        DDS-Security with the lab in DIR (default $AERO_SECURE_DIR)\n"
    "  --identity NAME     the lab identity to act as (default: operator)\n"
    "Exit: 0 done, 1 refused by the plant or no answer, 2 bad usage.\n";

void print_status(const msg::Status& s) {
  std::string order;
  for (const auto& id : s.order()) order += (order.empty() ? "" : ",") + id.to_string();
  std::printf(
      "in charge:       %s\norder:           %s\nmode:            %s\nperiod:          %llu\n"
      "deadline misses: %u\nfailovers:       %u\nlast event:      %s\n",
      s.active().size() == 0 ? "(none: safe output)" : s.active().c_str(),
      order.empty() ? "(none)" : order.c_str(), dds::to_string(s.mode()),
      static_cast<unsigned long long>(s.k()), s.deadline_misses(), s.failovers(),
      loop::describe(dds::from_msg(s.event())).c_str());
}

// The newest status of the plant, once its writer has matched and its history is in.
bool latest_status(dds::Reader<dds::StatusTopic>& reader, double timeout_s, msg::Status* out) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3));
  bool got = false;
  while (Clock::now() < deadline) {
    reader.take_all([&](const msg::Status& s, const fdds::SampleInfo&) {
      *out = s;
      got = true;
    });
    // The history of a transient-local writer comes in one batch: let it all arrive.
    if (got) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      reader.take_all([&](const msg::Status& s, const fdds::SampleInfo&) { *out = s; });
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// Waits for the plant's final answer to request `id`: applied or refused (a deferred select
// is said, and waited on).
std::optional<loop::LoopEvent> answer_to(dds::Reader<dds::StatusTopic>& reader, std::uint32_t id,
                                         double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3));
  std::optional<loop::LoopEvent> answer;
  while (Clock::now() < deadline && !answer) {
    reader.take_all([&](const msg::Status& s, const fdds::SampleInfo&) {
      const loop::LoopEvent e = dds::from_msg(s.event());
      if (answer || e.request_id != id) return;
      if (e.kind == loop::EventKind::kSelectDeferred) {
        std::printf("%s\n", loop::describe(e).c_str());
        std::fflush(stdout);
      } else if (e.kind == loop::EventKind::kSelectApplied ||
                 e.kind == loop::EventKind::kSelectRefused) {
        answer = e;
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return answer;
}

std::vector<std::string> split(const std::string& ids) {
  std::vector<std::string> out;
  std::stringstream ss(ids);
  std::string id;
  while (std::getline(ss, id, ',')) {
    if (!id.empty()) out.push_back(id);
  }
  return out;
}

int select_order(dds::Participant& participant, dds::Reader<dds::StatusTopic>& status,
                 std::vector<std::string> order, bool only, double timeout_s) {
  msg::Status s;
  if (!latest_status(status, timeout_s, &s)) {
    std::cerr << "aero_ctl: no plant answered within " << timeout_s << " s (is a run going?)\n";
    return 1;
  }
  if (!only) {
    for (const auto& id : s.order()) {
      if (std::find(order.begin(), order.end(), id.to_string()) == order.end()) {
        order.push_back(id.to_string());
      }
    }
  }
  if (order.size() > 8) {
    std::cerr << "aero_ctl: at most 8 controllers in an order\n";
    return 2;
  }
  dds::Writer<dds::SelectTopic> writer(participant);
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3));
  while (writer.matched_readers() == 0 && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (writer.matched_readers() == 0) {
    std::cerr << "aero_ctl: no plant is listening for selects (is a run going?)\n";
    return 1;
  }
  msg::Select sel;
  // Unique enough among the operators of one run; never 0 (the plant's own scripted selects).
  const auto request = static_cast<std::uint32_t>(
      ((static_cast<std::uint32_t>(getpid()) << 12) ^
       static_cast<std::uint32_t>(Clock::now().time_since_epoch().count())) |
      1u);
  sel.request_id(request);
  for (const auto& id : order) sel.order().push_back(id);
  writer.write(sel);
  const auto answer = answer_to(status, request, timeout_s);
  if (!answer) {
    std::cerr << "aero_ctl: the plant did not answer the select within " << timeout_s << " s\n";
    return 1;
  }
  std::printf("%s\n", loop::describe(*answer).c_str());
  return answer->kind == loop::EventKind::kSelectApplied ? 0 : 1;
}

}  // namespace
}  // namespace aero

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << aero::kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string verb = argv[1];
  double timeout_s = 5.0;
  bool only = false;
  std::string ids, secure_dir, identity = "operator";
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--timeout" && i + 1 < argc) {
      timeout_s = std::atof(argv[++i]);
    } else if (a == "--secure" && i + 1 < argc) {
      secure_dir = argv[++i];
    } else if (a == "--identity" && i + 1 < argc) {
      identity = argv[++i];
    } else if (a == "--only" && verb == "select") {
      only = true;
    } else if (verb == "select" && ids.empty()) {
      ids = a;
    } else {
      std::cerr << "aero_ctl: unexpected '" << a << "'\n" << aero::kUsage;
      return 2;
    }
  }
  if (verb != "select" && verb != "status") {
    std::cerr << aero::kUsage;
    return 2;
  }
  const auto order = aero::split(ids);
  if (verb == "select" && (order.empty() || order.size() > 8)) {
    std::cerr << "aero_ctl: select needs 1 to 8 controller ids\n";
    return 2;
  }
  aero::service::init_logging("ctl", "warn");
  return aero::service::run_main([&] {
    aero::service::secure_as(secure_dir, identity);
    aero::dds::Participant participant("aero_ctl");
    aero::dds::Reader<aero::dds::StatusTopic> status(participant);
    if (verb == "select") return aero::select_order(participant, status, order, only, timeout_s);
    aero::msg::Status s;
    if (!aero::latest_status(status, timeout_s, &s)) {
      std::cerr << "aero_ctl: no plant answered within " << timeout_s
                << " s (is a run going? same AERO_DOMAIN_ID and network namespace?)\n";
      return 1;
    }
    aero::print_status(s);
    return 0;
  });
}
