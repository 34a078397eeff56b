// aero_bench_core: in-process benchmarks of the core for `tools/aero bench`. Measures, on one
// nonlinear Test 1 run per controller, the compute time of step() (steady clock around each call:
// p50, p99, max), the MPC's QP iterations per MPC sample, the estimators' update() time on the AERO
// sensor stream, and the whole system identification (CSV read, identification, report) of a
// generated closed-loop log.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/bench.pb.h"
#include "aero/config/controller_loader.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/plant_loader.h"
#include "aero/config/scenario_loader.h"
#include "aero/config/sensor_loader.h"
#include "aero/control/mpc.h"
#include "aero/estimation/estimator.h"
#include "aero/estimation/sensor_model.h"
#include "aero/model/parts.h"
#include "aero/report/json.h"
#include "aero/sim/closed_loop.h"
#include "aero/studies/evaluation.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"
#include "aero/util/csv.h"

namespace {

using namespace aero;
using Clock = std::chrono::steady_clock;

struct Stats {
  double p50 = NAN, p99 = NAN, max = NAN, mean = NAN;
  std::size_t samples = 0;
};

// Nearest-rank percentiles.
Stats stats(std::vector<double> v) {
  Stats s;
  s.samples = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto rank = [&](double p) {
    const auto i = static_cast<std::size_t>(std::ceil(p * v.size()));
    return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
  };
  s.p50 = rank(0.50);
  s.p99 = rank(0.99);
  s.max = v.back();
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  return s;
}

std::string num(double v, int digits = 3) {
  if (!std::isfinite(v)) return "null";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

aero::report::TimingStats timing(const Stats& s) {
  aero::report::TimingStats out;
  out.set_p50(s.p50);
  out.set_p99(s.p99);
  out.set_max(s.max);
  out.set_mean(s.mean);
  out.set_samples(s.samples);
  return out;
}

// Times every step() of the wrapped controller; for the MPC also records, in the periods it
// sampled (its next sample time moved), the QP iterations and that step's time.
class TimedController final : public Controller {
 public:
  TimedController(Controller& inner, std::size_t steps) : inner_(inner) {
    step_us_.reserve(steps);
    mpc_ = dynamic_cast<MpcController*>(&inner);
    if (mpc_) {
      sample_us_.reserve(steps);
      qp_iterations_.reserve(steps);
    }
  }
  ControlOutput step(const ControlInput& in) override {
    const double next_before = mpc_ ? mpc_->state().next_sample_s : 0.0;
    const auto t0 = Clock::now();
    const ControlOutput out = inner_.step(in);
    const auto t1 = Clock::now();
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    step_us_.push_back(us);
    if (mpc_ && mpc_->state().next_sample_s != next_before) {
      sample_us_.push_back(us);
      qp_iterations_.push_back(mpc_->last_qp_iterations());
    }
    return out;
  }
  void reset() override { inner_.reset(); }
  std::string algorithm() const override { return inner_.algorithm(); }

  std::vector<double> step_us_, sample_us_, qp_iterations_;

 private:
  Controller& inner_;
  MpcController* mpc_ = nullptr;
};

// CPU time of this process (all threads) [s].
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double load_average() {  // NaN (null) where /proc/loadavg cannot be read
  std::ifstream f("/proc/loadavg");
  double one = NAN;
  f >> one;
  return f ? one : NAN;
}

// The machine (the benchmark's context) and what a clock read costs (in every timing).
void bench_clock(aero::report::BenchCore& js) {
  js.mutable_machine()->set_nproc(std::thread::hardware_concurrency());
  js.mutable_machine()->set_load_average_1min(load_average());
  {
    std::vector<double> us(100000);
    for (double& v : us) {
      const auto t0 = Clock::now();
      v = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    }
    *js.mutable_clock_overhead_us() = timing(stats(us));
  }
}

// One controller over `scenario` on `on`, every step() timed; `more` sees the timings.
template <class More>
Stats timed_run(const std::string& config_dir, const Scenario& test1, const std::string& name,
                const PlantSimulator& on, const std::string& case_name, const More& more) {
  std::cerr << "aero_bench_core: " << name << " over " << case_name << " ... " << std::flush;
  auto controller = make_controller(
      load_controller_config(config_dir + "/controllers/" + name + ".pbtxt"), config_dir);
  TimedController timed(*controller, test1.steps());
  IdealSensors sensors;
  PassthroughEstimator estimator;
  const ClosedLoopResult r = run_closed_loop(test1, on, sensors, estimator, timed);
  const Stats s = stats(timed.step_us_);
  std::cerr << "step p50 " << num(s.p50) << " us, p99 " << num(s.p99) << " us, max " << num(s.max)
            << " us (PI " << num(r.performance_index) << ")\n";
  more(timed);
  return s;
}

// The four controllers over nonlinear Test 1; the MPC's samples and QP iterations apart.
void bench_controllers(aero::report::BenchCore& js, const std::string& config_dir,
                       const PlantSimulator& sim, const Scenario& test1) {
  const std::vector<std::string> names = {"cascade", "lqr", "mpc", "mrac"};
  for (std::size_t n = 0; n < names.size(); ++n) {
    const Stats s =
        timed_run(config_dir, test1, names[n], sim, "Test 1", [&](const TimedController& timed) {
          if (timed.qp_iterations_.empty()) return;
          const Stats q = stats(timed.qp_iterations_);
          *js.mutable_mpc_sample_step_us() = timing(stats(timed.sample_us_));
          *js.mutable_mpc_qp_iterations() = timing(q);
          std::cerr << "aero_bench_core: mpc QP iterations p50 " << num(q.p50, 0) << ", p99 "
                    << num(q.p99, 0) << ", max " << num(q.max, 0) << " over " << q.samples
                    << " MPC samples\n";
        });
    (*js.mutable_controller_step_us())[names[n]] = timing(s);
  }
}

// The self-tuning controllers where they re-tune: linear Test 2 (both slots, the RLS, and the
// periods that copy a slot or install a design), beside the fixed designs.
void bench_self_tuning(aero::report::BenchCore& js, const std::string& config_dir,
                       const Scenario& test1) {
  const auto damaged = config::load_plant(config_dir + "/plant/linear_damaged.pbtxt");
  const PlantSimulator dsim(damaged.model, test1.period_s);
  const std::vector<std::string> tuned = {"lqr", "lqr_self_tuning", "mpc", "mpc_self_tuning"};
  for (std::size_t n = 0; n < tuned.size(); ++n) {
    const Stats s = timed_run(config_dir, test1, tuned[n], dsim, "linear Test 2",
                              [](const TimedController&) {});
    (*js.mutable_controller_step_us_linear_test2())[tuned[n]] = timing(s);
  }
}

// The estimators on the AERO sensor stream.
void bench_estimators(aero::report::BenchCore& js, const std::string& config_dir) {
  const auto sensors =
      config::load_sensors(config::resolve_config_path("aero", config_dir, "sensors"));
  const std::vector<SensorReading> readings = bench_readings(40000, sensors.config);
  js.set_estimator_sensors("aero");
  const std::vector<std::string> estimators = {"passthrough", "kalman"};
  for (std::size_t e = 0; e < estimators.size(); ++e) {
    auto estimator = make_estimator(estimators[e], config_dir);
    std::vector<double> us;
    us.reserve(readings.size());
    for (const SensorReading& r : readings) {
      const auto t0 = Clock::now();
      const Estimate est = estimator->update(r);
      us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      if (!est.valid) throw std::runtime_error(estimators[e] + " rejected a bench reading");
    }
    const Stats s = stats(us);
    std::cerr << "aero_bench_core: " << estimators[e] << " update p50 " << num(s.p50) << " us, p99 "
              << num(s.p99) << " us, max " << num(s.max) << " us\n";
    (*js.mutable_estimator_update_us())[estimators[e]] = timing(s);
  }
}

// Reading, identifying and writing the report, timed in wall and in CPU (the fit's Jacobian
// uses both cores; CPU is what the target is about).
void analyse(const std::string& config_dir, const std::filesystem::path& dir,
             const sysid::ExperimentConfig& exp, const std::string& name,
             std::vector<sysid::Record> records, const std::string& declared_name,
             aero::report::SysidTiming* into, double target_cpu_s) {
  std::cerr << "aero_bench_core: identifying " << records.front().size()
            << " samples (declared: " << declared_name << ") ...\n";
  const auto t0 = Clock::now();
  const double cpu0 = process_cpu_s();
  const auto declared = config::load_plant(
      config_dir + (declared_name == "linear" ? "/plant/quanser.pbtxt" : "/plant/nonlinear.pbtxt"));
  sysid::SysidOptions so;
  so.leave_one_out = false;
  const sysid::SysidResult result = sysid::identify(records, declared.params, declared_name, so);
  sysid::ReportOptions report;
  report.plots = false;  // gnuplot's time is not ours
  sysid::write_report(result, records, (dir / name).string(), "bench", report);
  const double wall_s = seconds_since(t0), cpu_s = process_cpu_s() - cpu0;
  std::cerr << "aero_bench_core: " << name << " " << num(wall_s, 2) << " s wall, " << num(cpu_s, 2)
            << " s CPU, " << result.parts.size() << " parts added\n";
  into->set_log_duration_s(exp.duration_s);
  into->set_rate_hz(1.0 / exp.period_s);
  into->set_samples(static_cast<std::uint32_t>(records.front().size()));
  into->set_declared(declared_name);
  into->set_search(result.search);
  into->set_parts_added(static_cast<std::uint32_t>(result.parts.size()));
  into->set_analysis_s(wall_s);
  into->set_analysis_cpu_s(cpu_s);
  into->set_target_cpu_s(target_cpu_s);
  into->set_plots(report.plots);
}

// The whole identification of a generated closed-loop log and of an open-loop record.
void bench_sysid(aero::report::BenchCore& js, const std::string& config_dir,
                 const config::LoadedPlant& plant, double sysid_duration_s) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("aero_bench_sysid_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  struct Cleanup {
    std::filesystem::path p;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(p, ec);
    }
  } cleanup{dir};
  sysid::ExperimentConfig exp;
  exp.duration_s = sysid_duration_s;
  exp.period_s = 0.002;
  std::cerr << "aero_bench_core: simulating a " << num(exp.duration_s, 0)
            << " s closed-loop identification experiment at 500 Hz (cascade on the "
               "nonlinear model) ...\n";
  const auto t_gen = Clock::now();
  auto cascade = make_controller(load_controller_config(config_dir + "/controllers/cascade.pbtxt"),
                                 config_dir);
  const sysid::Record d = sysid::closed_loop_record(plant.params, *cascade, exp);
  std::vector<std::vector<double>> rows(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    rows[i] = {d.t_s[i], d.v0_v[i], d.v1_v[i], d.pitch_rad[i], d.yaw_rad[i]};
  }
  const std::string csv = (dir / "experiment.csv").string();
  write_csv(csv, {"t", "v0", "v1", "pitch", "yaw"}, rows);
  const double generate_s = seconds_since(t_gen);
  js.set_sysid_generate_s(generate_s);
  analyse(config_dir, dir, exp, "closed_loop", {sysid::load_record(csv)}, "linear",
          js.mutable_sysid(), 0.0);
  // A 120 s open-loop record like the AERO's own: the thesis model with rotor reaction on
  // both motors, 2048/4096-count encoders, declared nonlinear.
  PlantParams truth = plant.params;
  for (int m = 0; m < 2; ++m) {
    set_part(truth, "motor_lag", m, {{"time_constant_s", 0.1}});
    set_part(truth, "rotor_reaction", m, {{"inertia_kg_m2", 2e-5}});
  }
  sysid::OpenLoopConfig oc;
  oc.duration_s = sysid_duration_s;
  analyse(config_dir, dir, exp, "open_loop", {sysid::open_loop_record(truth, oc)}, "nonlinear",
          js.mutable_sysid_open_loop(), 10.0);
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_bench_core",
      "In-process benchmarks of the core, written as JSON (units in the key names):\n"
      "  controller_step_us   step() of cascade, lqr, mpc, mrac over nonlinear Test 1 (p50/p99/max "
      "over all 40000 periods of one run)\n"
      "  controller_step_us_linear_test2  lqr, mpc and their self-tuning versions on linear Test "
      "2, where the self-tuning ones re-design and promote\n"
      "  mpc_sample_step_us   the MPC's step() in the periods it solves its QP\n"
      "  mpc_qp_iterations    active-set iterations per MPC sample\n"
      "  estimator_update_us  update() of passthrough and kalman on 'aero' sensor readings\n"
      "  sysid                the whole identification of a generated closed-loop log (--sysid-"
      "duration at 500 Hz; declared linear): CSV read + identify + report, wall and CPU time\n"
      "  sysid_open_loop      the same of a 120 s open-loop record (declared nonlinear; target: < "
      "10 s of CPU)\n"
      "  machine              nproc and load average at the start (the machine is shared)\n"
      "  clock_overhead_us    two back-to-back steady_clock reads: included in every timing",
      {
          {"--out", "FILE.json", "", "where the JSON goes; required"},
          {"--no-sysid", "", "", "leave the sysid measurement out (a few seconds)"},
          {"--sysid-duration", "S", "120", "the generated closed-loop log's length"},
          cli::config_dir_option(),
      });
  const std::string& out = args.get("--out");
  if (out.empty()) args.fail("--out FILE.json is required");
  const bool sysid_on = !args.flag("--no-sysid");
  const double sysid_duration_s = args.number("--sysid-duration", 10.0, 3600.0);
  const std::string config_dir = cli::config_dir(args);

  aero::report::BenchCore js;
  try {
    bench_clock(js);
    const auto plant = config::load_plant(config_dir + "/plant/nonlinear.pbtxt");
    const Scenario test1 = config::load_scenario(config_dir + "/scenarios/test1.pbtxt");
    const PlantSimulator sim(plant.model, test1.period_s);
    js.mutable_scenario()->set_name(test1.name);
    js.mutable_scenario()->set_plant("nonlinear");
    js.mutable_scenario()->set_steps(static_cast<std::uint32_t>(test1.steps()));
    js.mutable_scenario()->set_period_s(test1.period_s);
    bench_controllers(js, config_dir, sim, test1);
    bench_self_tuning(js, config_dir, test1);
    bench_estimators(js, config_dir);
    if (sysid_on) bench_sysid(js, config_dir, plant, sysid_duration_s);
  } catch (const std::exception& e) {
    std::cerr << "aero_bench_core: " << e.what() << "\n";
    return 1;
  }
  try {
    aero::report::write_json(out, js);
  } catch (const std::exception& e) {
    std::cerr << "aero_bench_core: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "aero_bench_core: wrote " << out << "\n";
  return 0;
}
