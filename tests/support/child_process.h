// A child process for integration tests: spawned with posix_spawn, waited for by its pid, and
// ended (only it, by pid: SIGTERM, then SIGKILL) if the test ends before it does. Timeouts are a
// safety net, not a bound the test asserts on.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace deformd::testing {

class ChildProcess {
 public:
  /// Starts argv[0] with `argv`; its stdout and stderr go to the files named, when not empty.
  /// @throws std::runtime_error when posix_spawn fails.
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path = "",
                        const std::string& stderr_path = "") {
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& a : argv) {
      args.push_back(const_cast<char*>(a.c_str()));
    }
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!stdout_path.empty()) {
      posix_spawn_file_actions_addopen(&actions, 1, stdout_path.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    if (!stderr_path.empty()) {
      posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
      throw std::runtime_error("posix_spawn " + argv[0] + ": " + std::strerror(rc));
    }
  }

  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Ends a child still running (only it, by its pid): SIGCONT and SIGTERM first, SIGKILL only
  /// after kGraceful. A Fast DDS process killed outright while it holds a shared-memory port's
  /// lock leaves that port locked, and every later participant of its domain then hangs at start.
  ~ChildProcess() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGCONT);  // a stopped child cannot act on SIGTERM
    ::kill(pid_, SIGTERM);
    try {
      if (Wait(kGraceful).has_value()) return;
    } catch (const std::exception&) {
      // waitpid failed: fall through to SIGKILL.
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }

  static constexpr std::chrono::milliseconds kGraceful{5000};

  pid_t pid() const { return pid_; }

  /// Sends `signal` to the child.
  void Signal(int signal) const {
    if (pid_ > 0) {
      ::kill(pid_, signal);
    }
  }

  /// Waits for the child to end, up to `timeout`. @return its exit code, or -signal when a signal
  /// ended it, or nothing when it is still running after `timeout` (it is then left running).
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        if (WIFEXITED(status)) {
          return WEXITSTATUS(status);
        }
        return -WTERMSIG(status);
      }
      if (r < 0 && errno != EINTR) {
        throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
      }
      if (std::chrono::steady_clock::now() >= until) {
        return std::nullopt;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

 private:
  pid_t pid_ = -1;
};

/// The whole content of the file at `path` ("" when it cannot be read).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace deformd::testing
