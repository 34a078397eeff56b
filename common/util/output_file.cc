#include "aero/util/output_file.h"

#include <filesystem>
#include <mutex>
#include <vector>

namespace aero {
namespace {

namespace fs = std::filesystem;

struct Inputs {
  std::mutex mutex;
  std::vector<std::string> paths;
};

Inputs& inputs() {
  static Inputs in;
  return in;
}

}  // namespace

void note_input(const std::string& path) {
  auto& in = inputs();
  std::lock_guard<std::mutex> lock(in.mutex);
  in.paths.push_back(path);
}

void refuse_if_input(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;  // a new file cannot be an input
  auto& in = inputs();
  std::lock_guard<std::mutex> lock(in.mutex);
  for (const auto& input : in.paths) {
    if (fs::equivalent(path, input, ec)) {
      throw OutputError(path + " is an input of this command" +
                        (input == path ? "" : " (" + input + ")") +
                        ": refusing to write over it; give another output path");
    }
  }
}

std::ofstream open_output(const std::string& path) {
  refuse_if_input(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot create the file");
  return out;
}

}  // namespace aero
