// Data checks (common/util/rig_data.h) and outputs that never replace inputs
// (common/util/output_file.h): the first value a rig cannot produce is named by file, row and
// column; a time column in ms or us is caught by its rate; an output that is an input, also
// through a link, is refused and the input stays as it was.
#include "aero/util/rig_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "aero/util/csv.h"
#include "aero/util/output_file.h"

namespace aero {
namespace {

namespace fs = std::filesystem;

CsvTable table(std::vector<std::string> columns, std::vector<std::vector<double>> rows) {
  CsvTable t;
  t.path = "run.csv";
  t.columns = std::move(columns);
  t.rows = std::move(rows);
  return t;
}

// 10 rows at 500 Hz of a rig at rest, with the given value at data row 4 of `column`.
CsvTable rest_with(const std::string& column, double value, double dt_s = 0.002) {
  CsvTable t = table({"t", "v0", "v1", "pitch", "yaw", "pitch_rate"}, {});
  for (int i = 0; i < 10; ++i) t.rows.push_back({i * dt_s, 0.0, 0.0, 0.1, 2.0, 0.0});
  if (!column.empty()) t.rows[4][t.column(column)] = value;
  return t;
}

std::string refusal(const CsvTable& t, const RigDataRules& rules = {}) {
  try {
    check_rig_data(t, rules);
  } catch (const CsvError& e) {
    return e.what();
  }
  return "";
}

TEST(RigData, ValuesARigProducesPass) {
  EXPECT_EQ(refusal(rest_with("", 0.0)), "");
  EXPECT_EQ(refusal(rest_with("v0", -24.0)), "");
  EXPECT_EQ(refusal(rest_with("yaw", 1000.0)), "");  // yaw turns without a stop
}

TEST(RigData, AVoltagePastTheAmplifierNamesFileRowAndColumn) {
  const std::string why = refusal(rest_with("v1", 30.0));
  EXPECT_NE(why.find("run.csv:6: column 'v1' is 30 V"), std::string::npos) << why;
}

TEST(RigData, PitchInDegreesIsCaught) {
  const std::string why = refusal(rest_with("pitch", 35.0));
  EXPECT_NE(why.find("run.csv:6: column 'pitch' is 35 rad"), std::string::npos) << why;
  EXPECT_NE(why.find("degrees?"), std::string::npos) << why;
}

TEST(RigData, ARateNoRigReachesIsCaught) {
  const std::string why = refusal(rest_with("pitch_rate", -80.0));
  EXPECT_NE(why.find("run.csv:6: column 'pitch_rate' is -80 rad/s"), std::string::npos) << why;
}

TEST(RigData, TimeInMillisecondsOrMicrosecondsIsCaughtByItsRate) {
  const std::string ms = refusal(rest_with("", 0.0, 2.0));
  EXPECT_NE(ms.find("the time step is 2 (median)"), std::string::npos) << ms;
  EXPECT_NE(ms.find("milliseconds?"), std::string::npos) << ms;
  const std::string us = refusal(rest_with("", 0.0, 2e-6));
  EXPECT_NE(us.find("microseconds?"), std::string::npos) << us;
}

TEST(RigData, TimeThatGoesBackNamesTheRowUnlessTheReaderCountsIt) {
  CsvTable t = rest_with("", 0.0);
  t.rows[6][0] = t.rows[5][0];
  const std::string why = refusal(t);
  EXPECT_NE(why.find("run.csv:8: time does not increase"), std::string::npos) << why;
  EXPECT_EQ(refusal(t, {/*time_increasing=*/false}), "");
}

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::path(::testing::TempDir()) / "output_file_test.XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

std::string contents(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST_F(OutputFileTest, AnInputIsNeverWrittenOverAlsoThroughALink) {
  const fs::path input = dir_ / "measured.csv";
  { std::ofstream(input) << "t,v0\n0,1\n"; }
  read_csv(input.string());  // notes it
  EXPECT_THROW(write_csv(input.string(), {"t"}, {{1.0}}), OutputError);
  fs::create_symlink(input, dir_ / "link.csv");
  try {
    write_csv((dir_ / "link.csv").string(), {"t"}, {{1.0}});
    FAIL() << "wrote through a link to the input";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("is an input of this command"), std::string::npos);
  }
  EXPECT_EQ(contents(input), "t,v0\n0,1\n");
  // Another file is written as asked.
  write_csv((dir_ / "out.csv").string(), {"t"}, {{1.0}});
  EXPECT_EQ(contents(dir_ / "out.csv"), "t\n1\n");
}

}  // namespace
}  // namespace aero
