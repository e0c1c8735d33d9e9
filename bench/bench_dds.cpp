// bench_dds: latency, throughput, hot-swap latency and resident memory of the DDS services, in
// one run on one machine (docs/performance.md, "DDS services").
//
//  1. raw round trip: this process and an echo peer in another process (this binary re-executed
//     with --echo) exchange an Instruction-sized message: ping with the live-state QoS, pong with
//     the instruction QoS, the same recipes the policy server uses in and out;
//  2. policy-server round trip: the real coteach-policy-server as a child process, a policy
//     trained here and published on rt/coteach/policy/model, a task configuration published; every
//     RobotState sample sent is matched with the Instruction that answers it (source_sequence);
//  3. both at 25 Hz and along a rate ramp (highest rate answered without loss);
//  4. hot swap: policy published -> first instruction carrying its version, while streaming;
//  5. VmRSS / VmHWM of every service binary in a typical loopback deployment.
//
// This file is the command (options, work directory, order of the phases); 1-3 are in
// dds_round_trip.cpp, 4 in dds_hot_swap.cpp, 5 in dds_memory.cpp, the table and JSON in
// dds_report.cpp, what they share in dds_fixture.hpp / dds_fixture.cpp.
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "coteach/version.hpp"
#include "dds_fixture.hpp"

namespace coteach::bench {
namespace {

struct Command {
  Options opt;
  bool echo = false;
  std::string echo_mode = "listener";
  bool version = false;
};

void add_options(CLI::App& cli, Command& c) {
  Options& opt = c.opt;
  cli.add_flag("--quick", opt.quick, "short smoke run (about 15 s) instead of the full bench");
  cli.add_flag("--check", opt.check,
               "exit 1 on loss at 25 Hz, an unserved policy version or a process that does not "
               "start (never on timing)");
  cli.add_option("--json", opt.json, "also write the figures to this file as JSON");
  cli.add_option("--domain-base", opt.domain_base,
                 "DDS domains used: this one (raw), +1 (policy server), +2 (deployment)")
      ->check(CLI::Range(0, 230));
  cli.add_option("--transport", opt.transport,
                 "udp: UDP on 127.0.0.1 only (the services' default); shm: plus shared memory")
      ->check(CLI::IsMember({"shm", "udp"}));
  cli.add_option("--work-dir", opt.work_dir,
                 "directory for configurations and service logs (default: a new one in /tmp)");
  cli.add_flag("--keep", opt.keep, "keep the work directory");
  cli.add_flag("--dump", opt.dump,
               "write <path>.csv (sequence, send and answer time [ns]) into the work directory");
  cli.add_option("--phases", opt.phases, "phases to run (default all): raw, server, memory")
      ->delimiter(',')
      ->check(CLI::IsMember({"raw", "server", "memory"}));
  cli.add_option("--steady-seconds", opt.steady_s,
                 "[s] length of the 25 Hz runs (default 30, quick 2)");
  cli.add_flag("--echo", c.echo, "internal: run the echo peer of the raw round trip");
  cli.add_option("--echo-mode", c.echo_mode, "internal: listener or thread")
      ->check(CLI::IsMember({"listener", "thread"}));
  cli.add_flag("--version", c.version, "print the version and exit");
}

fs::path make_work_dir(const Options& opt) {
  if (opt.work_dir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "bench_dds.XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    return tmpl;
  }
  fs::create_directories(opt.work_dir);
  return opt.work_dir;
}

/// The workload, then the phases asked for, in order.
void measure(Env& env, const fs::path& robot_file) {
  const Options& opt = env.opt;
  const ServiceExes exes{COTEACH_POLICY_SERVER_EXE, COTEACH_SIM_EXE,       COTEACH_DISPLAY_EXE,
                         COTEACH_INGEST_EXE,        COTEACH_SEGMENTER_EXE, COTEACH_TRAINER_EXE};
  env.w = make_workload(robot_file);
  std::ofstream(env.work / "policy.yaml") << env.w.policy_text;
  std::printf("workload: policy trained (%zu B), Instruction %zu B, RobotState %zu B "
              "(serialised)\n",
              env.w.policy_bytes, env.w.instruction_bytes, env.w.state_bytes);
  std::printf("policy validation (PolicySwitch::offer, in process): p50 %.2f ms, max %.2f ms\n",
              env.w.offer_ms.p50, env.w.offer_ms.max);
  auto wanted = [&](const char* phase) {
    return std::find(opt.phases.begin(), opt.phases.end(), phase) != opt.phases.end();
  };
  if (!g_stop.load() && (wanted("raw") || wanted("server"))) {
    dds_phases(env, wanted("raw"), wanted("server"), exes.policy_server, robot_file);
  }
  if (!g_stop.load() && wanted("memory")) memory_phase(env, exes, robot_file);
}

void remove_work_dir(const Env& env) {
  std::error_code ec;
  fs::remove_all(env.work, ec);
}

/// The whole bench; its exit status.
int run_bench(Env& env, const std::string& command) {
  const Options& opt = env.opt;
  env.work = make_work_dir(opt);
  const fs::path robot_file = fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml";
  const std::string load_start = load_average();
  std::printf("bench_dds %s (%s), transport %s, domains %d-%d, work dir %s, load average %s\n",
              kVersion, opt.quick ? "quick" : "full", opt.transport.c_str(), opt.domain_base,
              opt.domain_base + 2, env.work.c_str(), load_start.c_str());
  const auto t0 = Clock::now();
  measure(env, robot_file);
  const std::string load_end = load_average();
  if (g_stop.load()) {
    std::printf("interrupted\n");
    if (!opt.keep && opt.work_dir.empty()) remove_work_dir(env);
    return 130;
  }
  print_summary(env);
  std::printf("total %.1f s, load average at the end %s\n",
              std::chrono::duration<double>(Clock::now() - t0).count(), load_end.c_str());
  if (!opt.json.empty()) {
    std::ofstream(opt.json) << make_json(env, command, load_start, load_end).dump(2) << "\n";
  }
  if (!opt.keep && opt.work_dir.empty() && env.report.failures.empty()) {
    remove_work_dir(env);
  } else {
    std::printf("logs in %s\n", env.work.c_str());
  }
  return opt.check && !env.report.failures.empty() ? 1 : 0;
}

}  // namespace
}  // namespace coteach::bench

int main(int argc, char** argv) {
  using namespace coteach::bench;
  using coteach::kVersion;
  Command c;
  CLI::App cli{
      "bench_dds: round trip (raw Fast DDS and through coteach-policy-server), sustained rate, "
      "hot-swap latency and resident memory of the DDS services; prints a table"};
  add_options(cli, c);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : 2;  // usage errors: status 2, as every binary of the project
  }
  if (c.version) {
    std::printf("bench_dds %s\n", kVersion);
    return 0;
  }
  ::unsetenv("ROS_DISCOVERY_SERVER");  // the bench must not depend on the machine's DDS setup
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (c.echo) {
    try {
      return run_echo(c.opt.domain_base, c.opt.transport == "shm", c.echo_mode);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_dds --echo: %s\n", e.what());
      return 1;
    }
  }
  install_signal_handlers();
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines appear as they happen
  ::prctl(PR_SET_TIMERSLACK, 1UL);  // [ns] precise send schedule at kHz rates

  std::string command = "bench_dds";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  Env env;
  env.opt = c.opt;
  env.plan = make_plan(c.opt);
  env.self_exe = fs::read_symlink("/proc/self/exe").string();
  try {
    return run_bench(env, command);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dds: %s\n", e.what());
    return 1;
  }
}
