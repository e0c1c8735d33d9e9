#pragma once
// `coteach rehearse`: a pure follower works the simulated plant on the instructions alone
// (docs/cli.md, docs/study.md "Rehearsal").
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/sim/world.hpp"
#include "coteach/study/rehearsal.hpp"

namespace coteach::cli {

class RehearseCommand {
 public:
  explicit RehearseCommand(CLI::App& app);
  bool selected() const;
  int run();

 private:
  /// The world named by --world, or the excavator world of --robot (owned by own).
  const sim::World& resolve_world(std::unique_ptr<sim::World>& own) const;
  /// The demonstrations whose mean cycle is the reference, and their description.
  std::vector<Demonstration> reference_demos(const sim::World& world,
                                             std::string& reference) const;
  nlohmann::ordered_json result_json(const study::RehearsalResult& r,
                                     const study::DemoReference& experts, const std::string& world,
                                     const std::string& reference) const;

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
