// coteach-site-peer: a participant for the site tests that plays an intruder (or, with the
// trainer's identity, a trainer handing over a policy). It publishes a policy model and/or
// instructions with the topic table's QoS and says in JSON what the middleware let it do.
//   coteach-site-peer --config FILE [--policy FILE --robot-name NAME --version N]
//                     [--instructions ROBOT_ID] [--seconds S]
// FILE is a service configuration (name, network; docs/config.md). The participant has no
// role, so only the site's permissions stand between it and a topic.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/wire/serving.hpp"

namespace {

namespace app = coteach::app;
namespace msg = coteach::msg;
using namespace std::chrono_literals;

msg::Instruction fake_instruction(const std::string& robot_id, std::uint64_t n) {
  msg::Instruction m;
  m.robot_id(robot_id);
  m.stamp(app::wall_time());
  m.source_sequence(n);
  m.policy_version(999);
  m.status(msg::INSTRUCTION_OK);
  m.instructed_primitive("3333");
  m.current_primitive("2222");
  m.confidence(1.0);
  return m;
}

template <class W, class... Args>
std::unique_ptr<W> try_writer(nlohmann::json& out, const std::string& key, Args&&... args) {
  try {
    auto w = std::make_unique<W>(std::forward<Args>(args)...);
    out[key] = "created";
    return w;
  } catch (const std::exception& e) {
    out[key] = std::string("refused: ") + e.what();
    return nullptr;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"coteach-site-peer: a participant that publishes a policy and instructions"};
  std::string config, policy_file, robot_name = "excavator-1-14", robot_id;
  std::uint64_t version = 999;
  double seconds = 5.0;
  cli.add_option("--config", config, "configuration (name, network)")->required();
  cli.add_option("--policy", policy_file, "policy file to publish on rt/coteach/policy/model");
  cli.add_option("--robot-name", robot_name, "robot_name of the policy model");
  cli.add_option("--version", version, "version of the policy model");
  cli.add_option("--instructions", robot_id, "publish instructions for this robot id at 25 Hz");
  cli.add_option("--seconds", seconds, "how long to publish [s]");
  CLI11_PARSE(cli, argc, argv);

  nlohmann::json out;
  try {
    coteach::app::CommonConfig common;
    coteach::app::LaunchOptions options;
    options.config = config;
    coteach::app::ConfigMap map = coteach::app::load_config(options, common, "peer");
    map.finish();
    coteach::dds::Participant participant(common.network, common.name);
    out["participant"] = "created";
    std::unique_ptr<coteach::dds::Writer<coteach::msg::PolicyModelPubSubType>> policy;
    std::unique_ptr<coteach::dds::Writer<coteach::msg::InstructionPubSubType>> instructions;
    std::string text;
    if (!policy_file.empty()) {
      std::ifstream in(policy_file);
      std::stringstream buf;
      buf << in.rdbuf();
      text = buf.str();
      policy = try_writer<coteach::dds::Writer<coteach::msg::PolicyModelPubSubType>>(out, "policy_writer",
                                                                   participant,
                                                                   coteach::dds::topics::kPolicyModel);
    }
    if (!robot_id.empty()) {
      instructions = try_writer<coteach::dds::Writer<coteach::msg::InstructionPubSubType>>(
          out, "instruction_writer", participant, coteach::dds::topics::kInstruction);
    }
    int policy_matched = 0, instruction_matched = 0;
    std::uint64_t policies = 0, sent = 0;
    const auto until = coteach::dds::Clock::now() + std::chrono::duration_cast<coteach::dds::Clock::duration>(
                                               std::chrono::duration<double>(seconds));
    while (coteach::dds::Clock::now() < until) {
      if (policy) {
        policy_matched = std::max(policy_matched, policy->matched());
        // Written once a second: a latest-value topic keeps it for late joiners anyway.
        if (sent % 25 == 0 &&
            policy->write(coteach::wire::policy_message(robot_name, version, text, "trainer",
                                               coteach::app::wall_time())) ==
                ReturnCode_t::RETCODE_OK) {
          ++policies;
        }
      }
      if (instructions) {
        instruction_matched = std::max(instruction_matched, instructions->matched());
        instructions->write(fake_instruction(robot_id, sent));
      }
      ++sent;
      std::this_thread::sleep_for(40ms);
    }
    if (policy) policy->wait_for_acknowledgments(3s);
    out["policy_matched_max"] = policy_matched;
    out["instruction_matched_max"] = instruction_matched;
    out["policies_written"] = policies;
    out["instructions_written"] = instructions ? sent : 0;
  } catch (const std::exception& e) {
    out["error"] = e.what();
  }
  std::cout << out.dump() << std::endl;
  return out.contains("error") ? 1 : 0;
}
