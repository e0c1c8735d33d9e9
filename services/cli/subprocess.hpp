#pragma once
// Runs a Debian program (gnuplot, openssl) with an argument vector: no shell, so no quoting
// problems and nothing a file name can inject.
#include <filesystem>
#include <string>
#include <vector>

namespace coteach::cli {

struct ProgramResult {
  int exit_code = 0;       ///< the program's exit status (128 + signal when killed)
  std::string output;      ///< what it wrote to stderr and stdout, cut to 16 kB
};

/// Runs argv[0] (looked up on PATH) in `dir` and waits for it. Throws std::runtime_error when
/// the program cannot be started, naming the Debian package `package` when it is not installed.
ProgramResult run_program(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                          const std::string& package);

/// run_program, and a non-zero exit becomes std::runtime_error with the program's output.
void run_program_checked(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                         const std::string& package);

}  // namespace coteach::cli
