#include "aero/cli/args.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace aero::cli {
namespace {

constexpr std::size_t kWidth = 96;  // --help's lines

std::string number_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// `text` in lines of at most `width`, the lines after the first indented by `indent`; its own
// line breaks are kept.
std::string wrap(const std::string& text, std::size_t width, std::size_t indent) {
  std::string out, line;
  std::istringstream paragraphs(text);
  std::string paragraph;
  bool first_line = true;
  const auto flush = [&] {
    out += (first_line ? "" : "\n" + std::string(indent, ' ')) + line;
    first_line = false;
    line.clear();
  };
  while (std::getline(paragraphs, paragraph)) {
    std::istringstream words(paragraph);
    std::string word;
    bool any = false;
    while (words >> word) {
      if (!line.empty() && line.size() + 1 + word.size() > width) flush();
      line += (line.empty() ? "" : " ") + word;
      any = true;
    }
    if (!any || !line.empty()) flush();
  }
  return out;
}

}  // namespace

std::string range_text(double min, double max) {
  const bool low = min > std::numeric_limits<double>::lowest();
  const bool high = max < std::numeric_limits<double>::max();
  if (low && high) return "in [" + number_text(min) + ", " + number_text(max) + "]";
  if (low) return ">= " + number_text(min);
  if (high) return "<= " + number_text(max);
  return "";
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

Args::Args(std::string program, std::string summary, std::vector<Option> options,
           std::vector<Positional> positionals, std::string epilog)
    : program_(std::move(program)),
      summary_(std::move(summary)),
      epilog_(std::move(epilog)),
      options_(std::move(options)),
      positionals_(std::move(positionals)) {}

Args::Args(int argc, char** argv, std::string program, std::string summary,
           std::vector<Option> options, std::vector<Positional> positionals, std::string epilog)
    : Args(std::move(program), std::move(summary), std::move(options), std::move(positionals),
           std::move(epilog)) {
  parse(argc, argv);
}

void Args::parse(int argc, char** argv, int first) {
  std::vector<std::string> loose;
  bool options_end = false;
  arguments_.assign(argv + std::min(first, argc), argv + argc);
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    // "-3" or "-.5" is a negative number (a voltage, an offset), never an option: no option's
    // name starts with a digit.
    const bool negative_number =
        arg.size() >= 2 && arg[0] == '-' &&
        (std::isdigit(static_cast<unsigned char>(arg[1])) || arg[1] == '.');
    if (options_end || arg.size() < 2 || arg[0] != '-' || negative_number) {
      loose.push_back(arg);
      continue;
    }
    if (arg == "--") {
      options_end = true;
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      std::cout << usage();
      std::exit(0);
    }
    const Option* o = find(arg);
    if (o == nullptr) {
      std::cerr << program_ << ": unknown option '" << arg << "'\n\n" << usage();
      std::exit(2);
    }
    auto& values = given_[arg];
    if (o->value_name.empty()) {
      values = {"true"};
    } else if (i + 1 >= argc) {
      fail("option " + arg + " needs a value (" + o->value_name + ")");
    } else {
      if (!o->repeated) values.clear();
      values.push_back(argv[++i]);
    }
  }
  std::size_t at = 0;
  for (const Positional& p : positionals_) {
    if (at >= loose.size()) {
      if (p.required) fail("missing " + p.name + "\n\n" + usage());
      break;
    }
    positional_values_[p.name] = loose[at++];
    if (p.many) {
      while (at < loose.size()) rest_.push_back(loose[at++]);
    }
  }
  if (at < loose.size()) {
    fail("unexpected argument '" + loose[at] + "'\n\n" + usage());
  }
}

const Option* Args::find(const std::string& name) const {
  for (const auto& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

const Option& Args::option(const std::string& name) const {
  const Option* o = find(name);
  if (o == nullptr) {
    std::cerr << program_ << ": the program asks for option " << name
              << ", which it does not declare\n";
    std::abort();
  }
  return *o;
}

const std::string& Args::get(const std::string& name) const {
  // A positional argument's value, for the checked accessors (number("PERIOD_S", ...)).
  for (const Positional& p : positionals_) {
    if (p.name == name && find(name) == nullptr) return positional(name);
  }
  const Option& o = option(name);
  const auto it = given_.find(name);
  if (it != given_.end()) return it->second.back();
  static const std::string kFalse = "false";
  return o.value_name.empty() ? kFalse : o.default_value;
}

bool Args::given(const std::string& name) const {
  option(name);
  return given_.count(name) != 0;
}

std::vector<std::string> Args::values(const std::string& name) const {
  const Option& o = option(name);
  const auto it = given_.find(name);
  if (it != given_.end()) return it->second;
  if (o.default_value.empty()) return {};
  return {o.default_value};
}

void Args::fail(const std::string& what) const {
  std::cerr << program_ << ": " << what << "\n";
  std::exit(2);
}

void Args::bad_value(const std::string& name, const std::string& value,
                     const std::string& must) const {
  fail((name[0] == '-' ? "option " : "") + name + " must be " + must + ", got '" + value + "'");
}

namespace {

// The whole of `text` as a number; false if any of it is not.
bool parse_double(const std::string& text, double* out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(text.c_str(), &end);
  return *end == '\0' && std::isfinite(*out) && errno != ERANGE;
}

}  // namespace

double Args::number(const std::string& name, double min, double max) const {
  const std::string& v = get(name);
  double d = 0.0;
  const std::string range = range_text(min, max);
  if (!parse_double(v, &d)) bad_value(name, v, "a number" + (range.empty() ? "" : " " + range));
  if (!(d >= min && d <= max)) bad_value(name, v, range);
  return d;
}

long long Args::integer(const std::string& name, long long min, long long max) const {
  const std::string& v = get(name);
  const auto range = [&] {
    const bool low = min > std::numeric_limits<long long>::min();
    const bool high = max < std::numeric_limits<long long>::max();
    if (low && high) return " in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
    if (low) return " >= " + std::to_string(min);
    if (high) return " <= " + std::to_string(max);
    return std::string();
  }();
  char* end = nullptr;
  errno = 0;
  const long long n = v.empty() ? 0 : std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE) {
    bad_value(name, v, "an integer" + range);
  }
  if (n < min || n > max) bad_value(name, v, "an integer" + range);
  return n;
}

std::vector<std::string> Args::list(const std::string& name) const { return split_list(get(name)); }

std::vector<double> Args::numbers(const std::string& name, double min, double max) const {
  std::vector<double> out;
  for (const std::string& item : list(name)) {
    double d = 0.0;
    if (!parse_double(item, &d) || !(d >= min && d <= max)) {
      const std::string range = range_text(min, max);
      fail("option " + name + " takes numbers" + (range.empty() ? "" : " " + range) + ", got '" +
           item + "' in '" + get(name) + "'");
    }
    out.push_back(d);
  }
  return out;
}

const std::string& Args::choice(const std::string& name,
                                const std::vector<std::string>& valid) const {
  const std::string& v = get(name);
  std::string names;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (valid[i] == v) return v;
    names += (i == 0 ? "" : i + 1 == valid.size() ? " or " : ", ") + valid[i];
  }
  bad_value(name, v, names);
}

const std::string& Args::positional(const std::string& name) const {
  static const std::string kNone;
  const auto it = positional_values_.find(name);
  return it == positional_values_.end() ? kNone : it->second;
}

std::vector<std::string> Args::rest() const { return rest_; }

std::string Args::arguments() const {
  std::string out;
  for (const std::string& a : arguments_) out += (out.empty() ? "" : " ") + a;
  return out;
}

const Command& command(int argc, char** argv, const std::string& program,
                       const std::vector<Command>& commands, const std::string& epilog) {
  const std::string name = argc < 2 ? "" : argv[1];
  std::ostringstream list;
  list << "usage: " << program << " COMMAND [options]\n\n";
  for (const Command& c : commands) {
    std::string left = "  " + c.name + " " + c.arguments;
    left.resize(std::max<std::size_t>(left.size() + 1, 24), ' ');
    list << left << c.summary << "\n";
  }
  list << "\n`" << program << " COMMAND --help`: its options.\n";
  if (!epilog.empty()) list << epilog << "\n";
  if (name == "--help" || name == "-h") {
    std::cout << list.str();
    std::exit(0);
  }
  for (const Command& c : commands) {
    if (c.name == name) return c;
  }
  std::cerr << program << ": "
            << (name.empty() ? std::string("which command?") : "unknown command '" + name + "'")
            << "\n\n"
            << list.str();
  std::exit(2);
}

std::string Args::usage() const {
  std::ostringstream os;
  os << "usage: " << program_;
  for (const Positional& p : positionals_) {
    os << " " << (p.required ? "" : "[") << p.name << (p.many ? "..." : "")
       << (p.required ? "" : "]");
  }
  os << " [options]\n\n" << wrap(summary_, kWidth, 0) << "\n";
  const auto row = [&os](std::string left, const std::string& help) {
    left = "  " + left;
    if (left.size() < 28) {
      left.resize(28, ' ');
    } else {
      left += "\n" + std::string(28, ' ');
    }
    os << left << " " << wrap(help, kWidth - 29, 29) << "\n";
  };
  if (!positionals_.empty()) {
    os << "\narguments:\n";
    for (const Positional& p : positionals_) row(p.name, p.help);
  }
  os << "\noptions:\n";
  for (const auto& o : options_) {
    std::string help = o.help;
    // A help that says its default itself (one computed, as "the cores") is not told twice.
    if (!o.value_name.empty() && !o.default_value.empty() &&
        help.find("default") == std::string::npos) {
      help += " (default: " + o.default_value + ")";
    }
    if (o.repeated) help += " (may be given more than once)";
    row(o.name + (o.value_name.empty() ? "" : " " + o.value_name), help);
  }
  row("--help", "this text");
  if (!epilog_.empty()) os << "\n" << wrap(epilog_, kWidth, 0) << "\n";
  return os.str();
}

}  // namespace aero::cli
