// aero_predict: any plant model on any record, free run or k-step ahead, so anyone can score a
// model on their own data (docs/SYSID.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/sysid/record.h"
#include "aero/sysid/simulate.h"
#include "aero/sysid/statistics.h"
#include "aero/util/csv.h"

using namespace aero;
using namespace aero::sysid;

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_predict",
      "Runs a plant model (any PlantConfig with its parts: the configs' plant/*.pbtxt or what "
      "tools/aero sysid wrote) with the record's inputs and writes t,pitch_pred,yaw_pred (rad). "
      "Without --horizon: one free run from the first readings at rest. With --horizon S: each "
      "row is predicted S seconds ahead from the state measured then (angles and their "
      "Savitzky-Golay rates; the model's own state where not logged); the first S seconds are "
      "the free run. Prints the NRMSE of each logged axis (n/a when the axis is not logged).",
      {
          {"--model", "M.pbtxt", "",
           "the configs' plant/*.pbtxt or DIR/model.pbtxt of tools/aero sysid; required"},
          {"--input", "CSV", "",
           "t,v0,v1 and any of pitch,yaw,... (tools/aero sysid --help); required"},
          {"--out", "CSV", "", "predictions to write (never the input); required"},
          {"--horizon", "S", "", "k-step prediction S seconds ahead (default: free run)"},
      },
      {}, "exit: 0 done, 1 failure (bad data, unreadable file), 2 bad usage");
  const std::string& model_path = args.get("--model");
  const std::string& input = args.get("--input");
  const std::string& out = args.get("--out");
  if (model_path.empty() || input.empty() || out.empty()) {
    args.fail("--model, --input and --out are required");
  }
  const double horizon_s = args.given("--horizon") ? args.number("--horizon", 1e-6, 3600.0) : 0.0;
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
