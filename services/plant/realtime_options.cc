#include "realtime_options.h"

#include "aero/loop/arbiter.h"
#include "aero/loop/hold_limit.h"

namespace aero::plant {

std::string read_realtime_options(const service::Args& args, PlantNodeConfig& cfg) {
  cfg.hold_limit_s = args.number("--hold-limit", 0.0, 60000.0) * 1e-3;
  const std::string why = loop::hold_limit_error(cfg.hold_limit_s, cfg.timing.period_ns * 1e-9);
  if (!why.empty()) return "--hold-limit: " + why;
  cfg.auto_return = !args.flag("--no-auto-return");
  // Two answers in a row is what makes a hand-over bumpless (arbiter.h); more is the margin.
  cfg.auto_return_periods = static_cast<std::uint64_t>(
      args.integer("--auto-return-periods", loop::Arbiter::kWarmPeriods, 100000));
  return {};
}

}  // namespace aero::plant
