#pragma once
// A service binary run as a child process, for the bench tests and bench_dds. Every wait is
// bounded; a child still running when the object dies is killed, and a child gets SIGTERM when
// its parent dies (PR_SET_PDEATHSIG), so a failing or interrupted run leaves no process behind.
#include <fcntl.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace coteach::test {

class ChildProcess {
 public:
  /// Starts exe with args, stdout and stderr appended to log_path.
  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::string& log_path) {
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed for " + exe);
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(126);  // the parent died before prctl
      sigset_t none;  // the parent may block signals for its own signal thread
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(exe.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~ChildProcess() {
    // Politely first: a clean exit removes the process's shared-memory files.
    if (running() && !stop(SIGTERM, std::chrono::seconds(3))) {
      ::kill(pid_, SIGKILL);
      wait_exit(std::chrono::seconds(5));
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running() {
    if (status_) return false;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) status_ = st;
    return !status_;
  }

  /// Exit status (WEXITSTATUS, or 128 + signal) once exited within timeout, else nullopt.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() >= until) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return WIFEXITED(*status_) ? WEXITSTATUS(*status_) : 128 + WTERMSIG(*status_);
  }

  /// Sends sig and waits up to timeout for the exit; returns the exit status or nullopt.
  std::optional<int> stop(int sig, std::chrono::milliseconds timeout) {
    if (running()) ::kill(pid_, sig);
    return wait_exit(timeout);
  }

  /// WEXITSTATUS, or 128 + signal number; nullopt while running.
  std::optional<int> exit_code() {
    if (running()) return std::nullopt;
    return WIFEXITED(*status_) ? WEXITSTATUS(*status_) : 128 + WTERMSIG(*status_);
  }

  /// SIGTERM, then SIGKILL if it has not exited within timeout; returns the exit code.
  std::optional<int> terminate(std::chrono::milliseconds timeout) {
    if (running() && !stop(SIGTERM, timeout)) {
      ::kill(pid_, SIGKILL);
      wait_exit(std::chrono::seconds(5));
    }
    return exit_code();
  }

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

}  // namespace coteach::test
