// What changed since a model was identified (`tools/aero sysid --baseline`): synthetic records
// of a rig identified once, then again after a known change (a mass added, a brake rubbing on
// the yaw, a worn tail rotor) and after none, where nothing may be named.
#include <gtest/gtest.h>

#include <algorithm>

#include "aero/config/plant_loader.h"
#include "aero/model/parts.h"
#include "aero/sysid/change.h"
#include "aero/sysid/experiment.h"
#include "aero/sysid/fit.h"

namespace aero::sysid {
namespace {

PlantParams thesis() {
  return config::load_plant(std::string(AERO_CONFIG_DIR) + "/plant/nonlinear.pbtxt").params;
}

PlantParams rig() {
  PlantParams p = thesis();
  for (int m = 0; m < 2; ++m) {
    set_part(p, "motor_lag", m, {{"time_constant_s", 0.12}});
    set_part(p, "rotor_reaction", m, {{"inertia_kg_m2", 2.5e-5}});
  }
  return p;
}

std::vector<Record> records_of(const PlantParams& truth, std::uint64_t seed) {
  OpenLoopConfig c;
  c.duration_s = 60.0;
  c.seed = seed;
  c.rotor_speeds = true;
  return {open_loop_record(truth, c)};
}

// The baseline: the rig identified from its own records (its structure known), with the
// posterior σ its model file would carry.
struct Baseline {
  PlantParams params;
  std::map<std::string, double> sd;
};
const Baseline& baseline() {
  static const Baseline b = [] {
    std::vector<Record> recs = records_of(rig(), 1);
    const std::vector<FitSet> sets = {{&recs[0], recs[0].size(), 0.0}};
    const FitResult f = fit_model(rig(), rig(), sets, FitOptions{});
    Baseline out{f.params, {}};
    for (std::size_t i = 0; i < f.free.size(); ++i) out.sd[f.free[i].name] = f.posterior_sd[i];
    return out;
  }();
  return b;
}

ChangeResult changed(const PlantParams& now) {
  std::vector<Record> recs = records_of(now, 2);
  ChangeOptions o;
  return what_changed(recs, baseline().params, baseline().sd, o);
}

std::vector<std::string> moved(const ChangeResult& c) {
  std::vector<std::string> out;
  for (const ValueChange& v : c.values) {
    if (v.moved) out.push_back(v.name);
  }
  return out;
}

std::string table(const ChangeResult& c) { return change_text(c, "baseline"); }

TEST(SysidBaseline, NothingIsNamedWhenNothingChanged) {
  const ChangeResult c = changed(rig());
  EXPECT_FALSE(c.changed) << table(c);
  EXPECT_TRUE(moved(c).empty()) << table(c);
  EXPECT_TRUE(c.new_parts.empty()) << table(c);
  EXPECT_NE(c.summary.find("nothing changed"), std::string::npos) << c.summary;
}

TEST(SysidBaseline, AnAddedMassMovesTheMassMoment) {
  PlantParams now = rig();
  now.rigid.mass_moment_kg_m *= 1.3;
  const ChangeResult c = changed(now);
  ASSERT_TRUE(c.changed) << table(c);
  const auto m = moved(c);
  EXPECT_NE(std::find(m.begin(), m.end(), "mass_moment_kg_m"), m.end()) << table(c);
  EXPECT_NE(c.summary.find("mass_moment_kg_m"), std::string::npos) << c.summary;
}

TEST(SysidBaseline, ABrakeOnTheYawMovesItsFriction) {
  PlantParams now = rig();
  now.friction[1].coulomb *= 2.0;
  const ChangeResult c = changed(now);
  ASSERT_TRUE(c.changed) << table(c);
  const auto m = moved(c);
  EXPECT_NE(std::find(m.begin(), m.end(), "coulomb_yaw_n_m"), m.end()) << table(c);
}

TEST(SysidBaseline, AWornTailRotorMovesItsThrustGain) {
  PlantParams now = rig();
  now.motor[1].thrust_gain_positive = now.motor[1].thrust_gain_negative = 0.7;
  const ChangeResult c = changed(now);
  ASSERT_TRUE(c.changed) << table(c);
  const auto m = moved(c);
  EXPECT_NE(std::find(m.begin(), m.end(), "thrust_gain_v1"), m.end()) << table(c);
}

}  // namespace
}  // namespace aero::sysid
