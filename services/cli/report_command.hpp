#pragma once
// `coteach report MANIFEST POLICY --out DIR [--heldout MANIFEST]`: what the policy learned from
// the dataset, for people: DIR/report.html and its figures in DIR/figures (docs/report.md).
#include <CLI/CLI.hpp>

#include <string>

namespace coteach::cli {

class ReportCommand {
 public:
  explicit ReportCommand(CLI::App& app);
  bool selected() const;
  int run();

 private:
  CLI::App* cmd_ = nullptr;
  std::string manifest_;
  std::string policy_;
  std::string out_;
  std::string heldout_;
};

}  // namespace coteach::cli
