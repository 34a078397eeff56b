// The pieces under the identification (issue 6): input checks that name the row, the
// derivative filter, the statistics against tabulated values, the identified model and its
// file, the report, and too little excitation reported rather than hidden.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "aero/config/plant_loader.h"
#include "aero/config/text_proto.h"
#include "aero/model/integrator.h"
#include "aero/sysid/dataset.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"
#include "aero/sysid/statistics.h"

namespace aero::sysid {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("sysid_test_" + name)).string();
}

// A 500 Hz CSV of n rows; `edit(i, t)` may change row i's time.
std::string write_csv_file(const std::string& name, int n, const std::string& header,
                           const std::function<std::string(int, double)>& row) {
  const std::string path = temp_path(name);
  std::ofstream f(path);
  f << header << "\n";
  for (int i = 0; i < n; ++i) f << row(i, 0.002 * i) << "\n";
  return path;
}

std::string plain_row(int i, double t) {
  (void)i;
  return std::to_string(t) + ",1,2," + std::to_string(0.1 * std::sin(t)) + ",0.5";
}

std::string load_error(const std::string& path, double resample_hz = 0.0) {
  LoadOptions o;
  o.resample_hz = resample_hz;
  try {
    load_id_csv(path, o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(SysidData, MissingColumnIsNamed) {
  const auto p = write_csv_file("missing.csv", 300, "t,v0,v1,pitch",
                                [](int, double t) { return std::to_string(t) + ",1,2,0.1"; });
  EXPECT_NE(load_error(p).find("missing column 'yaw'"), std::string::npos) << load_error(p);
}

TEST(SysidData, NonMonotonicTimeNamesTheRow) {
  const auto p = write_csv_file("backwards.csv", 300, "t,v0,v1,pitch,yaw", [](int i, double t) {
    return plain_row(i, i == 100 ? t - 0.01 : t);
  });
  const std::string e = load_error(p);
  // Data row 100 is file row 102 (the header is row 1).
  EXPECT_NE(e.find(":102: time is not increasing"), std::string::npos) << e;
  EXPECT_NE(load_error(p, 500.0).find(":102: time is not increasing"), std::string::npos);
}

TEST(SysidData, NanNamesTheRowAndColumn) {
  const auto p = write_csv_file("nan.csv", 300, "t,v0,v1,pitch,yaw", [](int i, double t) {
    return i == 40 ? std::to_string(t) + ",1,2,nan,0.5" : plain_row(i, t);
  });
  const std::string e = load_error(p);
  EXPECT_NE(e.find(":42:"), std::string::npos) << e;
  EXPECT_NE(e.find("'pitch'"), std::string::npos) << e;
}

TEST(SysidData, GapAndOtherRateNameTheRowUnlessResampled) {
  const auto gap = write_csv_file("gap.csv", 300, "t,v0,v1,pitch,yaw", [](int i, double t) {
    return plain_row(i, i >= 150 ? t + 0.05 : t);
  });
  const std::string e = load_error(gap);
  EXPECT_NE(e.find(":152: gap of"), std::string::npos) << e;
  const auto rate = write_csv_file("rate.csv", 300, "t,v0,v1,pitch,yaw", [](int i, double) {
    // 500 Hz, then 1 kHz from data row 200 on.
    const double t = i < 200 ? 0.002 * i : 0.398 + 0.001 * (i - 199);
    return plain_row(i, t);
  });
  const std::string r = load_error(rate);
  EXPECT_NE(r.find(":202: period"), std::string::npos) << r;
  EXPECT_NE(r.find("differs from the median"), std::string::npos) << r;
  LoadOptions o;
  o.resample_hz = 500.0;
  const IdData d = load_id_csv(rate, o);
  EXPECT_DOUBLE_EQ(d.period_s, 0.002);
  EXPECT_NEAR(d.t_s.back(), 0.398 + 0.001 * 100, 0.002);
  ASSERT_EQ(d.notes.size(), 1u);
  // Angles interpolate linearly: sin at a resampled instant.
  EXPECT_NEAR(d.pitch_rad[210], 0.1 * std::sin(d.t_s[210]), 1e-5);
}

TEST(SysidFilter, AccelerationKernelIsTheSavitzkyGolaySecondDerivative) {
  const int m = 20;
  const std::vector<double> g = sg_acceleration_kernel(m);
  double sum = 0.0;
  for (double v : g) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR(g.front(), 0.0, 1e-12);  // support 2m−1: the window of Δ²
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const double T = 0.002;
  std::vector<double> y(200), d2(200, 0.0);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = 0.3 * std::pow(i * T, 3) + 0.01 * n(rng);
  for (std::size_t i = 1; i + 1 < y.size(); ++i) d2[i] = (y[i + 1] - 2 * y[i] + y[i - 1]) / (T * T);
  const std::vector<std::size_t> c = {50, 100, 150};
  const SgResult sg = savitzky_golay(y, m, T, c);
  const std::vector<double> via_g = filter_at(d2, g, c);
  for (std::size_t k = 0; k < c.size(); ++k)
    EXPECT_NEAR(via_g[k], sg.d2[k], 1e-6 * std::abs(sg.d2[k]) + 1e-6);
  // On a noise-free cubic the fit is exact: θ̈ = 1.8 t.
  std::vector<double> cubic(200);
  for (std::size_t i = 0; i < cubic.size(); ++i) cubic[i] = 0.3 * std::pow(i * T, 3);
  EXPECT_NEAR(savitzky_golay(cubic, m, T, c).d2[1], 1.8 * 100 * T, 1e-6);
}

TEST(SysidStatistics, TailProbabilitiesMatchTables) {
  EXPECT_NEAR(chi_square_p_value(6.635, 1), 0.01, 1e-4);
  EXPECT_NEAR(chi_square_p_value(18.307, 10), 0.05, 1e-4);
  EXPECT_NEAR(f_test_p_value(4.103, 2, 10), 0.05, 1e-3);
  EXPECT_NEAR(f_test_p_value(6.635, 1, 1e7), 0.01, 1e-4);  // F(1, ∞) = χ²(1)
}

TEST(SysidStatistics, WhitenessSeparatesWhiteFromCorrelated) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> white(1000), ar(1000);
  double prev = 0.0;
  for (std::size_t i = 0; i < white.size(); ++i) {
    white[i] = n(rng);
    prev = 0.5 * prev + n(rng);
    ar[i] = prev;
  }
  const Whiteness w = whiteness_test(white, 25), a = whiteness_test(ar, 25);
  EXPECT_GT(w.ljung_box_p, 0.01);
  EXPECT_LT(a.ljung_box_p, 1e-10);
  EXPECT_NEAR(a.autocorrelation[0], 0.5, 0.08);
  EXPECT_NEAR(w.bound99, 2.576 / std::sqrt(1000.0), 1e-12);
}

IdentifiedParams eq158() {
  const auto lp = config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/linear.pbtxt");
  IdentifiedParams p;
  p.a = *lp.a;
  p.b = *lp.b;
  return p;
}

TEST(SysidModel, CorrectedModelFileLoadsAndSimulatesLikeTheModel) {
  IdentifiedParams p = eq158();
  p.effects = {{"coulomb_friction", "yaw", {{"coulomb_rad_s2", 0.3}}},
               {"dead_zone", "v0", {{"dead_zone_v", 1.5}}},
               {"centrifugal", "pitch", {{"centrifugal_gain", 0.8}}},
               {"motor_lag", "v1", {{"time_constant_s", 0.05}}}};
  const std::string path = temp_path("corrected.pbtxt");
  std::ofstream(path) << plant_pbtxt(p, "identified", "test", true);
  const LoadedIdentified li = load_identified_plant(path);
  ASSERT_EQ(li.params.effects.size(), 4u);
  const IdentifiedModel direct(p);
  const StateVector x(0.3, 1.0, 0.2, 1.5);
  const InputVector u(1.0, 6.0);  // V0 inside the dead zone
  EXPECT_TRUE(li.model->derivative(x, u).isApprox(direct.derivative(x, u), 1e-9));
  // By hand: V0 = 1 V is dead, so θ̈p = −1.45·0.3 − 0.18·0.2 + 0.05·6 − 0.8·1.5²·sin0.3 cos0.3.
  const double pitch_acc =
      -1.45 * 0.3 - 0.18 * 0.2 + 0.05 * 6 - 0.8 * 2.25 * std::sin(0.3) * std::cos(0.3);
  EXPECT_NEAR(direct.derivative(x, u)[kPitchRate], pitch_acc, 1e-12);
  const double yaw_acc = -0.2 * 1.5 + 0.05 * 6 - 0.3 * std::tanh(1.5 / 0.02);
  EXPECT_NEAR(direct.derivative(x, u)[kYawRate], yaw_acc, 1e-12);
  // The project's simulator runs it; the design model file is a plain linear plant.
  PlantSimulator sim(li.model, 2);
  StateVector s = StateVector::Zero();
  for (int k = 0; k < 500; ++k) s = sim.advance(s, InputVector(8.0, 8.0), 0.002);
  EXPECT_GT(s[kPitch], 0.0);
  const std::string design = temp_path("design.pbtxt");
  std::ofstream(design) << plant_pbtxt(p, "identified_linear", "test", false);
  const auto lp = config::load_plant(design);
  ASSERT_TRUE(lp.a.has_value());
  EXPECT_TRUE(lp.a->isApprox(p.a));
  EXPECT_TRUE(lp.b->isApprox(p.b));
}

TEST(SysidModel, BadEffectInAFileNamesTheEntry) {
  const std::string path = temp_path("bad_effect.pbtxt");
  std::ofstream(path) << plant_pbtxt(eq158(), "x", "x", false)
                      << "effects { name: \"centrifugal\" axis: \"yaw\" params { key: "
                         "\"centrifugal_gain\" value: 1 } }\n";
  try {
    load_identified_plant(path);
    FAIL() << "accepted centrifugal on yaw";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("effects[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not apply to axis 'yaw'"), std::string::npos);
  }
}

TEST(SysidModel, ActuatorStageDelaysAndLags) {
  ActuatorStage delay({{"input_delay", "v0", {{"delay_s", 0.006}}}}, 0.002);
  EXPECT_EQ(delay.step(InputVector(1.0, 2.0))[kV0], 0.0);
  EXPECT_EQ(delay.step(InputVector(1.0, 2.0))[kV0], 0.0);
  EXPECT_EQ(delay.step(InputVector(1.0, 2.0))[kV0], 0.0);
  EXPECT_EQ(delay.step(InputVector(1.0, 2.0))[kV0], 1.0);  // three periods later
  ActuatorStage lag({{"motor_lag", "v1", {{"time_constant_s", 0.1}}}}, 0.002);
  InputVector out;
  for (int k = 0; k < 50; ++k) out = lag.step(InputVector(0.0, 1.0));  // one time constant
  EXPECT_NEAR(out[kV1], 1.0 - std::exp(-1.0), 1e-9);
  EXPECT_EQ(out[kV0], 0.0);
}

TEST(SysidReport, TooLittleExcitationIsReported) {
  // Only the pitch motor ever runs: the V1 gains cannot be told from zero.
  IdData d;
  d.source = "pitch motor only";
  d.period_s = 0.002;
  const auto model = std::make_shared<IdentifiedModel>(eq158());
  PlantSimulator sim(model, 2);
  StateVector x = StateVector::Zero();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> level(0.0, 10.0);
  double v0 = 0.0;
  for (int k = 0; k < 15000; ++k) {
    if (k % 1000 == 0) v0 = level(rng);
    d.t_s.push_back(0.002 * k);
    d.v0_v.push_back(v0);
    d.v1_v.push_back(0.0);
    d.pitch_rad.push_back(std::round(x[kPitch] * 2048 / (2 * kPi)) * 2 * kPi / 2048);
    d.yaw_rad.push_back(std::round(x[kYaw] * 4096 / (2 * kPi)) * 2 * kPi / 4096);
    x = sim.advance(x, InputVector(v0, 0.0), 0.002);
  }
  SysidOptions o;
  o.output_error = false;
  const SysidResult r = identify(d, DeclaredModel{}, o);
  int flagged = 0;
  for (const auto& p : r.baseline_params) {
    if (p.name == "b_py" || p.name == "b_yy") {
      EXPECT_FALSE(p.identifiable) << p.name << " ci " << p.ci95;
      ++flagged;
    }
    if (p.name == "b_pp") {
      EXPECT_TRUE(p.identifiable);
    }
  }
  EXPECT_EQ(flagged, 2);
  const std::string json = report_json(r);
  EXPECT_NE(json.find("\"too_little_excitation\":[\"b_py\",\"b_yy\""), std::string::npos) << json;
}

TEST(SysidReport, WritesTheContractFiles) {
  IdData d;
  d.source = "report test";
  d.period_s = 0.002;
  const auto model = std::make_shared<IdentifiedModel>(eq158());
  PlantSimulator sim(model, 2);
  StateVector x = StateVector::Zero();
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> level(-8.0, 12.0);
  InputVector u = InputVector::Zero();
  for (int k = 0; k < 20000; ++k) {
    if (k % 700 == 0) u << level(rng), level(rng);
    d.t_s.push_back(0.002 * k);
    d.v0_v.push_back(u[kV0]);
    d.v1_v.push_back(u[kV1]);
    d.pitch_rad.push_back(x[kPitch]);
    d.yaw_rad.push_back(x[kYaw]);
    x = sim.advance(x, u, 0.002);
  }
  const SysidResult r = identify(d, DeclaredModel{});
  const std::string dir = temp_path("report_dir");
  std::filesystem::remove_all(dir);
  write_report(r, dir);
  for (const char* f : {"report.json", "report.md", "corrected_model.pbtxt", "design_model.pbtxt",
                        "fit_before_after.png", "residual_autocorrelation.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
  const std::string json = report_json(r);
  for (const char* key :
       {"\"input\":", "\"samples\":20000", "\"declared_model\":", "\"baseline\":{",
        "\"sim_nrmse\":{\"pitch\":", "\"pred_nrmse\":", "\"whiteness_p\":", "\"steps\":[",
        "\"final\":{", "\"unexplained\":"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
  // Noise-free data of Eq. 158 itself: the refit is Eq. 158.
  EXPECT_NEAR(r.corrected.a(kPitchRate, kPitch), -1.45, 0.01);
  EXPECT_NEAR(r.corrected.b(kYawRate, kV1), 0.05, 0.001);
  EXPECT_TRUE(load_identified_plant(dir + "/corrected_model.pbtxt").model != nullptr);
}

}  // namespace
}  // namespace aero::sysid
