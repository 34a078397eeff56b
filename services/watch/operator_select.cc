#include "operator_select.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

extern char** environ;

namespace aero::watch {
namespace {

bool valid_order(const std::string& order) {
  if (order.empty() || order.size() > 8 * 33) return false;
  return std::all_of(order.begin(), order.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ',';
  });
}

// Below the page's own 30 s wait for the answer (web/tests/watch_page.mjs).
constexpr const char* kAnswerTimeout_s = "20";

}  // namespace

OperatorSelect::OperatorSelect(std::string ctl_path, std::string secure_dir, std::string identity)
    : ctl_path_(std::move(ctl_path)),
      secure_dir_(std::move(secure_dir)),
      identity_(std::move(identity)) {}

OperatorSelect::~OperatorSelect() {
  for (auto& t : threads_) t.join();
}

void OperatorSelect::select(const std::string& order,
                            std::function<void(const SelectAnswer&)> done) {
  if (!valid_order(order)) {
    done({order, 2, "not an order of controller ids: '" + order + "'"});
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (busy_) {
    done({order, 1, "a select is still waiting for the plant's answer; not sent"});
    return;
  }
  busy_ = true;
  threads_.emplace_back([this, order, done = std::move(done)] {
    const SelectAnswer answer = run(order);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
    }
    done(answer);
  });
}

// aero_ctl select ORDER, its stdout and stderr together: what the operator would have read.
SelectAnswer OperatorSelect::run(const std::string& order) const {
  SelectAnswer answer{order, -1, ""};
  // The run is known to be going (the page shows it): what takes time is a new participant's
  // discovery, seconds on a loaded machine, so the wait is longer than aero_ctl's own 5 s.
  std::vector<std::string> args = {ctl_path_, "select", order, "--timeout", kAnswerTimeout_s};
  if (!secure_dir_.empty())
    args.insert(args.end(), {"--secure", secure_dir_, "--identity", identity_});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) return {order, -1, "cannot make a pipe for aero_ctl"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fd[0]);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, ctl_path_.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fd[1]);
  if (rc != 0) {
    close(pipe_fd[0]);
    return {order, -1, "cannot start " + ctl_path_};
  }
  char buf[512];
  ssize_t n;
  while ((n = read(pipe_fd[0], buf, sizeof buf)) > 0) answer.text.append(buf, n);
  close(pipe_fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  answer.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  while (!answer.text.empty() && answer.text.back() == '\n') answer.text.pop_back();
  return answer;
}

}  // namespace aero::watch
