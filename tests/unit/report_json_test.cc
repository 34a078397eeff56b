// The output kit (common/report/json.h): any message as JSON with numbers as numbers, null for
// what could not be computed, strings escaped; and the strict reader that checks a text against
// its schema.
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "aero/config/bench.pb.h"
#include "aero/config/control_tuning.pb.h"
#include "aero/config/summary.pb.h"
#include "aero/config/sysid_report.pb.h"
#include "aero/config/table.pb.h"
#include "aero/loop/hop_budget.h"
#include "aero/report/json.h"

namespace aero::report {
namespace {

Summary full_summary() {
  Summary s;
  s.set_scenario("test1");
  s.set_plant("nonlinear");
  s.set_mode("lockstep");
  s.set_duration_s(80.0);
  s.set_period_s(0.002);
  ControllerSummary& cascade = (*s.mutable_controllers())["cascade"];
  cascade.set_role("active");
  cascade.set_pi(4.7621768501182942);
  cascade.set_commands(40000);
  ControllerSummary& lqr = (*s.mutable_controllers())["lqr"];
  lqr.set_role("shadow");
  lqr.set_predicted_pi(4.7148632419386285);
  lqr.set_cmd_rms_diff(0.068647647666125355);
  s.mutable_samples()->set_sensors(40000);
  s.set_steps(40000);
  s.set_digest("551e47439b3b9a47");
  s.set_wall_s(23.224380869);
  s.set_max_abs_pitch_deg(31.568703803515856);
  s.set_pi(4.7621768501182942);
  s.add_events("plant: cascade in charge");
  s.set_ok(true);
  (*s.mutable_refused_commands())["lqr <- mpc"] = 3;
  s.set_longest_hold_ms(12.5);
  return s;
}

TEST(ReportJson, IntegersAreNumbersSixtyFourBitToo) {
  BareHop hop;
  hop.set_samples(std::numeric_limits<std::uint64_t>::max());
  hop.set_lost(-3);
  const std::string text = to_json(hop);
  EXPECT_NE(text.find("\"samples\": 18446744073709551615"), std::string::npos) << text;
  EXPECT_NE(text.find("\"lost\": -3"), std::string::npos) << text;
  // json_util itself quotes them: the reason the kit exists.
  std::string util;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(hop, &util).ok());
  EXPECT_NE(util.find("\"18446744073709551615\""), std::string::npos) << util;
}

TEST(ReportJson, ANumberThatCouldNotBeComputedIsNull) {
  Summary s = full_summary();
  s.set_duration_s(std::nan(""));
  s.set_wall_s(std::numeric_limits<double>::infinity());
  s.clear_max_abs_pitch_deg();
  (*s.mutable_controllers())["lqr"].clear_predicted_pi();
  const nlohmann::json j = nlohmann::json::parse(to_json(s));
  EXPECT_TRUE(j.at("duration_s").is_null());
  EXPECT_TRUE(j.at("wall_s").is_null());
  EXPECT_TRUE(j.at("max_abs_pitch_deg").is_null());  // unset optional: there, and null
  EXPECT_TRUE(j.at("controllers").at("lqr").at("predicted_pi").is_null());
  EXPECT_TRUE(j.at("controllers").at("cascade").at("cmd_max_diff").is_null());
  EXPECT_EQ(to_json(s).find("nan"), std::string::npos);
  EXPECT_EQ(to_json(s).find("NaN"), std::string::npos);
  EXPECT_EQ(to_json(s).find("inf"), std::string::npos);

  Summary back;
  parse_strict(to_json(s), &back);
  EXPECT_TRUE(std::isnan(back.duration_s()));  // read back as not computed, not as 0
  EXPECT_FALSE(back.has_max_abs_pitch_deg());
  EXPECT_FALSE(back.controllers().at("lqr").has_predicted_pi());
}

TEST(ReportJson, NonFiniteInARepeatedFieldIsNullAndReadsBack) {
  SysidReport r;
  r.add_horizons_s(0.1);
  r.add_horizons_s(std::nan(""));
  const nlohmann::json j = nlohmann::json::parse(to_json(r));
  ASSERT_EQ(j.at("horizons_s").size(), 2u);
  EXPECT_TRUE(j.at("horizons_s")[1].is_null());
  SysidReport back;
  parse_strict(to_json(r), &back);
  ASSERT_EQ(back.horizons_s_size(), 2);
  EXPECT_TRUE(std::isnan(back.horizons_s(1)));
}

TEST(ReportJson, EscapesQuotesBackslashesAndControlCharacters) {
  Summary s;
  const std::string nasty = std::string(
      "a\"b\\c\nd\te\x01"
      "f\x1f <- \xc3\xa9");
  s.add_events(nasty);
  (*s.mutable_unknown_writers())[nasty] = 1;
  const std::string text = to_json(s);
  for (const char* want : {"\\\"", "\\\\", "\\n", "\\t", "\\u0001", "\\u001f"}) {
    EXPECT_NE(text.find(want), std::string::npos) << want << " in " << text;
  }
  for (char c : text) EXPECT_FALSE(c >= 0 && c < 0x20 && c != '\n') << int(c);  // raw ones
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j.at("events")[0].get<std::string>(), nasty);
  EXPECT_EQ(j.at("unknown_writers").begin().key(), nasty);
}

TEST(ReportJson, SameDataAsJsonUtilWhereJsonUtilIsRight) {
  // Every value json_util writes as we do (strings, finite doubles, 32-bit counts, maps, field
  // names as in the .proto) is the same JSON: summary.json's readers see what they saw.
  const Summary s = full_summary();
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  std::string util;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(s, &util, o).ok());
  nlohmann::json ours = nlohmann::json::parse(to_json(s));
  const nlohmann::json theirs = nlohmann::json::parse(util);
  // json_util leaves out what has no value; the kit writes it as null.
  for (auto it = ours.begin(); it != ours.end();) {
    it = it->is_null() ? ours.erase(it) : std::next(it);
  }
  for (auto& [name, c] : ours.at("controllers").items()) {
    for (auto it = c.begin(); it != c.end();) it = it->is_null() ? c.erase(it) : std::next(it);
  }
  EXPECT_EQ(ours, theirs) << to_json(s) << "\n" << util;
  // And the same spelling of each number: 17 significant digits only where 15 do not round-trip.
  EXPECT_NE(to_json(s).find("\"wall_s\": 23.224380869,"), std::string::npos);
  EXPECT_NE(to_json(s).find("\"pi\": 4.7621768501182942"), std::string::npos);
  EXPECT_NE(to_json(s).find("\"duration_s\": 80,"), std::string::npos);
}

TEST(ReportJson, FieldsInSchemaOrderMapsByKeyTheSameBytesEachTime) {
  Summary a = full_summary(), b;
  (*b.mutable_controllers())["lqr"] = a.controllers().at("lqr");  // the other insertion order
  (*b.mutable_controllers())["cascade"] = a.controllers().at("cascade");
  b.MergeFrom(a);
  EXPECT_EQ(to_json(a), to_json(b));
  const std::string text = to_json(a);
  EXPECT_LT(text.find("\"cascade\""), text.find("\"lqr\""));
  EXPECT_LT(text.find("\"scenario\""), text.find("\"plant\""));
  EXPECT_LT(text.find("\"role\""), text.find("\"periods_in_charge\""));
}

TEST(ReportJson, CompactLayoutHasNoWhitespaceOutsideStrings) {
  Summary s = full_summary();
  const std::string text = to_json(s, JsonLayout::kCompact);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_EQ(text.rfind("{\"scenario\":\"test1\",\"plant\":\"nonlinear\",", 0), 0u) << text;
  EXPECT_EQ(nlohmann::json::parse(text), nlohmann::json::parse(to_json(s)));
}

TEST(ReportJson, EnumsByNameUnsetProto2OptionalsNull) {
  config::MpcTuning t;
  t.set_qp_solver(config::MpcTuning::HILDRETH);
  const nlohmann::json j = nlohmann::json::parse(to_json(t));
  EXPECT_EQ(j.at("qp_solver"), "HILDRETH");
  EXPECT_TRUE(j.at("design_model").is_null());  // its default is not what was given
  config::MpcTuning back;
  parse_strict(to_json(t), &back);
  EXPECT_EQ(back.qp_solver(), config::MpcTuning::HILDRETH);
  EXPECT_FALSE(back.has_design_model());
}

TEST(ReportJson, StrictReaderRoundTripsEveryField) {
  const Summary s = full_summary();
  Summary back;
  parse_strict(to_json(s), &back);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(s, back)) << back.DebugString();
}

void expect_refused(const std::string& text, const std::string& naming) {
  Summary s;
  try {
    parse_strict(text, &s);
    ADD_FAILURE() << "accepted " << text;
  } catch (const JsonSchemaError& e) {
    EXPECT_NE(std::string(e.what()).find(naming), std::string::npos) << e.what();
  }
}

TEST(ReportJson, StrictReaderRefusesWhatTheSchemaDoesNotAllow) {
  expect_refused(R"({"scenario": "x", "bogus": 1})", "bogus: no such field in aero.report.Summary");
  expect_refused(R"({"steps": "40000"})", "steps: a non-negative integer, got string");
  expect_refused(R"({"lost_samples": -1})", "lost_samples: a non-negative integer");
  expect_refused(R"({"steps": 1.5})", "steps: a non-negative integer");
  expect_refused(R"({"wall_s": "nan"})", "wall_s: a number or null, got string");
  expect_refused(R"({"wall_s": "NaN"})", "wall_s: a number or null, got string");  // json_util's
  expect_refused(R"({"steps": 5.0})", "steps: a non-negative integer");
  expect_refused(R"({"ok": 1})", "ok: true or false");
  expect_refused(R"({"scenario": null})", "scenario: a string, got null");
  expect_refused(R"({"events": "one"})", "events: an array");
  expect_refused(R"({"controllers": {"lqr": {"pi": "4.7"}}})", "controllers.lqr.pi: a number");
  expect_refused(R"({"streams": [{"topic": "a"}, {"topik": "b"}]})", "streams[1].topik");
  expect_refused(R"({"scenario": "x",)", "not JSON");
  expect_refused(R"([1, 2])", "the top: an object");
}

TEST(ReportJson, EveryHopOfTheBudgetHasAFieldInItsSchema) {
  for (const char* hop : loop::HopBudget::kHops) {
    const auto* f = HopBudgetReport::descriptor()->FindFieldByName(hop);
    ASSERT_NE(f, nullptr) << hop;
    EXPECT_EQ(f->message_type(), HopPercentiles::descriptor()) << hop;
  }
  EXPECT_EQ(HopBudgetReport::descriptor()->field_count(),
            static_cast<int>(loop::HopBudget::kHops.size()) + 1);  // and periods
}

TEST(ReportJson, ATableWithoutBoundsHasNullBounds) {
  Table t;
  (*t.mutable_bounds())["nonlinear_test1"];
  TableCell* c = t.add_cells();
  c->set_performance_index(4.76);
  c->set_ratio_to_bound(std::nan(""));
  const nlohmann::json j = nlohmann::json::parse(to_json(t));
  EXPECT_TRUE(j.at("bounds").at("nonlinear_test1").at("performance_index").is_null());
  EXPECT_TRUE(j.at("bounds").at("nonlinear_test1").at("converged").is_null());
  EXPECT_TRUE(j.at("cells")[0].at("ratio_to_bound").is_null());
  Table back;
  parse_strict(to_json(t), &back);
  EXPECT_FALSE(back.bounds().at("nonlinear_test1").has_performance_index());
}

}  // namespace
}  // namespace aero::report
