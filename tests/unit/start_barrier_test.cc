// The start handshake (common/loop/start_barrier.h): period 0 begins only when every endpoint
// of every process of the loop has matched the peers it needs; what is missing is said in
// words; a process reports only for itself.
#include "aero/loop/start_barrier.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "aero/plan/topology.h"

namespace aero::loop {
namespace {

using Report = std::map<EndpointKey, std::uint32_t>;

const std::vector<std::string> kControllers = {"cascade", "lqr"};

// What every process of the loop with `kControllers` matches when everything is up.
std::map<std::string, Report> full_reports() {
  const std::uint32_t n = 2;
  std::map<std::string, Report> r;
  r["plant"] = {{{"plant", "aero/sensors", true}, 2},
                {{"plant", "aero/applied", true}, 1},
                {{"plant", "aero/status", true}, n + 3},
                {{"plant", "aero/command", false}, n}};
  r["estimator"] = {{{"estimator", "aero/sensors", false}, 1},
                    {{"estimator", "aero/state", true}, n + 1},
                    {{"estimator", "aero/status", false}, 1}};
  r["setpoint"] = {{{"setpoint", "aero/setpoint", true}, n + 1},
                   {{"setpoint", "aero/status", false}, 1}};
  for (const char* t :
       {"aero/sensors", "aero/state", "aero/applied", "aero/setpoint", "aero/status"}) {
    r["recorder"][{"recorder", t, false}] = 1;
  }
  r["recorder"][{"recorder", "aero/command", false}] = n;
  for (const auto& id : kControllers) {
    const std::string p = StartBarrier::controller_process(id);
    for (const char* t : {"aero/state", "aero/setpoint", "aero/status"}) {
      r[p][{p, t, false}] = 1;
    }
    r[p][{p, "aero/command", true}] = 2;
  }
  return r;
}

bool mentions(const std::vector<std::string>& missing, const std::string& words) {
  return std::any_of(missing.begin(), missing.end(),
                     [&](const std::string& m) { return m.find(words) != std::string::npos; });
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += s + "\n";
  return out;
}

TEST(StartBarrier, NotReadyWithoutReportsAndSaysWhatIsMissing) {
  const StartBarrier b = plan::start_barrier(kControllers);
  EXPECT_FALSE(b.ready());
  const auto missing = b.missing();
  EXPECT_TRUE(mentions(missing, "recorder reads aero/state: not reported")) << joined(missing);
  EXPECT_TRUE(mentions(missing, "plant writes aero/sensors: not reported")) << joined(missing);
  EXPECT_TRUE(mentions(missing, "controller/lqr writes aero/command: not reported"))
      << joined(missing);
  EXPECT_TRUE(mentions(missing, "controller/cascade reads aero/setpoint: not reported"))
      << joined(missing);
  // Every expected endpoint is listed, once.
  std::size_t endpoints = 0;
  for (const auto& [process, report] : full_reports()) endpoints += report.size();
  EXPECT_EQ(missing.size(), endpoints);
}

TEST(StartBarrier, ReadyOnlyWhenEveryProcessHasReportedEnoughPeers) {
  StartBarrier b = plan::start_barrier(kControllers);
  const auto reports = full_reports();
  std::size_t left = reports.size();
  for (const auto& [process, report] : reports) {
    EXPECT_FALSE(b.ready()) << "before " << process << " reported";
    b.report(process, report);
    --left;
    if (left > 0) {
      EXPECT_FALSE(b.ready()) << "after " << process << "; missing:\n" << joined(b.missing());
    }
  }
  EXPECT_TRUE(b.ready()) << joined(b.missing());
  EXPECT_TRUE(b.missing().empty());
}

TEST(StartBarrier, EachControllerProcessIsNeeded) {
  StartBarrier b = plan::start_barrier(kControllers);
  for (const auto& [process, report] : full_reports()) {
    if (process != "controller/lqr") b.report(process, report);
  }
  EXPECT_FALSE(b.ready());
  const auto missing = b.missing();
  EXPECT_EQ(missing.size(), 4u) << joined(missing);  // lqr's four endpoints
  for (const auto& m : missing) EXPECT_EQ(m.rfind("controller/lqr ", 0), 0u) << m;
}

TEST(StartBarrier, MorePeersThanNeededIsEnough) {
  StartBarrier b = plan::start_barrier(kControllers);
  for (auto [process, report] : full_reports()) {
    for (auto& [key, n] : report) n += 1;  // e.g. an `aero ctl` reading the status too
    b.report(process, report);
  }
  EXPECT_TRUE(b.ready()) << joined(b.missing());
}

TEST(StartBarrier, OneCountTooLowKeepsItNotReadyAndNamesThatLink) {
  StartBarrier b = plan::start_barrier(kControllers);
  auto reports = full_reports();
  reports["controller/cascade"][{"controller/cascade", "aero/command", true}] = 1;
  for (const auto& [process, report] : reports) b.report(process, report);
  EXPECT_FALSE(b.ready());
  const auto missing = b.missing();
  ASSERT_EQ(missing.size(), 1u) << joined(missing);
  EXPECT_EQ(missing[0], "controller/cascade writes aero/command: 1 of 2 readers");

  // The same link reported again, now complete.
  b.report("controller/cascade", {{{"controller/cascade", "aero/command", true}, 2}});
  EXPECT_TRUE(b.ready()) << joined(b.missing());
}

TEST(StartBarrier, ReaderCountTooLowIsNamedInWriters) {
  StartBarrier b = plan::start_barrier(kControllers);
  auto reports = full_reports();
  reports["recorder"][{"recorder", "aero/command", false}] = 1;
  for (const auto& [process, report] : reports) b.report(process, report);
  const auto missing = b.missing();
  ASSERT_EQ(missing.size(), 1u) << joined(missing);
  EXPECT_EQ(missing[0], "recorder reads aero/command: 1 of 2 writers");
}

TEST(StartBarrier, AProcessCannotReportForAnother) {
  StartBarrier b = plan::start_barrier(kControllers);
  auto reports = full_reports();
  // The plant's report carries every other process's endpoints too, all complete.
  Report everything;
  for (const auto& [process, report] : reports) everything.insert(report.begin(), report.end());
  b.report("plant", everything);
  EXPECT_FALSE(b.ready());
  const auto missing = b.missing();
  EXPECT_TRUE(mentions(missing, "recorder reads aero/state: not reported")) << joined(missing);
  EXPECT_FALSE(mentions(missing, "plant ")) << joined(missing);

  // A controller saying the recorder has matched changes nothing for the recorder.
  b.report("controller/cascade", reports["recorder"]);
  EXPECT_TRUE(mentions(b.missing(), "recorder reads aero/state: not reported"));
}

TEST(StartBarrier, ALaterLowerReportUndoesTheReady) {
  StartBarrier b = plan::start_barrier(kControllers);
  for (const auto& [process, report] : full_reports()) b.report(process, report);
  ASSERT_TRUE(b.ready());
  b.report_one({"estimator", "aero/sensors", false}, 0);
  EXPECT_FALSE(b.ready());
  EXPECT_EQ(b.missing(), std::vector<std::string>{"estimator reads aero/sensors: 0 of 1 writers"});
}

TEST(StartBarrier, OneControllerLoopNeedsOnePeerPerControllerLink) {
  StartBarrier b = plan::start_barrier({"lqr"});
  b.report_one({"plant", "aero/command", false}, 1);
  b.report_one({"recorder", "aero/command", false}, 1);
  b.report_one({"estimator", "aero/state", true}, 2);
  const auto missing = b.missing();
  EXPECT_FALSE(mentions(missing, "plant reads aero/command")) << joined(missing);
  EXPECT_FALSE(mentions(missing, "recorder reads aero/command")) << joined(missing);
  EXPECT_FALSE(mentions(missing, "estimator writes aero/state")) << joined(missing);
  EXPECT_FALSE(mentions(missing, "controller/cascade")) << joined(missing);
  EXPECT_TRUE(mentions(missing, "controller/lqr writes aero/command")) << joined(missing);
}

// What a process with no peer on a link says it waits for (peer_reporter.h).
TEST(StartBarrier, CounterpartsAreTheOtherEndsOfALink) {
  using V = std::vector<std::string>;
  EXPECT_EQ(plan::counterparts("aero/state", false), V{"the estimator"});
  EXPECT_EQ(plan::counterparts("aero/sensors", false), V{"the plant"});
  EXPECT_EQ(plan::counterparts("aero/command", true), (V{"the plant", "the recorder"}));
  EXPECT_EQ(plan::counterparts("aero/command", false), V{"a controller"});
  const V state_readers = plan::counterparts("aero/state", true);
  EXPECT_EQ(state_readers.size(), 2u);
  EXPECT_NE(std::find(state_readers.begin(), state_readers.end(), "a controller"),
            state_readers.end());
  EXPECT_TRUE(plan::counterparts("aero/nothing", false).empty());
}

}  // namespace
}  // namespace aero::loop
