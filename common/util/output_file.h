#pragma once
// Files a tool writes never replace the files it read: every reader of measured data or run
// logs notes its input here, and every writer opens its output through open_output, which
// refuses a path that is (the same file as) one of them.
#include <fstream>
#include <stdexcept>
#include <string>

namespace aero {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// This process read `path` (a CSV, a run log, a record).
void note_input(const std::string& path);

// Throws OutputError "PATH is an input of this command (...): refusing to write over it" when
// `path` is one of the noted inputs, also through another name (a link, a relative path).
void refuse_if_input(const std::string& path);

// The file opened for writing (truncated) after refuse_if_input; throws OutputError naming
// the path when it cannot be created.
std::ofstream open_output(const std::string& path);

}  // namespace aero
