#include "subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace coteach::cli {

ProgramResult run_program(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                          const std::string& package) {
  if (argv.empty()) throw std::invalid_argument("run_program: no program");
  // The program's output goes to an unlinked temporary file (no pipe to drain while waiting).
  char name[] = "/tmp/coteach-program-XXXXXX";
  const int out_fd = mkstemp(name);
  if (out_fd < 0) {
    throw std::runtime_error(std::string("cannot make a temporary file: ") + std::strerror(errno));
  }
  unlink(name);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    close(out_fd);
    if (rc == ENOENT) {
      throw std::runtime_error(argv[0] + " not found on PATH (Debian: apt-get install " + package +
                               ")");
    }
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      close(out_fd);
      throw std::runtime_error("waiting for " + argv[0] + " failed");
    }
  }
  ProgramResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  lseek(out_fd, 0, SEEK_SET);
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(out_fd, buf, sizeof buf)) > 0 && result.output.size() < 16384) {
    result.output.append(buf, static_cast<std::size_t>(n));
  }
  close(out_fd);
  return result;
}

void run_program_checked(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                         const std::string& package) {
  const ProgramResult r = run_program(argv, dir, package);
  if (r.exit_code != 0) {
    std::string line;
    for (const auto& a : argv) line += (line.empty() ? "" : " ") + a;
    throw std::runtime_error(line + " failed (exit " + std::to_string(r.exit_code) + "): " +
                             r.output);
  }
}

}  // namespace coteach::cli
