// aero_predict: any plant model on any record, free run or k-step ahead (issue 14), so
// anyone can score a model on their own data (docs/SYSID.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/sysid/record.h"
#include "aero/sysid/simulate.h"
#include "aero/sysid/statistics.h"
#include "aero/util/csv.h"

using namespace aero;
using namespace aero::sysid;

namespace {

const char* const kUsage =
    "usage: aero_predict --model M.pbtxt --input CSV --out CSV [--horizon S]\n\n"
    "Runs a plant model (any PlantConfig with its parts: deploy/config/plant/*.pbtxt or what\n"
    "tools/aero sysid wrote) with the record's inputs and writes\n"
    "t,pitch_pred,yaw_pred (rad). Without --horizon: one free run from the first readings at\n"
    "rest. With --horizon S: each row is predicted S seconds ahead from the state measured\n"
    "then (angles and their Savitzky-Golay rates; the model's own state where not logged);\n"
    "the first S seconds are the free run. Prints the NRMSE of each logged axis (n/a when\n"
    "the axis is not logged).\n\n"
    "  --model M.pbtxt   deploy/config/plant/*.pbtxt or DIR/model.pbtxt of tools/aero sysid\n"
    "  --input CSV       t,v0,v1 and any of pitch,yaw,... (tools/aero sysid --help)\n"
    "  --out CSV         predictions to write (never the input)\n"
    "  --horizon S       k-step prediction S seconds ahead (default: free run)\n"
    "exit: 0 done, 1 failure (bad data, unreadable file), 2 bad usage\n";

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr, "aero_predict: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string model_path, input, out;
  double horizon_s = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a != "--model" && a != "--input" && a != "--out" && a != "--horizon")
      usage_error("unknown option " + a);
    if (i + 1 >= argc) usage_error(a + " needs a value");
    const std::string v = argv[++i];
    if (a == "--model") model_path = v;
    if (a == "--input") input = v;
    if (a == "--out") out = v;
    if (a == "--horizon") {
      char* end = nullptr;
      horizon_s = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(horizon_s > 0.0))
        usage_error("--horizon needs a number of seconds > 0, not '" + v + "'");
    }
  }
  if (model_path.empty() || input.empty() || out.empty())
    usage_error("--model, --input and --out are required");
  try {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(out) && fs::equivalent(out, input, ec))
      throw std::runtime_error(out + " is the input: refusing to write over it");
    const Record r = load_record(input);
    if (!r.has_inputs()) throw std::runtime_error(input + ": needs v0 and v1 columns");
    const config::LoadedPlant plant = config::load_plant(model_path);
    const PlantModel model = record_model(plant.params, r);
    std::fprintf(
        stderr, "aero_predict: %s on %s (%zu samples), %s\n", model_path.c_str(), input.c_str(),
        r.size(),
        horizon_s > 0.0 ? ("k-step " + std::to_string(horizon_s) + " s").c_str() : "free run");
    const std::vector<ModelState> own = own_states(model, r, r.size());
    std::vector<std::vector<double>> rows(r.size());
    const std::size_t hn = static_cast<std::size_t>(std::lround(horizon_s / r.period_s));
    std::vector<double> pred[2];
    for (std::size_t i = 0; i < r.size(); ++i) {
      Eigen::Vector2d y(own[i][kPitch], own[i][kYaw]);
      if (hn > 0 && i >= hn) {
        const Trajectory t =
            simulate(model, r, i - hn, i + 1, measured_state(r, i - hn, own[i - hn]));
        y = Eigen::Vector2d(t.pitch.back(), t.yaw.back());
      }
      if (hn > 0 && i % 5000 == 0 && i > 0)
        std::fprintf(stderr, "aero_predict: %zu / %zu\n", i, r.size());
      rows[i] = {r.t_s[i], y[0], y[1]};
      pred[0].push_back(y[0]);
      pred[1].push_back(y[1]);
    }
    write_csv(out, {"t", "pitch_pred", "yaw_pred"}, rows);
    for (int a = 0; a < 2; ++a) {
      const char* name = a == 0 ? "pitch" : "yaw";
      if (!r.has_angle(a)) {
        std::printf("%s NRMSE n/a (not logged)\n", name);
        continue;
      }
      const std::vector<double> y(r.angle(a).begin() + hn, r.angle(a).end());
      const std::vector<double> h(pred[a].begin() + hn, pred[a].end());
      std::printf("%s NRMSE %.4f (%s, over %.2f-%.2f s)\n", name, nrmse(y, h),
                  hn > 0 ? "k-step" : "free run", r.t_s[hn], r.t_s.back());
    }
    std::printf("wrote %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aero_predict: %s\n", e.what());
    return 1;
  }
  return 0;
}
