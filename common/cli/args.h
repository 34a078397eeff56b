#pragma once
// The command-line kit of every program and tool: options with value names, defaults and help,
// flags, positional arguments, a generated --help, and accessors that check every value. A
// refused command line exits 2 naming the option (and for a number the range it must be in), so
// no program parses argv or a number itself.
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace aero::cli {

struct Option {
  std::string name;        // "--plant"
  std::string value_name;  // "FILE"; empty for a flag
  std::string default_value;
  std::string help;
  bool repeated = false;  // may be given more than once (values()); get() is the last one
};

// An argument without a name, in the order they come ("CONTROLLER").
struct Positional {
  std::string name;
  std::string help;
  bool required = true;
  bool many = false;  // the last one may take every argument left
};

class Args {
 public:
  // The options and positional arguments a program takes; `summary` is its --help's paragraph,
  // `epilog` (exit status, examples) comes after the options.
  Args(std::string program, std::string summary, std::vector<Option> options,
       std::vector<Positional> positionals = {}, std::string epilog = "");
  // The same, parsed: see parse().
  Args(int argc, char** argv, std::string program, std::string summary, std::vector<Option> options,
       std::vector<Positional> positionals = {}, std::string epilog = "");

  // argv[first..argc): --help or -h prints usage() and exits 0; an unknown option, a missing
  // value, a missing or extra positional argument exits 2 naming it. "--" ends the options.
  void parse(int argc, char** argv, int first = 1);
  // More options before parse() (a layer that adds its own to every program's).
  void add(Option option) { options_.push_back(std::move(option)); }

  // An option's value (or a positional argument's: number() and the others take either).
  const std::string& get(const std::string& name) const;
  bool given(const std::string& name) const;  // on the command line (not its default)
  bool flag(const std::string& name) const { return get(name) == "true"; }
  // Every value of a repeated option, in order (its default alone if it was not given).
  std::vector<std::string> values(const std::string& name) const;
  // A number in [min, max]; not a number, not finite or outside: exits 2 naming the option and
  // the range.
  double number(const std::string& name, double min = std::numeric_limits<double>::lowest(),
                double max = std::numeric_limits<double>::max()) const;
  // An integer in [min, max]; "1.5", "x" or outside: exits 2 naming the option and the range.
  long long integer(const std::string& name, long long min = std::numeric_limits<long long>::min(),
                    long long max = std::numeric_limits<long long>::max()) const;
  // Comma-separated, empty items dropped.
  std::vector<std::string> list(const std::string& name) const;
  // A comma list of numbers, each in [min, max] (exits 2 naming the option and the item).
  std::vector<double> numbers(const std::string& name,
                              double min = std::numeric_limits<double>::lowest(),
                              double max = std::numeric_limits<double>::max()) const;
  // One of `valid`; else exits 2 naming the option and what it takes.
  const std::string& choice(const std::string& name, const std::vector<std::string>& valid) const;

  const std::string& positional(const std::string& name) const;  // "" when not given
  std::vector<std::string> rest() const;                         // what the `many` positional took

  // The arguments parse() was given, joined by spaces (for the record a tool writes of how it
  // was run).
  std::string arguments() const;

  std::string usage() const;
  const std::string& program() const { return program_; }
  // "PROGRAM: what" on stderr, exit 2: a refusal of the command line the kit cannot see alone
  // (two options that go together).
  [[noreturn]] void fail(const std::string& what) const;

 private:
  const Option* find(const std::string& name) const;
  const Option& option(const std::string& name) const;  // a name not declared is a bug: aborts
  [[noreturn]] void bad_value(const std::string& name, const std::string& value,
                              const std::string& must) const;

  std::string program_, summary_, epilog_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
  std::map<std::string, std::vector<std::string>> given_;
  std::map<std::string, std::string> positional_values_;
  std::vector<std::string> rest_;
  std::vector<std::string> arguments_;
};

// A program of subcommands (aero_ctl select ...): each parses its own options with an Args of
// "PROGRAM NAME" from argv[2].
struct Command {
  std::string name;       // "select"
  std::string arguments;  // "ID[,NEXT,...]", for the list
  std::string summary;
};
// argv[1] among `commands`: --help or -h prints their list and exits 0; none or one not there
// exits 2 with the list.
const Command& command(int argc, char** argv, const std::string& program,
                       const std::vector<Command>& commands, const std::string& epilog);

// "a,b,,c" → {a, b, c}: comma-separated, empty items dropped.
std::vector<std::string> split_list(const std::string& text);

// The text of a range for messages: "[0, 232]", ">= 1", "<= 5", "any".
std::string range_text(double min, double max);

}  // namespace aero::cli
