#pragma once
// `coteach rehearse`: a pure follower works the simulated plant on the instructions alone
// (docs/cli.md, docs/study.md "Rehearsal").
#include <CLI/CLI.hpp>
#include <string>

#include "coteach/study/rehearsal.hpp"

namespace coteach::cli {

class RehearseCommand {
 public:
  explicit RehearseCommand(CLI::App& app);
  bool selected() const;
  int run();

 private:
  CLI::App* cmd_ = nullptr;
  std::string policy_;
  std::string robot_;
  std::string demos_;
  std::string world_ = "excavator";
  std::string trace_;
  bool json_ = false;
  study::RehearsalConfig config_;
};

}  // namespace coteach::cli
