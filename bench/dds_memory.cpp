// bench_dds, resident memory (docs/performance.md, "DDS services"): VmRSS / VmHWM of every
// service binary in a typical loopback deployment, read from /proc once it has settled.
#include <cstdio>
#include <fstream>
#include <mutex>

#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "dds_fixture.hpp"

namespace coteach::bench {

namespace {

/// A deployment directory: the robot file and a 6-demo dataset for ingest, an empty model store.
fs::path prepare_deployment(const Env& env, const fs::path& robot_file) {
  const fs::path dir = env.work / "deployment";
  fs::create_directories(dir / "data");
  fs::create_directories(dir / "store");
  fs::copy_file(robot_file, dir / "data" / "robot.yaml", fs::copy_options::overwrite_existing);
  sim::SimOptions opts;
  opts.demos = 6;
  opts.cycles = 3;
  opts.seed = 11;
  sim::write_dataset(dir / "data", sim::simulate_truck_loading(env.w.robot, opts), "robot.yaml");
  return dir;
}

/// The services' states and the policy server's active version, from rt/coteach/status.
class StatusWatch {
 public:
  explicit StatusWatch(dds::Participant& participant)
      : status_(participant, dds::topics::kStatus,
                [this](const msg::ServiceStatus& s, std::int64_t) {
                  std::lock_guard lock(mutex_);
                  states_[s.name()] = s.state();
                  if (s.name() == "policy_server") served_version_ = s.policy_version();
                }) {}
  bool up(const std::string& name) {
    std::lock_guard lock(mutex_);
    auto it = states_.find(name);
    return it != states_.end() &&
           (it->second == msg::SERVICE_RUNNING || it->second == msg::SERVICE_DEGRADED);
  }
  std::uint64_t served_version() {
    std::lock_guard lock(mutex_);
    return served_version_;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, msg::ServiceState> states_;
  std::uint64_t served_version_ = 0;  // the policy server's active version (from the trainer)
  ListenerReader<msg::ServiceStatusPubSubType> status_;  // last: its listener uses the above
};

struct Spec {
  std::string name, exe, body, note;
};

std::vector<Spec> deployment_specs(const ServiceExes& exe, const fs::path& dir,
                                   const fs::path& robot_file) {
  const std::string robot = "robot: " + robot_file.string() + "\n";
  return {
      {"policy_server", exe.policy_server,
       robot + "model_store: " + (dir / "store").string() + "\n",
       "serving the simulated robot at 25 Hz"},
      {"sim", exe.sim, robot + "cycles: 5\nloop: true\nwait_for_readers: 1\n",
       "replaying 5 cycles at 25 Hz"},
      {"display", exe.display,
       robot + "snapshot_file: " + (dir / "display.json").string() + "\nsnapshot_period_ms: 200\n",
       "snapshot every 200 ms"},
      {"ingest", exe.ingest, "dataset_dir: " + (dir / "data").string() + "\n",
       "owns and publishes a 6-demo dataset"},
      {"segmenter", exe.segmenter, "", "segmenting the dataset received over DDS"},
      {"trainer", exe.trainer, "model_store: " + (dir / "store").string() + "\n",
       "trained on the dataset received over DDS"},
  };
}

std::vector<std::unique_ptr<Child>> start_services(const Env& env, const std::vector<Spec>& specs,
                                                   const fs::path& dir, int domain) {
  std::vector<std::unique_ptr<Child>> children;
  for (const auto& s : specs) {
    const fs::path config = dir / (s.name + ".yaml");
    std::ofstream(config) << "name: " << s.name << "\n" << env.network_yaml(domain) << s.body;
    children.push_back(std::make_unique<Child>(fs::path(s.exe).filename().string(), s.exe,
                                               std::vector<std::string>{"--config",
                                                                        config.string()},
                                               dir / (s.name + ".log")));
  }
  return children;
}

/// Every running service RUNNING, then a trained policy served, then the plan's steady time.
void wait_steady(Env& env, StatusWatch& watch, const std::vector<Spec>& specs,
                 const std::vector<std::unique_ptr<Child>>& children) {
  wait_until(
      [&] {
        for (std::size_t i = 0; i < specs.size(); ++i) {
          if (children[i]->running() && !watch.up(specs[i].name)) return false;
        }
        return true;
      },
      20s);
  // Steady state: the trainer's policy reached the policy server, which serves the sim robot.
  if (!wait_until(
          [&] { return watch.served_version() > 0 || !children.front()->running(); }, 30s)) {
    env.report.warnings.push_back(
        "deployment: no trained policy reached the policy server within 30 s");
  }
  sleep_for(std::chrono::milliseconds(static_cast<int>(env.plan.memory_steady_s * 1000)));
}

void read_rows(Env& env, StatusWatch& watch, const std::vector<Spec>& specs,
               const std::vector<std::unique_ptr<Child>>& children) {
  for (std::size_t i = 0; i < specs.size(); ++i) {
    Child& c = *children[i];
    MemoryRow row{c.name(), specs[i].note, {}, ""};
    if (!c.running()) {
      row.error = "exited with code " + std::to_string(c.exit_code().value_or(-1)) + ": " +
                  tail_lines(c.log(), 2);
      env.report.failures.push_back(c.name() + " did not keep running: " + row.error);
    } else {
      row.mem = read_memory(c.pid());
      if (!watch.up(specs[i].name)) {
        env.report.warnings.push_back(c.name() + " never reported RUNNING on rt/coteach/status");
      }
    }
    env.report.memory.push_back(row);
  }
}

void stop_services(Env& env, const std::vector<std::unique_ptr<Child>>& children) {
  for (std::size_t i = 0; i < children.size(); ++i) {
    const bool was_running = env.report.memory[env.report.memory.size() - children.size() + i]
                                 .error.empty();
    const auto code = children[i]->terminate(3s);
    if (was_running && code != std::optional<int>(0)) {
      env.report.warnings.push_back(children[i]->name() + " exit code " +
                                    (code ? std::to_string(*code) : std::string("none")) +
                                    " on SIGTERM");
    }
  }
}

}  // namespace

/// All six services in a typical loopback deployment (simulated robot -> policy server ->
/// display; trainer and segmenter on a dataset; ingest waiting for demos) on their own domain.
void memory_phase(Env& env, const ServiceExes& exe, const fs::path& robot_file) {
  const int domain = env.opt.domain_base + 2;
  std::printf("resident memory: six services on domain %d, %.0f s steady\n", domain,
              env.plan.memory_steady_s);
  const fs::path dir = prepare_deployment(env, robot_file);
  dds::Participant participant(network(domain, env.shm()), "bench_memory");
  StatusWatch watch(participant);
  const std::vector<Spec> specs = deployment_specs(exe, dir, robot_file);
  const auto children = start_services(env, specs, dir, domain);
  wait_steady(env, watch, specs, children);
  read_rows(env, watch, specs, children);
  stop_services(env, children);
}

}  // namespace coteach::bench
