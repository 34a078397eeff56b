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

#include "aero/cli/args.h"
#include "aero/config/tool_output.pb.h"
#include "aero/dds/convert.h"
#include "aero/dds/participant.h"
#include "aero/dds/topics.h"
#include "aero/msg/aeroPubSubTypes.h"
#include "aero/report/json.h"
#include "aero/service/args.h"
#include "aero/service/lifecycle.h"

namespace aero {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

const std::vector<cli::Command> kCommands = {
    {"select", "ID[,NEXT,...]",
     "put ID in charge, then NEXT...; the controllers of the current order not named stay "
     "behind them as backups (--only: drop them); also the way back from the safe output"},
    {"status", "", "who is in charge, the mode, deadline misses and failovers"},
    {"watch", "", "the status, refreshed every --interval S until the run ends or Ctrl-C"},
};
constexpr const char* kExit = "Exit: 0 done, 1 refused by the plant or no answer, 2 bad usage.";

// The options of one subcommand, parsed from the arguments after it.
cli::Args command_args(const cli::Command& command, int argc, char** argv) {
  std::vector<cli::Option> options = service::operator_security_options();
  options.push_back({"--timeout", "S", "5", "give up after S s without the plant's answer"});
  std::vector<cli::Positional> positionals;
  if (command.name == "select") {
    options.push_back({"--only", "", "", "drop the controllers of the current order not named"});
    positionals.push_back({"ID[,NEXT,...]", "the order, first in charge (1 to 8 ids)"});
  } else if (command.name == "status") {
    options.push_back({"--json", "", "", "one JSON object"});
  } else {
    options.push_back({"--interval", "S", "0.5", "refresh every S s"});
  }
  cli::Args args("aero_ctl " + command.name, command.summary, options, positionals, kExit);
  args.parse(argc, argv, 2);
  return args;
}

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

void print_status_json(const msg::Status& s) {
  report::LoopStatus out;
  // No one in charge is null (the safe output), never "".
  if (s.active().size() > 0) out.set_in_charge(s.active().to_string());
  for (const auto& id : s.order()) out.add_order(id.to_string());
  out.set_mode(dds::to_string(s.mode()));
  out.set_period(s.k());
  out.set_deadline_misses(s.deadline_misses());
  out.set_failovers(s.failovers());
  out.set_last_event(loop::describe(dds::from_msg(s.event())));
  std::puts(report::to_json(out, report::JsonLayout::kCompact).c_str());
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

// The status as it changes, until the plant says the run is over (or Ctrl-C). On a terminal
// the view is redrawn in place; otherwise one block per refresh.
int watch_status(dds::Reader<dds::StatusTopic>& reader, double interval_s, double timeout_s) {
  msg::Status s;
  if (!latest_status(reader, timeout_s, &s)) {
    std::cerr << "aero_ctl: no plant answered within " << timeout_s << " s (is a run going?)\n";
    return 1;
  }
  const bool tty = isatty(STDOUT_FILENO) != 0;
  auto& stop = service::StopSignal::instance();
  auto last_heard = Clock::now();
  for (;;) {
    if (tty) std::printf("\033[H\033[2J");
    print_status(s);
    std::fflush(stdout);
    if (s.mode() == msg::PLANT_FINISHED || s.mode() == msg::PLANT_FAILED) return 0;
    const auto until = Clock::now() + std::chrono::milliseconds(static_cast<int>(interval_s * 1e3));
    while (Clock::now() < until && !stop.requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (stop.requested()) return 0;
    bool heard = false;
    reader.take_all([&](const msg::Status& m, const fdds::SampleInfo&) {
      s = m;
      heard = true;
    });
    if (heard) last_heard = Clock::now();
    if (Clock::now() - last_heard > std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3))) {
      std::cerr << "aero_ctl: the plant has said nothing for " << timeout_s << " s\n";
      return 1;
    }
  }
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
  const auto& command = aero::cli::command(argc, argv, "aero_ctl", aero::kCommands, aero::kExit);
  const std::string& name = command.name;
  const aero::cli::Args args = aero::command_args(command, argc, argv);
  const double timeout_s = args.number("--timeout", 1e-3, 86400.0);
  const bool select = name == "select", watch = name == "watch";
  const double interval_s = watch ? args.number("--interval", 0.05, 3600.0) : 0.0;
  const bool only = select && args.flag("--only");
  const bool json = name == "status" && args.flag("--json");
  std::vector<std::string> order;
  if (select) {
    order = aero::cli::split_list(args.positional("ID[,NEXT,...]"));
    if (order.empty() || order.size() > 8) args.fail("select needs 1 to 8 controller ids");
  }
  aero::service::StopSignal::instance();
  aero::service::init_logging("ctl", "warn");
  return aero::service::run_main([&] {
    aero::service::secure_as(args.get("--secure"), args.get("--identity"));
    aero::dds::Participant participant("aero_ctl", aero::dds::Transport::kUdpOnly);
    aero::dds::Reader<aero::dds::StatusTopic> status(participant);
    if (select) return aero::select_order(participant, status, order, only, timeout_s);
    if (watch) return aero::watch_status(status, interval_s, timeout_s);
    aero::msg::Status s;
    if (!aero::latest_status(status, timeout_s, &s)) {
      std::cerr << "aero_ctl: no plant answered within " << timeout_s
                << " s (is a run going? same AERO_DOMAIN_ID and network namespace?)\n";
      return 1;
    }
    json ? aero::print_status_json(s) : aero::print_status(s);
    return 0;
  });
}
