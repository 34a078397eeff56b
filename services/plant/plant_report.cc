// What the plant says of its run at the end: the loop's latency (and latency.json) and, in real
// time, its holds, auto-returns and second writers.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "aero/config/bench.pb.h"
#include "aero/report/json.h"
#include "plant_node.h"

namespace aero::plant {
namespace {

// One field of the report per hop, found by the hop's name: the names are said once, in
// loop::HopBudget::kHops.
report::HopBudgetReport hop_report(const loop::HopBudget& hops) {
  report::HopBudgetReport out;
  out.set_periods(hops.periods());
  const auto* reflection = out.GetReflection();
  for (std::size_t i = 0; i < loop::HopBudget::kHops.size(); ++i) {
    const auto* field = out.GetDescriptor()->FindFieldByName(loop::HopBudget::kHops[i]);
    if (!field) throw std::logic_error(std::string("no hop ") + loop::HopBudget::kHops[i]);
    auto* hop = static_cast<report::HopPercentiles*>(reflection->MutableMessage(&out, field));
    hop->set_p50_us(hops.percentile_us(i, 0.5));
    hop->set_p99_us(hops.percentile_us(i, 0.99));
  }
  return out;
}

}  // namespace

void PlantNode::write_latency_report() const {
  if (latency_ns_.empty()) return;
  std::vector<std::int64_t> v = latency_ns_;
  std::sort(v.begin(), v.end());
  const auto pct = [&](double p) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))] * 1e-3;
  };
  spdlog::info(
      "loop latency sensors->command: p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us over "
      "{} periods; {} overruns",
      pct(0.5), pct(0.99), v.back() * 1e-3, v.size(), overruns_);
  if (hops_.periods() > 0) spdlog::info("per hop (p50 / p99): {}", hops_.line());
  if (config_.latency_out.empty()) return;
  // `periods`: those the one in charge answered within their window, of `run_periods`.
  report::LoopLatency latency;
  latency.set_periods(v.size());
  latency.set_run_periods(config_.steps);
  latency.set_p50_us(pct(0.5));
  latency.set_p99_us(pct(0.99));
  latency.set_max_us(v.back() * 1e-3);
  latency.set_overruns(overruns_);
  latency.set_missed_steps(missed_steps_);
  *latency.mutable_hops_us() = hop_report(hops_);
  try {
    report::write_json(config_.latency_out, latency);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

void PlantNode::log_realtime_report() const {
  const double period_ms = config_.timing.period_ns * 1e-6;
  spdlog::info(
      "real time: {} holds of the last applied command (longest {} periods, {:.1f} ms; limit "
      "{:.1f} ms), {} auto-returns, {} failovers",
      arbiter_.holds(), arbiter_.longest_hold_periods(),
      arbiter_.longest_hold_periods() * period_ms, config_.hold_limit_s * 1e3,
      arbiter_.auto_returns(), arbiter_.failovers());
  for (const auto& [who, n] : writers_.ignored()) {
    spdlog::warn("ignored {} commands for '{}' from a second writer ({})", n, who.first,
                 loop::writer_hex(who.second));
  }
}

}  // namespace aero::plant
