// aero_estimate: the state estimator offline, over a recorded CSV (the same code the
// estimator service runs), and the comparison of the estimators over Test 1.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/estimator_loader.h"
#include "aero/config/text_proto.h"
#include "aero/studies/offline.h"
#include "aero/studies/study.h"
#include "aero/util/rig_data.h"

using namespace aero;

namespace {

void print_errors_table(const char* title, const EstimatorStudy& s, bool shadow) {
  std::printf("\n%s\n\n", title);
  std::printf(
      "| estimator | pitch RMS [mrad] | pitch max [mrad] | yaw RMS [mrad] | yaw max [mrad] "
      "| pitch rate RMS [rad/s] | pitch rate max [rad/s] | yaw rate RMS [rad/s] "
      "| yaw rate max [rad/s] |%s\n",
      shadow ? "" : " PI (Eq. 159) |");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|%s\n", shadow ? "" : "---:|");
  for (const auto& row : s.rows) {
    const StateErrors& e = shadow ? row.shadow : row.closed_loop;
    std::printf(
        "| %s | %.3f | %.3f | %.3f | %.3f | %.4f | %.4f | %.4f | %.4f |", row.estimator.c_str(),
        1e3 * e.component[kPitch].rms, 1e3 * e.component[kPitch].max_abs,
        1e3 * e.component[kYaw].rms, 1e3 * e.component[kYaw].max_abs, e.component[kPitchRate].rms,
        e.component[kPitchRate].max_abs, e.component[kYawRate].rms, e.component[kYawRate].max_abs);
    if (!shadow) std::printf(" %.4f |", row.performance_index);
    std::printf("\n");
  }
}

int evaluate(const EstimatorStudySpec& spec) {
  std::fprintf(stderr, "aero_estimate: %zu closed-loop runs of %s (plant %s, sensors %s)...\n",
               spec.estimators.size() + 1, spec.scenario.c_str(), spec.plant.c_str(),
               spec.sensors.c_str());
  const EstimatorStudy s = run_estimator_study(spec);
  std::printf("Scenario %s, plant %s, sensors %s, controller %s, %llu steps.\n",
              spec.scenario.c_str(), spec.plant.c_str(), spec.sensors.c_str(),
              spec.controller.c_str(), static_cast<unsigned long long>(s.steps));
  std::printf("One encoder count: pitch %.3f mrad, yaw %.3f mrad. PI with ideal sensors: %.4f\n",
              1e3 * s.pitch_step_rad, 1e3 * s.yaw_step_rad, s.ideal_performance_index);
  print_errors_table("Closed loop: the controller acts on each estimator's output.", s, false);
  print_errors_table("Shadow: every estimator on the readings of the kalman run.", s, true);
  double fd = 0.0, kf = 0.0;
  for (const auto& row : s.rows) {
    const double r =
        std::hypot(row.shadow.component[kPitchRate].rms, row.shadow.component[kYawRate].rms);
    if (row.estimator == "finite_difference") fd = r;
    if (row.estimator == spec.reference) kf = r;
  }
  if (fd > 0.0)
    std::printf("\nRate RMS (shadow, both axes) kalman / finite difference: %.4f\n", kf / fd);
  std::printf("Gyro bias, kalman: max relative error after %.0f s: x %.2f%%, y %.2f%%, z %.2f%%\n",
              spec.bias_after_s, 100 * s.bias_relative_error_max.x(),
              100 * s.bias_relative_error_max.y(), 100 * s.bias_relative_error_max.z());
  std::printf("  at the end: true (%.5f, %.5f, %.5f), estimate (%.5f, %.5f, %.5f) rad/s\n",
              s.bias_true_end.x(), s.bias_true_end.y(), s.bias_true_end.z(),
              s.bias_estimate_end.x(), s.bias_estimate_end.y(), s.bias_estimate_end.z());
  return 0;
}

int offline(const std::string& input, const std::string& out, const std::string& name,
            const std::string& dir) {
  auto estimator = make_estimator(name, dir);
  const CsvTable table = read_csv(input);
  // Rows out of order are the estimator's to skip and count, as it does live.
  check_rig_data(table, {/*time_increasing=*/false});
  const OfflineResult r = run_offline(table, *estimator);
  write_estimates_csv(out, r.estimates);
  const EstimatorCounters& c = r.counters;
  std::fprintf(stderr,
               "aero_estimate: %zu rows, %zu estimates (%s%s) -> %s; skipped: %llu duplicate, "
               "%llu out of order; %llu gaps\n",
               r.rows, r.estimates.size(), estimator->name().c_str(),
               r.has_gyro ? ", with gyro" : ", no gyro columns: encoder-only", out.c_str(),
               static_cast<unsigned long long>(c.duplicates),
               static_cast<unsigned long long>(c.out_of_order),
               static_cast<unsigned long long>(c.gaps));
  return r.estimates.empty() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_estimate",
      "aero_estimate --input FILE.csv --out FILE.csv [--estimator NAME|FILE.pbtxt]\n"
      "aero_estimate --evaluate [--scenario NAME] [--plant NAME] [--sensors NAME] [--controller "
      "NAME] [--seed N] [--estimators A,B,..] [--reference NAME]\n\n"
      "Offline: runs a state estimator over a recorded CSV with columns t,v0,v1,pitch,yaw [s, V, "
      "rad] and optionally pitch_rate,yaw_rate [rad/s] (or gyro_x,gyro_y,gyro_z, body frame); "
      "writes t,pitch,yaw,pitch_rate,yaw_rate,quality. Without gyro columns a Kalman filter runs "
      "encoder-only.\n\n"
      "Evaluate: closed-loop runs with each estimator (passthrough, kalman, kalman_encoder_only, "
      "finite_difference) against the simulator's truth; prints RMS and max errors of angles and "
      "rates (Markdown), the performance index and the gyro bias error.",
      {
          {"--input", "FILE", "", "offline: the recorded CSV"},
          {"--out", "FILE", "", "offline: the estimates CSV to write"},
          {"--estimator", "NAME", "kalman",
           "offline: the configs' estimators/NAME.pbtxt or a path"},
          {"--evaluate", "", "", "the closed-loop comparison instead"},
          {"--scenario", "NAME", "test1", "evaluate: the configs' scenarios/NAME.pbtxt"},
          {"--plant", "NAME", "nonlinear", "evaluate: the configs' plant/NAME.pbtxt"},
          {"--sensors", "NAME", "aero", "evaluate: the configs' sensors/NAME.pbtxt or a path"},
          {"--controller", "NAME", "cascade", "evaluate: the configs' controllers/NAME.pbtxt"},
          {"--seed", "N", "", "evaluate: sensor noise seed (default: the sensor file's)"},
          {"--estimators", "LIST", "",
           "evaluate: comma-separated names or files (default: the four above)"},
          {"--reference", "NAME", "kalman",
           "evaluate: the Kalman estimator of the list whose run the shadow comparison replays and "
           "whose gyro bias is judged"},
          cli::config_dir_option(),
      });
  const bool eval = args.flag("--evaluate");
  const std::string& input = args.get("--input");
  const std::string& out = args.get("--out");
  if (!eval && (input.empty() || out.empty())) args.fail("--input and --out are required");
  EstimatorStudySpec spec;
  spec.scenario = "scenarios/" + args.get("--scenario") + ".pbtxt";
  spec.plant = "plant/" + args.get("--plant") + ".pbtxt";
  spec.sensors = args.get("--sensors");
  spec.controller = "controllers/" + args.get("--controller") + ".pbtxt";
  if (args.given("--estimators")) {
    spec.estimators = args.list("--estimators");
    if (spec.estimators.empty()) args.fail("--estimators needs at least one name");
  }
  spec.reference = args.get("--reference");
  if (args.given("--seed")) spec.seed = static_cast<std::uint64_t>(args.integer("--seed", 0));
  const std::string dir = cli::config_dir(args);
  spec.config_dir = dir;
  const std::string& estimator = args.get("--estimator");
  try {
    return eval ? evaluate(spec) : offline(input, out, estimator, dir);
  } catch (const std::exception& e) {
    std::cerr << "aero_estimate: " << e.what() << "\n";
    return 1;
  }
}
