#pragma once
// `coteach study`: the simulated teaching study (docs/study.md).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace coteach::cli {

class StudyCommand {
 public:
  explicit StudyCommand(CLI::App& app);
  bool selected() const;
  int run();

 private:
  CLI::App* cmd_ = nullptr;
  std::size_t participants_ = 113;
  std::uint64_t seed_ = 1;
  std::string out_;
  std::string config_;
  std::string policy_;
  std::string robot_;
  std::optional<std::size_t> cycles_;
  std::optional<std::size_t> retention_cycles_;
};

}  // namespace coteach::cli
