#pragma once
// The progress line of a long subcommand, on stderr: on a terminal one live line (rewritten with
// a carriage return, ended at the last step), otherwise one line every `every` steps and at the
// last ("report: 3/14 figure trajectories_001"), the form `coteach rehearse` prints.
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <string>
#include <utility>

namespace coteach::cli {

class ProgressLine {
 public:
  ProgressLine(std::string command, std::size_t total, std::size_t every = 1)
      : command_(std::move(command)), total_(total), every_(every ? every : 1),
        tty_(isatty(STDERR_FILENO) != 0) {}

  /// One more step done; `what` says which.
  void step(const std::string& what) {
    ++done_;
    if (tty_) {
      // Pad so that a shorter line covers the previous one.
      std::fprintf(stderr, "\r%s: %zu/%zu %-40s", command_.c_str(), done_, total_, what.c_str());
      if (done_ >= total_) std::fprintf(stderr, "\n");
    } else if (done_ % every_ == 0 || done_ >= total_) {
      std::fprintf(stderr, "%s: %zu/%zu %s\n", command_.c_str(), done_, total_, what.c_str());
    }
    std::fflush(stderr);
  }

 private:
  std::string command_;
  std::size_t total_ = 0, done_ = 0, every_ = 1;
  bool tty_ = false;
};

}  // namespace coteach::cli
