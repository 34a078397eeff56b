// What identification stands on: records that keep what was logged and name the row of what
// is wrong, the split by excitation, the derivative filter, the statistics against tables,
// and the model run over a record.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/metrics.h"
#include "aero/sysid/record.h"
#include "aero/sysid/simulate.h"
#include "aero/sysid/statistics.h"

namespace aero::sysid {
namespace {

const std::string kReal = std::string(AERO_DATA_DIR) + "/real-aero/";

PlantParams thesis() {
  return config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/nonlinear.pbtxt").params;
}

std::string temp_csv(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string load_error(const std::string& path) {
  try {
    load_record(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// n rows at 500 Hz; row(i, t) gives the rest of row i after its time.
std::string rows(const std::string& header, int n, const std::function<std::string(int, double)>& row) {
  std::string text = header + "\n";
  for (int i = 0; i < n; ++i) text += row(i, 0.002 * i) + "\n";
  return text;
}

TEST(SysidRecords, MissingColumnsStayMissingAndRotorSpeedsMergeByTimeBase) {
  const std::vector<Record> recs =
      load_records({kReal + "model_verification.csv", kReal + "model_verification_rotor_speeds.csv",
                    kReal + "yaw_impulse.csv"});
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_TRUE(recs[0].has_rotor(0) && recs[0].has_rotor(1));
  EXPECT_NEAR(recs[0].rotor_rad_s[0][static_cast<std::size_t>(10.0 / 0.002)], 183.0, 3.0);
  EXPECT_FALSE(recs[1].has_angle(0));  // the yaw impulse has no pitch: empty, not zeros
  EXPECT_TRUE(recs[1].pitch_rad.empty());
  EXPECT_TRUE(recs[1].has_angle(1));
}

TEST(SysidRecords, BadRowsAreNamed) {
  const auto bad = temp_csv("bad.csv", "t,v0,v1,pitch\n0,0,0,0\n0.002,0,0,0\n0.004,0,x,0\n0.006,0,0,0\n");
  EXPECT_NE(load_error(bad).find(":4:"), std::string::npos) << load_error(bad);
  const auto back = temp_csv("back.csv", rows("t,v0,v1,pitch,yaw", 300, [](int i, double t) {
    return std::to_string(i == 100 ? t - 0.01 : t) + ",1,2,0.1,0.5";
  }));
  // Data row 100 is file row 102 (the header is row 1).
  EXPECT_NE(load_error(back).find(":102: time does not increase"), std::string::npos)
      << load_error(back);
  const auto gap = temp_csv("gap.csv", rows("t,v0,v1,pitch,yaw", 300, [](int i, double t) {
    return std::to_string(i >= 150 ? t + 0.05 : t) + ",1,2,0.1,0.5";
  }));
  EXPECT_NE(load_error(gap).find(":152: time step"), std::string::npos) << load_error(gap);
  const auto nan = temp_csv("nan.csv", rows("t,v0,v1,pitch,yaw", 300, [](int i, double t) {
    return std::to_string(t) + (i == 40 ? ",1,2,nan,0.5" : ",1,2,0.1,0.5");
  }));
  EXPECT_NE(load_error(nan).find(":42:"), std::string::npos) << load_error(nan);
  const auto volts = temp_csv("volts.csv", rows("t,v0,v1,pitch,yaw", 300, [](int i, double t) {
    return std::to_string(t) + (i == 7 ? ",30,2,0.1,0.5" : ",1,2,0.1,0.5");
  }));
  EXPECT_NE(load_error(volts).find(":9"), std::string::npos) << load_error(volts);
  const auto lonely = temp_csv("lonely.csv", rows("t,v0,pitch", 30, [](int, double t) {
    return std::to_string(t) + ",1,0.1";
  }));
  EXPECT_NE(load_error(lonely).find("v0 and v1 come together"), std::string::npos);
}

TEST(SysidRecords, CompanionWithoutMatchingTimeBaseIsAnError) {
  std::string text = "t,rotor0_speed,rotor1_speed\n";
  for (int i = 0; i < 20; ++i) text += std::to_string(i * 0.01) + ",1,1\n";
  EXPECT_THROW(load_records({kReal + "yaw_impulse.csv", temp_csv("rotor.csv", text)}),
               std::runtime_error);
}

TEST(SysidRecords, RawEncoderAnglesAreOnTheirCountGridAndFilteredOnesAreNot) {
  const Record r = load_record(kReal + "model_verification.csv");
  EXPECT_EQ(count_grid(r.pitch_rad).counts_per_rev, 2048);
  EXPECT_EQ(count_grid(r.yaw_rad).counts_per_rev, 4096);
  std::vector<double> filtered(r.pitch_rad.size());
  for (std::size_t i = 1; i < filtered.size(); ++i)
    filtered[i] = 0.9 * filtered[i - 1] + 0.1 * r.pitch_rad[i];
  EXPECT_FALSE(count_grid(filtered).on_grid);
}

TEST(SysidRecords, ClosedLoopRunsAreToldFromOpenLoopTests) {
  EXPECT_FALSE(is_feedback(load_record(kReal + "model_verification.csv")));
  EXPECT_FALSE(is_feedback(load_record(kReal + "yaw_impulse.csv")));
  for (const char* f : {"nominal_pid.csv", "nominal_pd.csv", "nominal_continuous_finitetime.csv"}) {
    EXPECT_TRUE(is_feedback(load_record(kReal + "closed_loop/" + f))) << f;
  }
}

TEST(SysidSplit, ACoastDownThatStopsIsSplitWithinItsMotion) {
  // The yaw impulse is still after 6.2 s: 70 % (7 s) would hold out nothing but rest.
  const Record r = load_record(kReal + "yaw_impulse.csv");
  const Split s = validation_split(r, 0.7);
  EXPECT_GT(r.t_s[s.index], 2.0) << s.why;  // after the impulse ends...
  EXPECT_LT(r.t_s[s.index], 6.0) << s.why;  // ...and before the yaw stops
  const Record ol = load_record(kReal + "model_verification.csv");
  EXPECT_NEAR(ol.t_s[validation_split(ol, 0.6).index], 21.0, 0.01);  // the yaw still spins
  // A closed-loop step run's transient: from its first voltage to 5 s later.
  const Record cl = load_record(kReal + "closed_loop/nominal_pid.csv");
  const Segment w = step_window(cl, 5.0);
  EXPECT_NEAR(cl.t_s[w.begin], 5.0, 0.05);
  EXPECT_NEAR(cl.t_s[w.end - 1] - cl.t_s[w.begin], 5.0, 0.01);
}

// The free run the fit uses is the model's own, sample for sample at 2 ms, and within an
// encoder count where it steps over constant inputs at 4 ms.
TEST(SysidSimulate, SampledFreeRunEqualsTheFullOneAt2msAndStaysWithinAnEncoderCountAt4ms) {
  PlantParams p = thesis();
  for (int m = 0; m < 2; ++m) {
    set_part(p, "motor_lag", m, {{"time_constant_s", 0.1}});
    set_part(p, "rotor_reaction", m, {{"inertia_kg_m2", 2e-5}});
  }
  set_part(p, "input_delay", 0, {{"delay_s", 0.014}});
  OpenLoopConfig c;
  c.duration_s = 60.0;
  const Record r = open_loop_record(p, c);
  const PlantModel m = record_model(p, r);
  const Trajectory full = simulate(m, r, 0, r.size(), ModelState::Zero());
  const Trajectory same = simulate_sampled(m, r, 0, r.size(), ModelState::Zero(), 10, 0.002);
  const Trajectory coarse = simulate_sampled(m, r, 0, r.size(), ModelState::Zero(), 10, 0.004);
  ASSERT_EQ(same.pitch.size(), (r.size() + 9) / 10);
  ASSERT_EQ(coarse.yaw.size(), same.yaw.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < same.pitch.size(); ++k) {
    EXPECT_EQ(same.pitch[k], full.pitch[10 * k]);
    EXPECT_EQ(same.yaw[k], full.yaw[10 * k]);
    worst = std::max({worst, std::abs(coarse.pitch[k] - full.pitch[10 * k]),
                      std::abs(coarse.yaw[k] - full.yaw[10 * k])});
  }
  EXPECT_LT(worst, 2.0 * kPi / 2048.0);
  EXPECT_GT(worst, 0.0);  // it did step coarser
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

TEST(SysidChange, MassAddedMidRecordIsFoundFromTheResidualWithItsTime) {
  const PlantParams truth = thesis();
  OpenLoopConfig c;
  c.duration_s = 100.0;
  c.change_t_s = 55.0;
  c.changed = truth;
  c.changed.rigid.mass_moment_kg_m *= 1.5;
  const Record changed = open_loop_record(truth, c);
  const PlantChange ch = detect_plant_change(k_step_residual(changed, 1.0, 0.25, truth), 1.0, 0.25);
  EXPECT_TRUE(ch.detected) << ch.statistic;
  EXPECT_EQ(ch.axis, "pitch");
  EXPECT_NEAR(ch.t_s, 55.0, 3.0);
  c.change_t_s = -1.0;
  const Record same = open_loop_record(truth, c);
  const PlantChange none = detect_plant_change(k_step_residual(same, 1.0, 0.25, truth), 1.0, 0.25);
  EXPECT_FALSE(none.detected) << none.axis << " at " << none.t_s << ", t² " << none.statistic;
}

}  // namespace
}  // namespace aero::sysid
