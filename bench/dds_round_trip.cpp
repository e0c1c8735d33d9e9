// bench_dds, round trip and sustained rate (docs/performance.md, "DDS services"):
//  - raw: this process and an echo peer in another process (this binary re-executed with
//    --echo) exchange an Instruction-sized message: ping with the live-state QoS, pong with the
//    instruction QoS, the same recipes the policy server uses in and out;
//  - policy-server: the real coteach-policy-server as a child process, a policy trained here and
//    published on rt/coteach/policy/model, a task configuration published; every RobotState
//    sample sent is matched with the Instruction that answers it (source_sequence);
//  - both at 25 Hz and along a rate ramp (highest rate answered without loss).
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <thread>

#include "dds_fixture.hpp"

namespace coteach::bench {

// ---------------------------------------------------------------------------------------------
// Echo peer (bench_dds --echo): the raw round trip's other process.

/// listener: answers in the ping reader's listener (pure Fast DDS, the floor);
/// thread: the listener only queues and wakes a thread that answers, the structure of every
/// service (dds::Reader queue + dds::Wakeup), to show what that hand-off costs.
int run_echo(int domain, bool shm, const std::string& mode) {
  install_signal_handlers();
  dds::Participant participant(network(domain, shm), "bench_echo");
  const std::string ping_topic = std::string(kPingTopic) + "_" + mode;
  dds::Writer<msg::InstructionPubSubType> pong(participant, std::string(kPongTopic) + "_" + mode,
                                               dds::qos::event_writer(32));
  if (mode == "listener") {
    ListenerReader<msg::InstructionPubSubType> ping(
        participant, ping_topic, dds::qos::live_state_reader(kStateDeadline),
        [&](const msg::Instruction& m, std::int64_t) { pong.write(m); });
    while (!g_stop.load()) std::this_thread::sleep_for(50ms);
  } else {
    dds::Wakeup wakeup;
    dds::Reader<msg::InstructionPubSubType> ping(
        participant, ping_topic, dds::qos::live_state_reader(kStateDeadline), 256);
    ping.set_notify([&] { wakeup.notify(); });
    while (!g_stop.load()) {
      wakeup.wait(100ms);  // as the policy server's run loop
      while (auto m = ping.try_take()) pong.write(*m);
    }
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// The paths

namespace {

/// Raw round trip to a bench_dds --echo process; each echo mode has its own pair of topics.
class RawPath : public Path {
 public:
  RawPath(Env& env, dds::Participant& p, const std::string& mode, std::string name)
      : name_(std::move(name)),
        tracker_(1'000'000),
        pong_(p, std::string(kPongTopic) + "_" + mode, dds::qos::event_reader(64),
              [this](const msg::Instruction& m, std::int64_t t) {
                tracker_.on_answer(m.source_sequence(), m.policy_version(), t);
              }),
        ping_(p, std::string(kPingTopic) + "_" + mode,
              dds::qos::live_state_writer(kStateDeadline)),
        payload_(env.w.instruction),
        echo_("echo-" + mode, env.self_exe,
              {"--echo", "--echo-mode", mode, "--domain-base",
               std::to_string(env.opt.domain_base), "--transport", env.opt.transport},
              env.work / ("echo-" + mode + ".log")) {}
  const std::string& name() const override { return name_; }
  Tracker& tracker() override { return tracker_; }
  void send(std::uint64_t seq) override {
    payload_.source_sequence(seq);
    ping_.write(payload_);
  }
  Child& peer() override { return echo_; }

 private:
  std::string name_;
  Tracker tracker_;
  ListenerReader<msg::InstructionPubSubType> pong_;
  dds::Writer<msg::InstructionPubSubType> ping_;
  msg::Instruction payload_;
  Child echo_;  // last: stopped first
};

/// The ramp: rates in order until the first with loss (or a sender that cannot keep the rate).
Ramp run_ramp(const std::string& path, Tracker& tracker, const Plan& plan,
              const std::function<void(std::uint64_t)>& send) {
  Ramp ramp;
  for (double hz : plan.ramp_hz) {
    if (g_stop.load()) break;
    StreamResult r = stream(path, tracker, hz, samples(hz, plan.ramp_step_s), send);
    print_stream(r);
    ramp.steps.push_back(r);
    if (r.lost > 0 || r.achieved_hz < 0.95 * hz) break;
    ramp.best = r;
    sleep_for(300ms);  // let queues drain before the next rate
  }
  return ramp;
}

/// 25 Hz on every path, in alternating blocks, so that a change of background load hits every
/// path alike; then the rate ramp of each path whose name is in `ramp`.
void latency_phase(Env& env, std::vector<Path*> paths, const std::vector<std::string>& ramp) {
  std::vector<Path*> live;
  for (Path* p : paths) {
    if (warm_up(p->tracker(), p->sender(), 30s, 20)) {
      live.push_back(p);
    } else {
      env.report.failures.push_back(p->name() + ": peer " + p->peer().name() +
                                    " never answered: " + tail_lines(p->peer().log(), 3));
    }
  }
  const int blocks = env.opt.quick ? 1 : 6;
  const std::size_t per_block = samples(25, env.plan.steady_s / blocks);
  std::map<std::string, std::vector<StreamResult>> got;
  for (int b = 0; b < blocks && !g_stop.load(); ++b) {
    for (Path* p : live) {
      got[p->name()].push_back(stream(p->name(), p->tracker(), 25, per_block, p->sender()));
      sleep_for(100ms);
    }
  }
  for (Path* p : live) {
    if (got[p->name()].empty()) continue;
    StreamResult r = merge(got[p->name()]);
    print_stream(r);
    if (r.lost > 0) {
      env.report.failures.push_back(p->name() + ": " + std::to_string(r.lost) + " lost at 25 Hz");
    }
    env.report.steady.push_back(std::move(r));
  }
  for (Path* p : live) {
    if (std::find(ramp.begin(), ramp.end(), p->name()) == ramp.end() || g_stop.load()) continue;
    env.report.ramps[p->name()] = run_ramp(p->name(), p->tracker(), env.plan, p->sender());
  }
  if (env.opt.dump) {
    for (Path* p : live) {
      std::ofstream out(env.work / (p->name() + ".csv"));
      out << "sequence,sent_ns,answered_ns\n";
      for (std::uint64_t s = 0; s < p->tracker().next(); ++s) {
        out << s << ',' << p->tracker().sent(s) << ',' << p->tracker().received(s) << '\n';
      }
    }
  }
}

/// Hot swap: stream at each rate in a thread, publish new versions from here, time publication
}  // namespace

/// Raw and policy-server paths side by side, then the hot swap.
void dds_phases(Env& env, bool raw, bool server, const std::string& server_exe,
                const fs::path& robot_file) {
  std::printf("round trips: raw = Instruction (%zu B) ping with the live-state QoS, echoed with "
              "the instruction QoS; policy-server = RobotState (%zu B) in, Instruction out\n",
              env.w.instruction_bytes, env.w.state_bytes);
  std::optional<dds::Participant> raw_participant, server_participant;
  std::unique_ptr<RawPath> raw_listener, raw_thread;
  std::unique_ptr<ServerPath> ps;
  std::vector<Path*> paths;
  if (raw) {
    raw_participant.emplace(network(env.opt.domain_base, env.shm()), "bench_raw");
    raw_listener = std::make_unique<RawPath>(env, *raw_participant, "listener", "raw");
    paths.push_back(raw_listener.get());
    if (!env.opt.quick) {
      raw_thread = std::make_unique<RawPath>(env, *raw_participant, "thread", "raw-thread");
      paths.push_back(raw_thread.get());
    }
  }
  if (server) {
    server_participant.emplace(network(env.opt.domain_base + 1, env.shm()), "bench_client");
    ps = std::make_unique<ServerPath>(env, *server_participant, server_exe, robot_file);
    paths.push_back(ps.get());
  }
  latency_phase(env, paths, {"raw", "policy-server"});
  if (ps && ps->peer().running()) {
    env.report.memory.push_back({"coteach-policy-server", "bench client, after the rate ramp",
                                 read_memory(ps->peer().pid()), ""});
  }
  for (auto* r : {raw_listener.get(), raw_thread.get()}) {
    if (r) stop_peer(env, r->peer());
  }
  raw_thread.reset();
  raw_listener.reset();
  raw_participant.reset();
  if (ps && ps->tracker().next() > 0 && !g_stop.load()) hot_swap_phase(env, *ps);
  if (ps) stop_peer(env, ps->peer());
}

}  // namespace coteach::bench
