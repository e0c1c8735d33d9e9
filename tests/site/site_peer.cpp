// coteach-site-peer: a participant for the site tests and the site bench. It has no role, so
// only the site's permissions stand between it and a topic; it reports in JSON (its last
// stdout line) what the middleware let it do. Three modes:
//   --policy FILE --version N [--instructions ROBOT_ID] --seconds S
//       publish a policy once a second (and instructions at 25 Hz): an intruder
//   --policy FILE --version N --once
//       wait until a policy server matches, publish once, report the wall time: a hand-over
//   --states MANIFEST --robot-id ID --samples N --rate HZ
//       play the manifest's first demo as a robot and time each state's instruction
// --config FILE is a service configuration (name, network; docs/config.md).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/wire/serving.hpp"

namespace coteach {
namespace {

using namespace std::chrono_literals;

struct Options {
  std::string config, policy_file, robot_name = "excavator-1-14", robot_id, states;
  std::uint64_t version = 999;
  double seconds = 5.0;
  bool once = false;
  int samples = 500;
  double rate = 25.0;
};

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

template <class PubSub>
std::unique_ptr<dds::Writer<PubSub>> writer_or_refusal(nlohmann::json& out, const std::string& key,
                                                       dds::Participant& p, dds::Topic<PubSub> t) {
  try {
    auto w = std::make_unique<dds::Writer<PubSub>>(p, t);
    out[key] = "created";
    return w;
  } catch (const std::exception& e) {
    out[key] = std::string("refused: ") + e.what();
    return nullptr;
  }
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

void intrude(const Options& o, dds::Participant& participant, nlohmann::json& out) {
  std::unique_ptr<dds::Writer<msg::PolicyModelPubSubType>> policy;
  std::unique_ptr<dds::Writer<msg::InstructionPubSubType>> instructions;
  const std::string text = o.policy_file.empty() ? "" : read_text(o.policy_file);
  if (!o.policy_file.empty()) {
    policy = writer_or_refusal(out, "policy_writer", participant, dds::topics::kPolicyModel);
  }
  if (!o.robot_id.empty()) {
    instructions =
        writer_or_refusal(out, "instruction_writer", participant, dds::topics::kInstruction);
  }
  int policy_matched = 0, instruction_matched = 0;
  std::uint64_t policies = 0, sent = 0;
  const auto until = dds::Clock::now() + std::chrono::duration_cast<dds::Clock::duration>(
                                             std::chrono::duration<double>(o.seconds));
  while (dds::Clock::now() < until) {
    if (policy) {
      policy_matched = std::max(policy_matched, policy->matched());
      // Once a second: a latest-value topic keeps it for late joiners anyway.
      if (sent % 25 == 0 &&
          policy->write(wire::policy_message(o.robot_name, o.version, text, "trainer",
                                             app::wall_time())) == ReturnCode_t::RETCODE_OK) {
        ++policies;
      }
    }
    if (instructions) {
      instruction_matched = std::max(instruction_matched, instructions->matched());
      instructions->write(fake_instruction(o.robot_id, sent));
    }
    ++sent;
    std::this_thread::sleep_for(40ms);
  }
  if (policy) policy->wait_for_acknowledgments(3s);
  out["policy_matched_max"] = policy_matched;
  out["instruction_matched_max"] = instruction_matched;
  out["policies_written"] = policies;
  out["instructions_written"] = instructions ? sent : 0;
}

void hand_over(const Options& o, dds::Participant& participant, nlohmann::json& out) {
  auto policy = writer_or_refusal(out, "policy_writer", participant, dds::topics::kPolicyModel);
  if (!policy) return;
  out["matched"] = policy->wait_for_matched(1, 30s);
  // A running trainer is long connected: let the reader's side of the match (and, secured,
  // the exchange of crypto tokens) complete, or the first sample waits for a repair.
  std::this_thread::sleep_for(2s);
  const auto message =
      wire::policy_message(o.robot_name, o.version, read_text(o.policy_file), "trainer", 0.0);
  out["written_at"] = app::wall_time();  // [s] Unix time, just before the write
  out["written"] = policy->write(message) == ReturnCode_t::RETCODE_OK;
  out["acknowledged"] = policy->wait_for_acknowledgments(10s);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void play_robot(const Options& o, dds::Participant& participant, nlohmann::json& out) {
  const io::Dataset data = io::load_dataset(o.states);
  const Demonstration& demo = data.demos.front();
  dds::Writer<msg::TaskConfigPubSubType> task(participant, dds::topics::kTaskConfig);
  dds::Writer<msg::RobotStatePubSubType> states(participant, dds::topics::kLiveState);
  dds::Reader<msg::InstructionPubSubType> answers(participant, dds::topics::kInstruction, 4096);
  std::mutex mutex;
  std::map<std::uint64_t, dds::Clock::time_point> sent_at;  // guarded by mutex
  std::vector<double> rtt_us;
  std::map<std::uint64_t, double> first_seen;  // policy version -> wall time [s]
  std::uint64_t answered = 0;
  auto drain = [&] {
    while (auto m = answers.try_take()) {
      if (m->robot_id() != o.robot_id || m->status() != msg::INSTRUCTION_OK) continue;
      const auto now = dds::Clock::now();
      first_seen.emplace(m->policy_version(), app::wall_time());
      std::lock_guard lock(mutex);
      auto it = sent_at.find(m->source_sequence());
      if (it == sent_at.end()) continue;
      rtt_us.push_back(std::chrono::duration<double, std::micro>(now - it->second).count());
      sent_at.erase(it);
      ++answered;
    }
  };
  out["matched"] = states.wait_for_matched(1, 30s) && answers.wait_for_matched(1, 30s);
  task.write(wire::task_message(o.robot_id, 1, demo.objects, app::wall_time()));
  std::this_thread::sleep_for(1s);  // the task configuration reaches the server first
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / o.rate));
  auto next = dds::Clock::now();
  for (int i = 0; i < o.samples; ++i) {
    const std::size_t k = static_cast<std::size_t>(i) % demo.size();
    auto m = wire::state_message(o.robot_id, demo, k, 0.0, static_cast<std::uint64_t>(i + 1));
    m.stamp(app::wall_time());
    {
      std::lock_guard lock(mutex);
      sent_at[m.sequence_number()] = dds::Clock::now();
    }
    states.write(m);
    next += period;
    while (dds::Clock::now() < next) {
      drain();
      std::this_thread::sleep_for(1ms);
    }
  }
  const auto end = dds::Clock::now() + 1s;
  while (dds::Clock::now() < end) {
    drain();
    std::this_thread::sleep_for(1ms);
  }
  out["sent"] = o.samples;
  out["answered"] = answered;
  out["rtt_us"] = {{"p50", percentile(rtt_us, 0.5)}, {"p99", percentile(rtt_us, 0.99)},
                   {"max", percentile(rtt_us, 1.0)}};
  nlohmann::json versions = nlohmann::json::object();
  for (const auto& [v, t] : first_seen) versions[std::to_string(v)] = t;
  out["first_seen"] = versions;
}

int run(int argc, char** argv) {
  CLI::App cli{"coteach-site-peer: a participant of the site tests and the site bench"};
  Options o;
  cli.add_option("--config", o.config, "configuration (name, network)")->required();
  cli.add_option("--policy", o.policy_file, "policy file to publish on rt/coteach/policy/model");
  cli.add_option("--robot-name", o.robot_name, "robot_name of the policy model");
  cli.add_option("--version", o.version, "version of the policy model");
  cli.add_flag("--once", o.once, "publish the policy once a policy server matched");
  cli.add_option("--instructions", o.robot_id, "publish instructions for this robot id at 25 Hz");
  cli.add_option("--seconds", o.seconds, "how long to publish [s]");
  cli.add_option("--states", o.states, "play this dataset's first demo as a robot");
  cli.add_option("--robot-id", o.robot_id, "robot id of the played states");
  cli.add_option("--samples", o.samples, "states to play");
  cli.add_option("--rate", o.rate, "states per second [Hz]");
  CLI11_PARSE(cli, argc, argv);

  nlohmann::json out;
  try {
    app::CommonConfig common;
    app::LaunchOptions options;
    options.config = o.config;
    app::ConfigMap map = app::load_config(options, common, "peer");
    map.finish();
    dds::Participant participant(common.network, common.name);
    out["participant"] = "created";
    if (!o.states.empty()) {
      play_robot(o, participant, out);
    } else if (o.once) {
      hand_over(o, participant, out);
    } else {
      intrude(o, participant, out);
    }
  } catch (const std::exception& e) {
    out["error"] = e.what();
  }
  std::cout << out.dump() << std::endl;
  return out.contains("error") ? 1 : 0;
}

}  // namespace
}  // namespace coteach

int main(int argc, char** argv) { return coteach::run(argc, argv); }
