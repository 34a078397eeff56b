// The whole identification on the rigid-body model (free-run search): a delay is found and
// nothing else, a part outside the library is reported unexplained and never named, nothing is
// named where nothing is missing; on the real AERO's records the final model is never worse
// than the model as given, and it flies.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/model/plant_simulator.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/identify.h"
#include "aero/sysid/report.h"

namespace aero::sysid {
namespace {

const std::string kReal = std::string(AERO_DATA_DIR) + "/real-aero/";

PlantParams thesis() {
  return config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/nonlinear.pbtxt").params;
}

std::string decisions(const SysidResult& r) {
  std::string s;
  for (const PartDecision& d : r.decisions) s += "\n  " + d.part + ": " + d.why;
  return s;
}

SysidOptions fast_options() {
  SysidOptions o;
  o.max_steps = 2;
  o.fit.max_iterations = 8;
  return o;
}

TEST(SysidIdentify, FindsA30msInputDelayAndNamesNothingElse) {
  PlantParams truth = thesis();
  set_part(truth, "input_delay", 0, {{"delay_s", 0.030}});
  OpenLoopConfig c;
  c.duration_s = 60.0;
  std::vector<Record> recs = {open_loop_record(truth, c)};
  const SysidResult r = identify(recs, thesis(), "nonlinear", fast_options());
  ASSERT_EQ(r.parts.size(), 1u) << decisions(r);
  EXPECT_EQ(r.parts.front(), "input_delay v0") << decisions(r);
  EXPECT_NEAR(r.identified.motor[0].delay_s, 0.030, 0.004);
}

TEST(SysidIdentify, APartOutsideTheLibraryIsReportedUnexplainedNotNamed) {
  OpenLoopConfig c;
  c.duration_s = 60.0;
  // A 0.35 Hz periodic pitch moment: nothing in the library makes one.
  c.extra_moment_n_m = [](double t, const StateVector&) {
    return Eigen::Vector2d(0.004 * std::sin(2.0 * kPi * 0.35 * t), 0.0);
  };
  std::vector<Record> recs = {open_loop_record(thesis(), c)};
  const SysidResult r = identify(recs, thesis(), "nonlinear", fast_options());
  EXPECT_TRUE(r.parts.empty()) << decisions(r);
  bool pitch = false;
  for (const auto& u : r.unexplained) {
    pitch |= u.axis == "pitch";
    EXPECT_NE(u.text.find("No part of the model's library explains it"), std::string::npos)
        << u.text;
  }
  EXPECT_TRUE(pitch);
}

TEST(SysidIdentify, NamesNothingWhereNothingIsMissing) {
  OpenLoopConfig c;
  c.duration_s = 60.0;
  c.seed = 19;
  std::vector<Record> recs = {open_loop_record(thesis(), c)};
  const SysidResult r = identify(recs, thesis(), "nonlinear", fast_options());
  EXPECT_TRUE(r.parts.empty()) << decisions(r);
  EXPECT_FALSE(r.kept_as_given) << r.kept_why;
}

// README's command on every record of the real AERO. The final model (model.pbtxt) is never
// worse than the model as given, judged on both axes over every record's unseen data; it is
// written with every part it has, loads back as the same model, and flies.
TEST(SysidIdentify, RealRigFinalModelIsNeverWorseThanTheModelAsGivenAndFlies) {
  std::vector<Record> recs = load_records(
      {kReal + "model_verification.csv", kReal + "model_verification_rotor_speeds.csv",
       kReal + "pitch_impulse.csv", kReal + "yaw_impulse.csv",
       kReal + "closed_loop/nominal_pid.csv", kReal + "closed_loop/nominal_pd.csv",
       kReal + "closed_loop/nominal_continuous_finitetime.csv"});
  const SysidResult r = identify(recs, thesis(), "nonlinear", SysidOptions{});
  ASSERT_TRUE(std::isfinite(r.guard_identified) && std::isfinite(r.guard_as_given));
  if (r.kept_as_given) {
    EXPECT_GT(r.guard_identified, r.guard_as_given) << r.kept_why;
  } else {
    EXPECT_LE(r.guard_identified, r.guard_as_given) << r.kept_why;
  }
  EXPECT_NEAR(r.records.front().t_split_s, 21.0, 0.01);
  // Every closed-loop record was left out and its step scored.
  for (const RecordReport& rep : r.records) {
    if (!rep.feedback) continue;
    const bool scored = std::any_of(rep.rows.begin(), rep.rows.end(),
                                    [](const PredictorRow& p) { return p.name == "left_out"; });
    EXPECT_TRUE(scored) << rep.name;
    EXPECT_FALSE(rep.windows.empty());
  }
  // Every part kept was judged on a validation part, never on a held-out one.
  for (const PartDecision& d : r.decisions) {
    if (d.accepted) {
      EXPECT_NE(d.why.find("validation"), std::string::npos) << d.why;
    }
  }
  const std::string dir = ::testing::TempDir() + "/sysid_real";
  ReportOptions ro;
  ro.plots = false;
  write_report(r, recs, dir, "test", ro);
  for (const char* f : {"report.json", "report.md", "identified.pbtxt", "model.pbtxt",
                        "design_model.pbtxt"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
  const config::LoadedPlant back = config::load_plant(dir + "/model.pbtxt");
  EXPECT_EQ(parts_on(back.params).size(), parts_on(r.written).size());
  const PlantSimulator written(std::make_shared<PlantModel>(r.written), 0.002),
      loaded(back.model, 0.002);
  PlantState a = written.at_rest(), b = loaded.at_rest();
  for (int k = 0; k < 2000; ++k) {
    const InputVector u(k > 100 ? 12.0 : 0.0, k > 600 ? 9.0 : 0.0);
    written.advance(a, u);
    loaded.advance(b, u);
  }
  EXPECT_EQ(a.s, b.s);
  EXPECT_GT(std::abs(a.body()[kPitch]), 0.05);
  const config::LoadedPlant design = config::load_plant(dir + "/design_model.pbtxt");
  ASSERT_TRUE(design.b.has_value());
  EXPECT_GT((*design.b)(kPitchRate, kV0), 0.0);  // v0 raises the pitch
  EXPECT_GT((*design.b)(kYawRate, kV1), 0.0);    // v1 turns the yaw positive
}

}  // namespace
}  // namespace aero::sysid
