// The command-line kit: what every program and tool refuses, and what --help says. A refusal
// exits 2 naming the option (and for a number its range); --help exits 0.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/text_proto.h"

namespace aero::cli {
namespace {

using ::testing::ExitedWithCode;

const std::vector<Option> kOptions = {
    {"--plant", "NAME", "nonlinear", "the plant"},
    {"--jobs", "N", "2", "runs at once"},
    {"--limit-v", "V", "24", "voltage limit on each motor"},
    {"--anchor", "LIST", "cascade,lqr", "the bounds' anchors"},
    {"--record", "CSV", "", "a record", true},
    {"--mode", "M", "lockstep", "lockstep or realtime"},
    {"--json", "", "", "one JSON object"},
};

// Parses `words` (the program's name first) as the tool "aero_x" with kOptions and a positional.
Args parsed(std::vector<std::string> words, std::vector<Positional> positionals = {}) {
  words.insert(words.begin(), "aero_x");
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  Args args("aero_x", "Does x to the AERO.", kOptions, std::move(positionals), "Exit: 0, 1, 2.");
  args.parse(static_cast<int>(argv.size()), argv.data());
  return args;
}

TEST(CliArgs, DefaultsFlagsAndValuesAsGiven) {
  const Args a = parsed({"--plant", "linear", "--json"});
  EXPECT_EQ(a.get("--plant"), "linear");
  EXPECT_TRUE(a.given("--plant"));
  EXPECT_FALSE(a.given("--jobs"));
  EXPECT_EQ(a.integer("--jobs", 1, 64), 2);
  EXPECT_DOUBLE_EQ(a.number("--limit-v", 0.0, 24.0), 24.0);
  EXPECT_TRUE(a.flag("--json"));
  EXPECT_EQ(a.arguments(), "--plant linear --json");
}

TEST(CliArgs, UnknownOptionExits2NamingIt) {
  EXPECT_EXIT(parsed({"--bogus"}), ExitedWithCode(2), "aero_x: unknown option '--bogus'");
}

TEST(CliArgs, MissingValueExits2NamingTheOptionAndWhatItTakes) {
  EXPECT_EXIT(parsed({"--jobs"}), ExitedWithCode(2), "aero_x: option --jobs needs a value \\(N\\)");
}

TEST(CliArgs, NotANumberExits2NamingTheOptionAndTheRange) {
  const Args a = parsed({"--limit-v", "lots"});
  EXPECT_EXIT(a.number("--limit-v", 0.001, 24.0), ExitedWithCode(2),
              "aero_x: option --limit-v must be a number in \\[0.001, 24\\], got 'lots'");
  const Args b = parsed({"--limit-v", "12V"});
  EXPECT_EXIT(b.number("--limit-v", 0.001, 24.0), ExitedWithCode(2), "got '12V'");
  const Args c = parsed({"--limit-v", "nan"});
  EXPECT_EXIT(c.number("--limit-v"), ExitedWithCode(2), "option --limit-v must be a number");
}

TEST(CliArgs, OutOfRangeNumberExits2NamingTheRange) {
  const Args a = parsed({"--limit-v", "30"});
  EXPECT_EXIT(a.number("--limit-v", 0.001, 24.0), ExitedWithCode(2),
              "aero_x: option --limit-v must be in \\[0.001, 24\\], got '30'");
  const Args b = parsed({"--limit-v", "-1"});
  EXPECT_EXIT(b.number("--limit-v", 0.0), ExitedWithCode(2), "must be >= 0, got '-1'");
}

TEST(CliArgs, IntegerRefusesAFractionAndOutOfRange) {
  const Args a = parsed({"--jobs", "1.5"});
  EXPECT_EXIT(a.integer("--jobs", 1, 64), ExitedWithCode(2),
              "aero_x: option --jobs must be an integer in \\[1, 64\\], got '1.5'");
  const Args b = parsed({"--jobs", "0"});
  EXPECT_EXIT(b.integer("--jobs", 1), ExitedWithCode(2), "must be an integer >= 1, got '0'");
  const Args c = parsed({"--jobs", "99999999999999999999"});
  EXPECT_EXIT(c.integer("--jobs"), ExitedWithCode(2), "must be an integer, got '9+'");
}

TEST(CliArgs, ListsAndRepeatedOptions) {
  const Args a = parsed({"--anchor", "mpc,,mrac,", "--record", "a.csv", "--record", "b.csv"});
  EXPECT_EQ(a.list("--anchor"), (std::vector<std::string>{"mpc", "mrac"}));
  EXPECT_EQ(a.values("--record"), (std::vector<std::string>{"a.csv", "b.csv"}));
  EXPECT_EQ(parsed({}).list("--anchor"), (std::vector<std::string>{"cascade", "lqr"}));
  EXPECT_TRUE(parsed({}).values("--record").empty());
  const Args n = parsed({"--anchor", "1,2.5"});
  EXPECT_EQ(n.numbers("--anchor", 0.0, 10.0), (std::vector<double>{1.0, 2.5}));
  const Args bad = parsed({"--anchor", "1,x"});
  EXPECT_EXIT(bad.numbers("--anchor", 0.0, 10.0), ExitedWithCode(2),
              "option --anchor takes numbers in \\[0, 10\\], got 'x' in '1,x'");
}

TEST(CliArgs, ChoiceNamesWhatItTakes) {
  const Args a = parsed({"--mode", "fast"});
  EXPECT_EXIT(a.choice("--mode", {"lockstep", "realtime"}), ExitedWithCode(2),
              "option --mode must be lockstep or realtime, got 'fast'");
  EXPECT_EQ(parsed({}).choice("--mode", {"lockstep", "realtime"}), "lockstep");
}

TEST(CliArgs, PositionalsAreTakenInOrderAndRequired) {
  const Args a = parsed({"lqr", "--json"}, {{"CONTROLLER", "the tuning"}});
  EXPECT_EQ(a.positional("CONTROLLER"), "lqr");
  EXPECT_EXIT(parsed({"--json"}, {{"CONTROLLER", "the tuning"}}), ExitedWithCode(2),
              "aero_x: missing CONTROLLER");
  EXPECT_EXIT(parsed({"lqr", "mpc"}, {{"CONTROLLER", "the tuning"}}), ExitedWithCode(2),
              "aero_x: unexpected argument 'mpc'");
  EXPECT_EXIT(parsed({"stray"}), ExitedWithCode(2), "unexpected argument 'stray'");
  // A positional argument takes the checked accessors too.
  const Args v = parsed({"25"}, {{"V0", "volts"}});
  EXPECT_DOUBLE_EQ(parsed({"12.5"}, {{"V0", "volts"}}).number("V0", -24.0, 24.0), 12.5);
  EXPECT_EXIT(v.number("V0", -24.0, 24.0), ExitedWithCode(2),
              "aero_x: V0 must be in \\[-24, 24\\], got '25'");
}

// aero_hil_drive CONFIG PERIOD_S 5 -3: a negative voltage is an argument, not an option.
TEST(CliArgs, ANegativeNumberIsAnArgumentNotAnOption) {
  const Args a =
      parsed({"5", "-3", "--json", "-.5"}, {{"V0", "volts"}, {"V1", "volts"}, {"V2", "volts"}});
  EXPECT_DOUBLE_EQ(a.number("V0"), 5.0);
  EXPECT_DOUBLE_EQ(a.number("V1"), -3.0);
  EXPECT_DOUBLE_EQ(a.number("V2"), -0.5);
  EXPECT_TRUE(a.flag("--json"));
  EXPECT_DOUBLE_EQ(parsed({"--limit-v", "-3"}).number("--limit-v"), -3.0) << "an option's value";
  EXPECT_EXIT(parsed({"-x"}), ExitedWithCode(2), "unknown option '-x'");
}

TEST(CliArgs, HelpExits0WithEveryOptionItsValueDefaultAndHelp) {
  const std::string usage =
      Args("aero_x", "Does x to the AERO.", kOptions, {}, "Exit: 0, 1, 2.").usage();
  EXPECT_NE(usage.find("usage: aero_x [options]"), std::string::npos) << usage;
  EXPECT_NE(usage.find("Does x to the AERO."), std::string::npos);
  EXPECT_NE(usage.find("--limit-v V"), std::string::npos);
  EXPECT_NE(usage.find("voltage limit on each motor (default: 24)"), std::string::npos) << usage;
  EXPECT_NE(usage.find("a record (may be given more than once)"), std::string::npos);
  EXPECT_NE(usage.find("--json "), std::string::npos);
  EXPECT_NE(usage.find("Exit: 0, 1, 2."), std::string::npos);
  // --help anywhere prints that text on stdout (here sent to stderr, to be matched) and exits 0.
  EXPECT_EXIT(
      {
        dup2(2, 1);
        parsed({"--plant", "linear", "--help"});
      },
      ExitedWithCode(0), "usage: aero_x \\[options\\](.|\n)*voltage limit on each motor");
  EXPECT_EXIT(
      {
        dup2(2, 1);
        parsed({"-h"});
      },
      ExitedWithCode(0), "usage: aero_x");
}

TEST(CliArgs, CommandsListedAndRefused) {
  const std::vector<Command> commands = {{"select", "ID", "put ID in charge"},
                                         {"status", "", "who is in charge"}};
  std::vector<std::string> words = {"aero_ctl", "status", "--json"};
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  EXPECT_EQ(command(3, argv.data(), "aero_ctl", commands, "").name, "status");
  std::string bogus = "bogus";
  argv[1] = bogus.data();
  EXPECT_EXIT(command(3, argv.data(), "aero_ctl", commands, ""), ExitedWithCode(2),
              "aero_ctl: unknown command 'bogus'(.|\n)*select ID +put ID in charge");
  EXPECT_EXIT(command(1, argv.data(), "aero_ctl", commands, ""), ExitedWithCode(2),
              "aero_ctl: which command\\?");
}

TEST(CliConfigDir, ToldFirstThenTheEnvironmentNeverAFallBack) {
  namespace fs = std::filesystem;
  const std::string dir = fs::temp_directory_path() / "aero_cli_config_dir_test";
  fs::create_directories(dir);
  EXPECT_EQ(config_dir(dir), dir);
  setenv("AERO_CONFIG_DIR", dir.c_str(), 1);
  EXPECT_EQ(config_dir(""), dir);
  setenv("AERO_CONFIG_DIR", "/nonexistent/aero", 1);
  try {
    config_dir("");
    ADD_FAILURE() << "a directory that is not there was taken";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("AERO_CONFIG_DIR /nonexistent/aero: no such directory"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(config_dir("/nonexistent/told"), config::ConfigError);
  unsetenv("AERO_CONFIG_DIR");
  fs::remove_all(dir);
  EXPECT_EQ(resolve_config("lqr", "controllers", "/c"), "/c/controllers/lqr.pbtxt");
  EXPECT_EQ(resolve_config("my/lqr.pbtxt", "controllers", "/c"), "my/lqr.pbtxt");
  EXPECT_EQ(resolve_config("lqr.pbtxt", "controllers", "/c"), "lqr.pbtxt");
}

}  // namespace
}  // namespace aero::cli
