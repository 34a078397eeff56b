#pragma once
// The page's select buttons go through the operator's own path: aero_ctl select, the same
// program as `tools/aero ctl select`, with the operator's identity of the run's lab. It sends
// the select request, waits for the plant's answer to that request and prints it; its exit
// status says applied (0) or refused (1). The watch's own participant stays read-only: the
// operator's identity is used by aero_ctl alone, and only when the watch was given it.
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace aero::watch {

struct SelectAnswer {
  std::string order;   // what was asked, "lqr,cascade"
  int exit_code = -1;  // aero_ctl's: 0 applied, 1 refused or no answer, 2 bad usage
  std::string text;    // what it printed: the plant's answer, or why there was none
};

class OperatorSelect {
 public:
  // aero_ctl at `ctl_path`, with `--secure DIR --identity NAME` when `secure_dir` is set.
  OperatorSelect(std::string ctl_path, std::string secure_dir, std::string identity);
  ~OperatorSelect();

  // Starts `aero_ctl select ORDER` and calls `done` with its answer (on a thread of its own).
  // One at a time: while one waits for the plant, another is answered at once, not sent.
  // An order that is not 1-8 ids of [A-Za-z0-9_-] is not sent either.
  void select(const std::string& order, std::function<void(const SelectAnswer&)> done);

 private:
  SelectAnswer run(const std::string& order) const;
  std::string ctl_path_, secure_dir_, identity_;
  std::mutex mutex_;
  bool busy_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace aero::watch
