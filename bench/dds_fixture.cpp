// bench_dds's shared fixture: waits, child processes, round-trip bookkeeping, the workload and
// the policy-server path (dds_fixture.hpp).
#include "dds_fixture.hpp"

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "coteach/core/inference.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/wire/serving.hpp"
#include "policy_server_node.hpp"

namespace coteach::bench {

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop.store(true); }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

/// Sleeps up to `d` in small steps; returns false when a stop was requested.
bool sleep_for(std::chrono::milliseconds d) {
  const auto until = Clock::now() + d;
  while (Clock::now() < until) {
    if (g_stop.load()) return false;
    std::this_thread::sleep_for(std::min<Clock::duration>(until - Clock::now(), 20ms));
  }
  return !g_stop.load();
}

/// Waits (bounded, interruptible) until pred() holds.
bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!pred()) {
    if (g_stop.load() || Clock::now() >= until) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The last non-empty lines of a log, for error reports.
std::string tail_lines(const fs::path& p, std::size_t n) {
  std::vector<std::string> lines;
  std::istringstream in(read_text(p));
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string out;
  for (std::size_t i = lines.size() > n ? lines.size() - n : 0; i < lines.size(); ++i) {
    out += (out.empty() ? "" : " | ") + lines[i];
  }
  return out;
}

Memory read_memory(pid_t pid) {
  Memory m;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss_kib = std::atoll(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) m.hwm_kib = std::atoll(line.c_str() + 6);
  }
  return m;
}

dds::NetworkConfig network(int domain, bool shm) {
  dds::NetworkConfig n;
  n.domain = domain;
  n.shm = shm;
  return n;
}

/// Nearest-rank percentiles.
Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  p.p50 = rank(0.50);
  p.p99 = rank(0.99);
  p.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  p.mean = sum / static_cast<double>(v.size());
  return p;
}

/// One result from several blocks at the same rate (percentiles over the union).
StreamResult merge(const std::vector<StreamResult>& blocks) {
  StreamResult m = blocks.front();
  m.rtts.clear();
  m.sent = m.lost = 0;
  double achieved = 0;
  for (const auto& b : blocks) {
    m.sent += b.sent;
    m.lost += b.lost;
    m.rtts.insert(m.rtts.end(), b.rtts.begin(), b.rtts.end());
    achieved += b.achieved_hz * static_cast<double>(b.sent);
  }
  m.achieved_hz = m.sent > 0 ? achieved / static_cast<double>(m.sent) : 0;
  m.rtt_us = percentiles(m.rtts);
  return m;
}

/// Waits up to `timeout` for the answers of [first, last), then fills r's counts and RTTs.
void collect(StreamResult& r, const Tracker& tracker, std::uint64_t first, std::uint64_t last,
             std::chrono::milliseconds timeout) {
  r.sent = static_cast<std::size_t>(last - first);
  wait_until([&] { return tracker.all_answered(first, last); }, timeout);
  const auto timeout_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  std::vector<double> rtt;
  for (std::uint64_t s = first; s < last; ++s) {
    const std::int64_t recv = tracker.received(s);
    if (recv == 0 || recv - tracker.sent(s) > timeout_ns) {
      ++r.lost;
    } else {
      rtt.push_back(static_cast<double>(recv - tracker.sent(s)) / 1000.0);
    }
  }
  r.rtt_us = percentiles(rtt);
  r.rtts = std::move(rtt);
  if (r.sent > 1) {
    r.achieved_hz = static_cast<double>(r.sent - 1) * 1e9 /
                    static_cast<double>(tracker.sent(last - 1) - tracker.sent(first));
  }
}

/// Streams `count` samples at `rate_hz` (send(seq) writes one), then waits up to `timeout` for
/// the last answers. Deadline-scheduled: a late wakeup sends at once, the schedule does not slip.
StreamResult stream(const std::string& path, Tracker& tracker, double rate_hz, std::size_t count,
                    const std::function<void(std::uint64_t)>& send,
                    std::chrono::milliseconds timeout) {
  StreamResult r;
  r.path = path;
  r.rate_hz = rate_hz;
  const std::uint64_t first = tracker.next();
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / rate_hz));
  const auto start = Clock::now() + 2ms;
  for (std::size_t i = 0; i < count && !g_stop.load(); ++i) {
    std::this_thread::sleep_until(start + period * static_cast<std::int64_t>(i));
    send(tracker.stamp_send());
  }
  const std::uint64_t last = tracker.next();
  collect(r, tracker, first, last, timeout);
  return r;
}

/// Streams at rate until an answer arrives (plus `settle` more samples); false when none came.
bool warm_up(Tracker& tracker, const std::function<void(std::uint64_t)>& send,
             std::chrono::milliseconds timeout, std::size_t settle) {
  const std::uint64_t first = tracker.next();
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until && !g_stop.load()) {
    send(tracker.stamp_send());
    std::this_thread::sleep_for(40ms);
    bool answered = false;
    for (std::uint64_t s = first; s < tracker.next() && !answered; ++s) {
      answered = tracker.received(s) != 0;
    }
    if (answered) {
      for (std::size_t i = 0; i < settle && !g_stop.load(); ++i) {
        send(tracker.stamp_send());
        std::this_thread::sleep_for(10ms);
      }
      return sleep_for(200ms);
    }
  }
  return false;
}

msg::PolicyModel policy_message(const Workload& w, std::uint64_t version) {
  return wire::policy_message(w.robot.name, version, w.policy_text, "bench_dds", 0.0);
}

msg::TaskConfig task_message(const Demonstration& demo) {
  return wire::task_message(kRobotId, 1, demo.objects, 0.0);
}

/// Trains a policy on simulated truck loading (6 demos of 3 cycles, a typical small dataset),
/// replays a held-out demo through the Instructor and keeps an instruction from its middle.
Workload make_workload(const fs::path& robot_file) {
  Workload w;
  w.robot = io::load_robot(robot_file);
  sim::SimOptions opts;
  opts.demos = 6;
  opts.cycles = 3;
  opts.seed = 7;
  const sim::SimulatedDataset data = sim::simulate_truck_loading(w.robot, opts);
  std::vector<Demonstration> demos;
  for (const auto& d : data.demos) demos.push_back(d.demo);
  InstructionPolicy policy = train_policy(w.robot, demos, PolicyParams{});
  policy.robot_hash = io::robot_hash(w.robot);
  w.policy_text = io::policy_to_yaml(policy);
  sim::SimOptions held_out = opts;
  held_out.demos = 1;
  held_out.seed = 8;
  w.demo = sim::simulate_truck_loading(w.robot, held_out).demos.front().demo;

  const InstructionPolicy parsed = io::parse_policy(w.policy_text, "bench", &w.robot);
  Instructor instructor(parsed, w.robot, "iso");
  instructor.reset(objects_in_policy_order(parsed, w.demo.objects).value());
  const std::size_t keep = w.demo.size() / 2;
  for (std::size_t i = 0; i <= keep; ++i) {
    const Eigen::VectorXd v = w.demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
    const Eigen::VectorXd q = w.demo.position.row(static_cast<Eigen::Index>(i)).transpose();
    instructor.step(w.demo.time[i], q.data(), v.data());
  }
  msg::Instruction& m = w.instruction;
  m.robot_id(kRobotId);
  m.stamp(1.7e9);
  m.source_stamp(w.demo.time[keep]);
  m.policy_version(1);
  m.policy_hash(policy_message(w, 1).content_hash());
  m.status(msg::INSTRUCTION_OK);
  policy_server::fill_instruction(instructor.last(), w.robot, *w.robot.find_pattern("iso"),
                                  instructor.policy().object_names, m);
  w.instruction_bytes = serialized_size<msg::InstructionPubSubType>(m);
  msg::RobotState s = wire::state_message(kRobotId, w.demo, keep, 0.0, 0);
  s.stamp(1.0);
  s.sequence_number(1);
  w.state_bytes = serialized_size<msg::RobotStatePubSubType>(s);
  w.policy_bytes = w.policy_text.size();
  // What a swap costs the server's thread before any DDS: validation of the offered text.
  std::vector<double> offer;
  const std::string hash = policy_message(w, 1).content_hash();
  for (std::uint64_t v = 1; v <= 7; ++v) {
    policy_server::PolicySwitch sw(w.robot, 8);
    const auto t = Clock::now();
    const auto r = sw.offer(v, w.policy_text, "bench", hash);
    offer.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    if (!r.ok) throw std::runtime_error("trained policy rejected: " + r.message);
  }
  w.offer_ms = percentiles(offer);
  return w;
}

Plan make_plan(const Options& o) {
  Plan p;
  if (o.quick) {
    p.steady_s = 2;
    p.ramp_step_s = 0.5;
    p.ramp_hz = {100, 1000};
    p.swaps = 5;
    p.memory_steady_s = 1;
    p.swap_pause_ms = 60;
  }
  if (o.steady_s > 0) p.steady_s = o.steady_s;
  return p;
}

std::size_t samples(double rate_hz, double seconds) {
  return static_cast<std::size_t>(std::llround(rate_hz * seconds));
}

nlohmann::json to_json(const Percentiles& p) {
  return {{"n", p.n}, {"p50", p.p50}, {"p99", p.p99}, {"max", p.max}, {"mean", p.mean}};
}

nlohmann::json to_json(const StreamResult& r) {
  return {{"path", r.path},           {"rate_hz", r.rate_hz}, {"achieved_hz", r.achieved_hz},
          {"sent", r.sent},           {"lost", r.lost},       {"rtt_us", to_json(r.rtt_us)}};
}

void print_stream(const StreamResult& r) {
  std::printf("  %-14s %7.0f Hz (sent at %7.0f Hz)  n=%6zu lost=%4zu  p50 %8.1f  p99 %8.1f  "
              "max %9.1f µs\n",
              r.path.c_str(), r.rate_hz, r.achieved_hz, r.sent, r.lost, r.rtt_us.p50,
              r.rtt_us.p99, r.rtt_us.max);
  std::fflush(stdout);
}

ServerPath::ServerPath(Env& env, dds::Participant& p, const std::string& exe,
                       const fs::path& robot_file)
    : name_("policy-server"),
      tracker_(1'000'000, 1024),
      instructions_(p, dds::topics::kInstruction,
                    [this](const msg::Instruction& m, std::int64_t t) {
                      if (m.status() == msg::INSTRUCTION_OK) {
                        tracker_.on_answer(m.source_sequence(), m.policy_version(), t);
                      }
                    }),
      states_(p, dds::topics::kLiveState, dds::qos::Tuning{kStateDeadline}),
      tasks_(p, dds::topics::kTaskConfig),
      models_(p, dds::topics::kPolicyModel),
      env_(env) {
  for (std::size_t i = 0; i < env.w.demo.size(); ++i) {
    pool_.push_back(wire::state_message(kRobotId, env.w.demo, i, 0.0, 0));
  }
  // Durable: the server receives both when it matches.
  tasks_.write(task_message(env.w.demo));
  models_.write(policy_message(env.w, 1));
  const fs::path config = env.work / "ps.yaml";
  std::ofstream(config) << "name: bench_ps\n"
                        << env.network_yaml(p.config().domain)
                        << "robot: " << robot_file.string() << "\n"
                        << "state_deadline_ms: " << kStateDeadline.count() << "\n";
  server_ = std::make_unique<Child>("coteach-policy-server", exe,
                                    std::vector<std::string>{"--config", config.string()},
                                    env.work / "ps.log");
}

void stop_peer(Env& env, Child& c) {
  const auto code = c.terminate(3s);
  if (code != std::optional<int>(0)) {
    env.report.warnings.push_back(c.name() + " exit code " +
                                  (code ? std::to_string(*code) : std::string("none")) +
                                  " on SIGTERM: " + tail_lines(c.log(), 2));
  }
}

}  // namespace coteach::bench
