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
// Times are taken with std::chrono::steady_clock in this process only (send before write(),
// receive in the reader's listener right after take), so no clocks of two processes are compared.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"
#include "child_process.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/version.hpp"
#include "policy_server_node.hpp"

namespace coteach::bench {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

// Bench-only topics of the raw round trip (never used by a service).
constexpr const char* kPingTopic = "rt/coteach/bench/ping";
constexpr const char* kPongTopic = "rt/coteach/bench/pong";
constexpr const char* kRobotId = "bench1";
constexpr auto kStateDeadline = 200ms;  // the policy server's default state_deadline_ms
constexpr double kDataPeriod = 0.04;    // [s] stamps advance like a 25 Hz robot at every rate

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

// ---------------------------------------------------------------------------------------------
// Child processes

/// A service binary as a child process (tests/dds/child_process.hpp: SIGTERM when this process
/// dies, bounded waits), with a name and its log file.
class Child : public test::ChildProcess {
 public:
  Child(std::string name, const std::string& exe, const std::vector<std::string>& args,
        fs::path log)
      : ChildProcess(exe, args, log.string()), name_(std::move(name)), log_(std::move(log)) {}
  const std::string& name() const { return name_; }
  const fs::path& log() const { return log_; }

 private:
  std::string name_;
  fs::path log_;
};

struct Memory {
  std::int64_t rss_kib = -1;  ///< VmRSS [KiB]
  std::int64_t hwm_kib = -1;  ///< VmHWM [KiB], peak resident set
};

Memory read_memory(pid_t pid) {
  Memory m;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss_kib = std::atoll(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) m.hwm_kib = std::atoll(line.c_str() + 6);
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// DDS helpers

/// A reader whose listener hands every valid sample, with its arrival time, to a callback on
/// the Fast DDS thread (no queue, no thread switch: the receive time is taken right after take).
template <class PubSubType>
class ListenerReader : public fdds::DataReaderListener {
 public:
  using Message = typename PubSubType::type;
  using Callback = std::function<void(const Message&, std::int64_t arrival_ns)>;

  ListenerReader(dds::Participant& p, const std::string& topic, const fdds::DataReaderQos& qos,
                 Callback callback)
      : participant_(p), callback_(std::move(callback)) {
    reader_ = p.subscriber()->create_datareader(
        p.topic<PubSubType>(topic), qos, this,
        fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched());
    if (reader_ == nullptr) throw std::runtime_error("cannot create DDS reader on " + topic);
  }
  ~ListenerReader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  ListenerReader(const ListenerReader&) = delete;
  ListenerReader& operator=(const ListenerReader&) = delete;

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == ReturnCode::RETCODE_OK) {
      const std::int64_t t = now_ns();
      if (info.valid_data) callback_(sample_, t);
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }
  int matched() const { return matched_.load(); }

 private:
  dds::Participant& participant_;
  Callback callback_;
  fdds::DataReader* reader_ = nullptr;
  Message sample_;  // reused: take_next_sample runs on one listener thread at a time
  std::atomic<int> matched_{0};
};

dds::NetworkConfig network(int domain, bool shm) {
  dds::NetworkConfig n;
  n.domain = domain;
  n.shm = shm;
  return n;
}

template <class PubSubType>
std::size_t serialized_size(const typename PubSubType::type& m) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      type.getSerializedSizeProvider(const_cast<typename PubSubType::type*>(&m))());
  if (!type.serialize(const_cast<typename PubSubType::type*>(&m), &payload)) {
    throw std::runtime_error(std::string("cannot serialise ") + type.getName());
  }
  return payload.length;
}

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
// Round-trip bookkeeping

/// Send and first-answer times per sequence number, and the first answer per policy version.
class Tracker {
 public:
  explicit Tracker(std::size_t capacity, std::size_t versions = 256)
      : sent_(capacity, 0),
        recv_(new std::atomic<std::int64_t>[capacity]),
        version_ns_(new std::atomic<std::int64_t>[versions]),
        version_seq_(new std::atomic<std::uint64_t>[versions]),
        capacity_(capacity),
        versions_(versions) {
    for (std::size_t i = 0; i < capacity; ++i) recv_[i].store(0);
    for (std::size_t i = 0; i < versions; ++i) {
      version_ns_[i].store(0);
      version_seq_[i].store(0);
    }
  }

  std::size_t capacity() const { return capacity_; }
  std::uint64_t next() const { return next_; }
  /// Sender thread: reserves the next sequence number and stamps its send time.
  std::uint64_t stamp_send() {
    if (next_ >= capacity_) throw std::runtime_error("bench: sequence capacity exhausted");
    sent_[next_] = now_ns();
    return next_++;
  }
  std::int64_t sent(std::uint64_t seq) const { return sent_[seq]; }
  std::int64_t received(std::uint64_t seq) const { return recv_[seq].load(); }

  /// Listener thread: an answer to `seq` (only the first counts) from `version`.
  void on_answer(std::uint64_t seq, std::uint64_t version, std::int64_t t) {
    if (seq < capacity_) {
      std::int64_t zero = 0;
      recv_[seq].compare_exchange_strong(zero, t);
    }
    // A reader's listener runs on one thread at a time: the sequence is stored before the time
    // that makes it visible.
    if (version < versions_ && version_ns_[version].load() == 0) {
      version_seq_[version].store(seq);
      version_ns_[version].store(t);
    }
  }
  std::int64_t version_first(std::uint64_t v) const {
    return v < versions_ ? version_ns_[v].load() : 0;
  }
  std::uint64_t version_first_seq(std::uint64_t v) const {
    return v < versions_ ? version_seq_[v].load() : 0;
  }
  bool all_answered(std::uint64_t from, std::uint64_t to) const {
    for (std::uint64_t s = from; s < to; ++s) {
      if (recv_[s].load() == 0) return false;
    }
    return true;
  }

 private:
  std::vector<std::int64_t> sent_;
  std::unique_ptr<std::atomic<std::int64_t>[]> recv_;
  std::unique_ptr<std::atomic<std::int64_t>[]> version_ns_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> version_seq_;
  std::size_t capacity_;
  std::size_t versions_;
  std::uint64_t next_ = 0;
};

struct Percentiles {
  std::size_t n = 0;
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};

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

struct StreamResult {
  std::string path;         ///< "raw", "raw-thread", "policy-server"
  double rate_hz = 0;       ///< requested
  double achieved_hz = 0;   ///< sent samples / send duration
  std::size_t sent = 0;
  std::size_t lost = 0;     ///< not answered within the timeout
  Percentiles rtt_us;       ///< [µs] of the answered samples
  std::vector<double> rtts; ///< [µs] every answered sample, for merging blocks
};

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
                    std::chrono::milliseconds timeout = 1000ms) {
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

// ---------------------------------------------------------------------------------------------
// The workload

struct Workload {
  RobotModel robot;
  Demonstration demo;            ///< replayed as live state
  std::string policy_text;       ///< trained here
  msg::Instruction instruction;  ///< a realistic answer, the raw round trip's payload
  std::size_t instruction_bytes = 0;
  std::size_t state_bytes = 0;
  std::size_t policy_bytes = 0;
  Percentiles offer_ms;  ///< [ms] PolicySwitch::offer of the policy text, in this process
};

msg::RobotState make_state(const Demonstration& demo, std::size_t i) {
  return wire::state_message(kRobotId, demo, i, 0.0, 0);
}

msg::PolicyModel policy_message(const Workload& w, std::uint64_t version) {
  msg::PolicyModel m;
  m.robot_name(w.robot.name);
  m.version(version);
  m.content_hash(
      io::policy_text_hash(w.policy_text));
  m.stamp(0.0);
  m.producer("bench_dds");
  m.text(w.policy_text);
  return m;
}

msg::TaskConfig task_message(const Demonstration& demo) {
  msg::TaskConfig t;
  t.robot_id(kRobotId);
  t.stamp(0.0);
  t.revision(1);
  std::vector<msg::TaskObject> objects;
  for (const auto& o : demo.objects) {
    msg::TaskObject m;
    m.name(o.name);
    m.position({o.position.x(), o.position.y(), o.position.z()});
    objects.push_back(std::move(m));
  }
  t.objects(std::move(objects));
  return t;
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
  msg::RobotState s = make_state(w.demo, keep);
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

// ---------------------------------------------------------------------------------------------
// Options and results

struct Options {
  bool quick = false;
  bool check = false;
  std::string json;
  int domain_base = 210;  // uses base .. base + 2
  std::string transport = "udp";  // the services' default
  std::string work_dir;
  bool keep = false;
  bool dump = false;  ///< write every sample's send and receive time to the work directory
  std::vector<std::string> phases = {"raw", "server", "memory"};
  double steady_s = 0;  ///< [s] overrides the plan's 25 Hz duration when > 0
};

struct Plan {
  double steady_s = 30;                  ///< [s] at 25 Hz per path
  double ramp_step_s = 2;                ///< [s] per ramp rate
  std::vector<double> ramp_hz = {100, 250, 500, 1000, 2000, 4000, 8000, 16000, 32000};
  int swaps = 20;                        ///< per hot-swap rate
  std::vector<double> swap_hz = {25, 500};
  double memory_steady_s = 5;            ///< [s] of the deployment before reading memory
  int swap_pause_ms = 150;               ///< [ms] at least, between two publications
};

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

struct Ramp {
  std::vector<StreamResult> steps;
  std::optional<StreamResult> best;  ///< highest rate without loss
};

struct SwapResult {
  double rate_hz = 0;
  int published = 0;
  int served = 0;           ///< versions that reached an instruction within the timeout
  Percentiles latency_ms;   ///< [ms] publication -> first instruction with the version
  Percentiles server_ms;    ///< [ms] same, minus the wait for the next state sample
  StreamResult live;        ///< every live sample of the run, swaps included
  Percentiles write_ms;     ///< [ms] duration of the PolicyModel write() call
};

struct MemoryRow {
  std::string service;
  std::string note;   ///< configuration / situation
  Memory mem;
  std::string error;  ///< "n/a" reason when set
};

struct Report {
  std::vector<std::string> failures;  ///< what makes --check fail
  std::vector<std::string> warnings;
  std::vector<StreamResult> steady;   ///< 25 Hz per path
  std::map<std::string, Ramp> ramps;
  std::vector<SwapResult> swaps;
  std::vector<MemoryRow> memory;
};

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

// ---------------------------------------------------------------------------------------------
// Phases

struct Env {
  Options opt;
  Plan plan;
  fs::path work;
  std::string self_exe;
  Workload w;
  Report report;
  bool shm() const { return opt.transport == "shm"; }
  std::string network_yaml(int domain) const {
    return "network: {domain: " + std::to_string(domain) + ", mode: loopback, shm: " +
           (shm() ? "true" : "false") + "}\n";
  }
};

/// One way of answering a sample: a sender, the answers' tracker and the peer process.
class Path {
 public:
  virtual ~Path() = default;
  virtual const std::string& name() const = 0;
  virtual Tracker& tracker() = 0;
  virtual void send(std::uint64_t seq) = 0;
  virtual Child& peer() = 0;
  std::function<void(std::uint64_t)> sender() {
    return [this](std::uint64_t seq) { send(seq); };
  }
};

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

/// Live state to the real coteach-policy-server, instructions back; it also publishes the task
/// configuration and the policy versions.
class ServerPath : public Path {
 public:
  ServerPath(Env& env, dds::Participant& p, const std::string& exe, const fs::path& robot_file)
      : name_("policy-server"),
        tracker_(1'000'000, 1024),
        instructions_(p, dds::topics::kInstruction, dds::qos::event_reader(64),
                      [this](const msg::Instruction& m, std::int64_t t) {
                        if (m.status() == msg::INSTRUCTION_OK) {
                          tracker_.on_answer(m.source_sequence(), m.policy_version(), t);
                        }
                      }),
        states_(p, dds::topics::kLiveState, dds::qos::live_state_writer(kStateDeadline)),
        tasks_(p, dds::topics::kTaskConfig, dds::qos::latest_writer()),
        models_(p, dds::topics::kPolicyModel, dds::qos::latest_writer()),
        env_(env) {
    for (std::size_t i = 0; i < env.w.demo.size(); ++i) {
      pool_.push_back(make_state(env.w.demo, i));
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
  const std::string& name() const override { return name_; }
  Tracker& tracker() override { return tracker_; }
  void send(std::uint64_t seq) override {
    msg::RobotState& s = pool_[seq % pool_.size()];
    s.sequence_number(seq);
    s.stamp(static_cast<double>(seq) * kDataPeriod);
    states_.write(s);
  }
  Child& peer() override { return *server_; }
  void publish_policy(std::uint64_t version) { models_.write(policy_message(env_.w, version)); }

 private:
  std::string name_;
  Tracker tracker_;
  ListenerReader<msg::InstructionPubSubType> instructions_;
  dds::Writer<msg::RobotStatePubSubType> states_;
  dds::Writer<msg::TaskConfigPubSubType> tasks_;
  dds::Writer<msg::PolicyModelPubSubType> models_;
  Env& env_;
  std::vector<msg::RobotState> pool_;
  std::unique_ptr<Child> server_;  // last: stopped first
};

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
/// -> first instruction carrying the version.
void hot_swap_phase(Env& env, ServerPath& server) {
  Tracker& tracker = server.tracker();
  std::uint64_t version = 1;
  std::mutex send_mutex;
  for (double hz : env.plan.swap_hz) {
    if (g_stop.load()) break;
    SwapResult sr;
    sr.rate_hz = hz;
    std::atomic<bool> streaming{true};
    std::thread sender([&] {
      const auto period = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(1.0 / hz));
      const auto start = Clock::now();
      for (std::int64_t i = 0; streaming.load() && !g_stop.load(); ++i) {
        std::this_thread::sleep_until(start + period * i);
        std::lock_guard lock(send_mutex);
        server.send(tracker.stamp_send());
      }
    });
    sleep_for(500ms);
    std::uint64_t first_seq;
    {
      std::lock_guard lock(send_mutex);
      first_seq = tracker.next();
    }
    std::vector<double> latency, server_part, write_ms;
    for (int k = 0; k < env.plan.swaps && !g_stop.load(); ++k) {
      ++version;
      const std::int64_t t_pub = now_ns();
      server.publish_policy(version);
      write_ms.push_back(static_cast<double>(now_ns() - t_pub) / 1e6);
      ++sr.published;
      if (wait_until([&] { return tracker.version_first(version) != 0; }, 3000ms)) {
        ++sr.served;
        const std::int64_t t_first = tracker.version_first(version);
        std::int64_t t_sample;
        {
          std::lock_guard lock(send_mutex);
          t_sample = tracker.sent(tracker.version_first_seq(version));
        }
        latency.push_back(static_cast<double>(t_first - t_pub) / 1e6);
        server_part.push_back(static_cast<double>(t_first - std::max(t_pub, t_sample)) / 1e6);
      } else {
        env.report.failures.push_back("hot swap at " + std::to_string(static_cast<int>(hz)) +
                                      " Hz: version " + std::to_string(version) +
                                      " never served");
      }
      // An irregular pause (deterministic) so publications fall at every phase of the stream.
      sleep_for(std::chrono::milliseconds(env.plan.swap_pause_ms + (37 * k) % 61));
    }
    streaming.store(false);
    sender.join();
    sr.live.path = "policy-server during swaps";
    sr.live.rate_hz = hz;
    collect(sr.live, tracker, first_seq, tracker.next(), 1000ms);
    sr.latency_ms = percentiles(latency);
    sr.server_ms = percentiles(server_part);
    sr.write_ms = percentiles(write_ms);
    std::printf("  hot swap at %4.0f Hz: %d/%d served, publication -> first instruction p50 %.2f "
                "p99 %.2f max %.2f ms (minus the wait for the next sample: p50 %.2f p99 %.2f "
                "max %.2f ms; write() p50 %.2f max %.2f ms)\n",
                hz, sr.served, sr.published, sr.latency_ms.p50, sr.latency_ms.p99,
                sr.latency_ms.max, sr.server_ms.p50, sr.server_ms.p99, sr.server_ms.max,
                sr.write_ms.p50, sr.write_ms.max);
    print_stream(sr.live);
    env.report.swaps.push_back(sr);
    sleep_for(300ms);
  }
}

void stop_peer(Env& env, Child& c) {
  const auto code = c.terminate(3s);
  if (code != std::optional<int>(0)) {
    env.report.warnings.push_back(c.name() + " exit code " +
                                  (code ? std::to_string(*code) : std::string("none")) +
                                  " on SIGTERM: " + tail_lines(c.log(), 2));
  }
}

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

struct ServiceExes {
  std::string policy_server, sim, display, ingest, segmenter, trainer;
};

/// All six services in a typical loopback deployment (simulated robot -> policy server ->
/// display; trainer and segmenter on a dataset; ingest waiting for demos) on their own domain.
void memory_phase(Env& env, const ServiceExes& exe, const fs::path& robot_file) {
  const int domain = env.opt.domain_base + 2;
  std::printf("resident memory: six services on domain %d, %.0f s steady\n", domain,
              env.plan.memory_steady_s);
  const fs::path dir = env.work / "deployment";
  fs::create_directories(dir / "data");
  fs::create_directories(dir / "store");
  fs::copy_file(robot_file, dir / "data" / "robot.yaml", fs::copy_options::overwrite_existing);
  {
    sim::SimOptions opts;
    opts.demos = 6;
    opts.cycles = 3;
    opts.seed = 11;
    sim::write_dataset(dir / "data", sim::simulate_truck_loading(env.w.robot, opts), "robot.yaml");
  }
  dds::Participant participant(network(domain, env.shm()), "bench_memory");
  std::mutex mutex;
  std::map<std::string, msg::ServiceState> states;
  std::uint64_t served_version = 0;  // the policy server's active version (from the trainer)
  ListenerReader<msg::ServiceStatusPubSubType> status(
      participant, dds::topics::kStatus, dds::qos::latest_reader(),
      [&](const msg::ServiceStatus& s, std::int64_t) {
        std::lock_guard lock(mutex);
        states[s.name()] = s.state();
        if (s.name() == "policy_server") served_version = s.policy_version();
      });

  const std::string robot = "robot: " + robot_file.string() + "\n";
  struct Spec {
    std::string name, exe, body, note;
  };
  const std::vector<Spec> specs = {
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
  std::vector<std::unique_ptr<Child>> children;
  for (const auto& s : specs) {
    const fs::path config = dir / (s.name + ".yaml");
    std::ofstream(config) << "name: " << s.name << "\n" << env.network_yaml(domain) << s.body;
    children.push_back(std::make_unique<Child>(fs::path(s.exe).filename().string(), s.exe,
                                               std::vector<std::string>{"--config",
                                                                        config.string()},
                                               dir / (s.name + ".log")));
  }
  auto up = [&](const std::string& name) {
    std::lock_guard lock(mutex);
    auto it = states.find(name);
    return it != states.end() &&
           (it->second == msg::SERVICE_RUNNING || it->second == msg::SERVICE_DEGRADED);
  };
  wait_until(
      [&] {
        for (std::size_t i = 0; i < specs.size(); ++i) {
          if (children[i]->running() && !up(specs[i].name)) return false;
        }
        return true;
      },
      20s);
  // Steady state: the trainer's policy reached the policy server, which serves the sim robot.
  if (!wait_until(
          [&] {
            std::lock_guard lock(mutex);
            return served_version > 0 || !children.front()->running();
          },
          30s)) {
    env.report.warnings.push_back(
        "deployment: no trained policy reached the policy server within 30 s");
  }
  sleep_for(std::chrono::milliseconds(static_cast<int>(env.plan.memory_steady_s * 1000)));
  for (std::size_t i = 0; i < specs.size(); ++i) {
    Child& c = *children[i];
    MemoryRow row{c.name(), specs[i].note, {}, ""};
    if (!c.running()) {
      row.error = "exited with code " + std::to_string(c.exit_code().value_or(-1)) + ": " +
                  tail_lines(c.log(), 2);
      env.report.failures.push_back(c.name() + " did not keep running: " + row.error);
    } else {
      row.mem = read_memory(c.pid());
      if (!up(specs[i].name)) {
        env.report.warnings.push_back(c.name() + " never reported RUNNING on rt/coteach/status");
      }
    }
    env.report.memory.push_back(row);
  }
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

// ---------------------------------------------------------------------------------------------
// Report

std::string first_line_of(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key, 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  }
  return "unknown";
}

std::string load_average() {
  std::string s = read_text("/proc/loadavg");
  return s.substr(0, s.find(' ', s.find(' ', s.find(' ') + 1) + 1));
}

const StreamResult* find_steady(const Report& r, const std::string& path) {
  for (const auto& s : r.steady) {
    if (s.path == path) return &s;
  }
  return nullptr;
}

nlohmann::json make_json(const Env& env, const std::string& command, const std::string& load_start,
                         const std::string& load_end) {
  const Report& r = env.report;
  nlohmann::json j;
  j["command"] = command;
  j["version"] = kVersion;
  j["mode"] = env.opt.quick ? "quick" : "full";
  j["machine"] = {{"cpus", std::thread::hardware_concurrency()},
                  {"cpu_model", first_line_of("/proc/cpuinfo", "model name")},
                  {"load_average_start", load_start},
                  {"load_average_end", load_end}};
  j["transport"] = env.shm() ? "shm" : "udp";
  j["sizes_bytes"] = {{"instruction", env.w.instruction_bytes},
                      {"robot_state", env.w.state_bytes},
                      {"policy_text", env.w.policy_bytes}};
  j["policy_offer_ms"] = to_json(env.w.offer_ms);
  for (const auto& s : r.steady) j["steady_25hz"][s.path] = to_json(s);
  for (const auto& [path, ramp] : r.ramps) {
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& s : ramp.steps) steps.push_back(to_json(s));
    j["ramp"][path]["steps"] = steps;
    j["ramp"][path]["highest_lossless"] = ramp.best ? to_json(*ramp.best) : nlohmann::json();
  }
  for (const auto& s : r.swaps) {
    j["hot_swap"].push_back({{"rate_hz", s.rate_hz},
                             {"published", s.published},
                             {"served", s.served},
                             {"latency_ms", to_json(s.latency_ms)},
                             {"minus_sample_wait_ms", to_json(s.server_ms)},
                             {"live_round_trip", to_json(s.live)},
                             {"policy_write_ms", to_json(s.write_ms)}});
  }
  for (const auto& m : r.memory) {
    nlohmann::json row = {{"service", m.service}, {"situation", m.note}};
    if (m.error.empty()) {
      row["vm_rss_kib"] = m.mem.rss_kib;
      row["vm_hwm_kib"] = m.mem.hwm_kib;
    } else {
      row["error"] = m.error;
    }
    j["memory"].push_back(row);
  }
  const StreamResult* raw = find_steady(r, "raw");
  const StreamResult* ps = find_steady(r, "policy-server");
  if (raw && ps && raw->rtt_us.p99 > 0) {
    j["targets"]["p99_ratio"] = ps->rtt_us.p99 / raw->rtt_us.p99;
    j["targets"]["p99_ratio_met"] = ps->rtt_us.p99 <= 1.1 * raw->rtt_us.p99;
  }
  if (r.ramps.count("policy-server") && r.ramps.at("policy-server").best) {
    j["targets"]["sustained_hz"] = r.ramps.at("policy-server").best->rate_hz;
    j["targets"]["sustained_1khz_met"] = r.ramps.at("policy-server").best->rate_hz >= 1000;
  }
  for (const auto& s : r.swaps) {
    j["targets"]["hot_swap_p99_below_40ms_at_" + std::to_string(static_cast<int>(s.rate_hz)) +
                 "hz"] = s.served == s.published && s.latency_ms.p99 < 40.0;
  }
  j["failures"] = r.failures;
  j["warnings"] = r.warnings;
  return j;
}

void print_summary(const Env& env) {
  const Report& r = env.report;
  std::printf("\n== summary (transport %s, %u CPUs) ==\n", env.shm() ? "shm" : "udp",
              std::thread::hardware_concurrency());
  std::printf("sizes: Instruction %zu B, RobotState %zu B, policy text %zu B\n",
              env.w.instruction_bytes, env.w.state_bytes, env.w.policy_bytes);
  std::printf("%-16s %-10s %8s %6s %10s %10s %10s\n", "path", "rate", "samples", "lost",
              "p50 [µs]", "p99 [µs]", "max [µs]");
  auto row = [](const StreamResult& s, const char* what) {
    std::printf("%-16s %-10s %8zu %6zu %10.1f %10.1f %10.1f\n", s.path.c_str(), what, s.sent,
                s.lost, s.rtt_us.p50, s.rtt_us.p99, s.rtt_us.max);
  };
  for (const auto& s : r.steady) row(s, "25 Hz");
  for (const auto& [path, ramp] : r.ramps) {
    if (ramp.best) {
      char what[32];
      std::snprintf(what, sizeof what, "%.0f Hz", ramp.best->rate_hz);
      row(*ramp.best, what);
    } else {
      std::printf("%-16s no ramp rate without loss\n", path.c_str());
    }
  }
  for (const auto& s : r.swaps) {
    std::printf("hot swap at %.0f Hz: %d/%d served; latency p50 %.2f p99 %.2f max %.2f ms\n",
                s.rate_hz, s.served, s.published, s.latency_ms.p50, s.latency_ms.p99,
                s.latency_ms.max);
  }
  for (const auto& m : r.memory) {
    if (m.error.empty()) {
      std::printf("%-22s VmRSS %7.1f MiB  VmHWM %7.1f MiB  (%s)\n", m.service.c_str(),
                  static_cast<double>(m.mem.rss_kib) / 1024.0,
                  static_cast<double>(m.mem.hwm_kib) / 1024.0, m.note.c_str());
    } else {
      std::printf("%-22s n/a: %s\n", m.service.c_str(), m.error.c_str());
    }
  }
  const StreamResult* raw = find_steady(r, "raw");
  const StreamResult* ps = find_steady(r, "policy-server");
  if (raw && ps && raw->rtt_us.p99 > 0) {
    const double ratio = ps->rtt_us.p99 / raw->rtt_us.p99;
    std::printf("target p99(policy server) <= 1.1 x p99(raw): %.2f x -> %s\n", ratio,
                ratio <= 1.1 ? "met" : "NOT met");
  }
  if (r.ramps.count("policy-server")) {
    const auto& best = r.ramps.at("policy-server").best;
    std::printf("target >= 1 kHz sustained: %s -> %s\n",
                best ? (std::to_string(static_cast<int>(best->rate_hz)) + " Hz").c_str() : "none",
                best && best->rate_hz >= 1000 ? "met" : "NOT met");
  }
  for (const auto& s : r.swaps) {
    std::printf("target hot swap < 40 ms at %.0f Hz: p99 %.2f ms -> %s\n", s.rate_hz,
                s.latency_ms.p99,
                s.served == s.published && s.latency_ms.p99 < 40.0 ? "met" : "NOT met");
  }
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  for (const auto& f : r.failures) std::printf("FAILURE: %s\n", f.c_str());
}

}  // namespace coteach::bench

int main(int argc, char** argv) {
  using namespace coteach::bench;
  using coteach::kVersion;
  Options opt;
  bool echo = false;
  std::string echo_mode = "listener";
  bool version = false;
  CLI::App cli{
      "bench_dds: round trip (raw Fast DDS and through coteach-policy-server), sustained rate, "
      "hot-swap latency and resident memory of the DDS services; prints a table"};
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
  cli.add_flag("--echo", echo, "internal: run the echo peer of the raw round trip");
  cli.add_option("--echo-mode", echo_mode, "internal: listener or thread")
      ->check(CLI::IsMember({"listener", "thread"}));
  cli.add_flag("--version", version, "print the version and exit");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : 2;  // usage errors: status 2, as every binary of the project
  }
  if (version) {
    std::printf("bench_dds %s\n", kVersion);
    return 0;
  }
  ::unsetenv("ROS_DISCOVERY_SERVER");  // the bench must not depend on the machine's DDS setup
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (echo) {
    try {
      return run_echo(opt.domain_base, opt.transport == "shm", echo_mode);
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
  env.opt = opt;
  env.plan = make_plan(opt);
  env.self_exe = fs::read_symlink("/proc/self/exe").string();
  try {
    if (opt.work_dir.empty()) {
      std::string tmpl = (fs::temp_directory_path() / "bench_dds.XXXXXX").string();
      if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
      env.work = tmpl;
    } else {
      env.work = opt.work_dir;
      fs::create_directories(env.work);
    }
    const fs::path robot_file = fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml";
    const ServiceExes exes{COTEACH_POLICY_SERVER_EXE, COTEACH_SIM_EXE,       COTEACH_DISPLAY_EXE,
                           COTEACH_INGEST_EXE,        COTEACH_SEGMENTER_EXE, COTEACH_TRAINER_EXE};
    const std::string load_start = load_average();
    std::printf("bench_dds %s (%s), transport %s, domains %d-%d, work dir %s, load average %s\n",
                kVersion, opt.quick ? "quick" : "full", opt.transport.c_str(), opt.domain_base,
                opt.domain_base + 2, env.work.c_str(), load_start.c_str());
    const auto t0 = Clock::now();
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
    const std::string load_end = load_average();
    if (g_stop.load()) {
      std::printf("interrupted\n");
      if (!opt.keep && opt.work_dir.empty()) {
        std::error_code ec;
        fs::remove_all(env.work, ec);
      }
      return 130;
    }
    print_summary(env);
    std::printf("total %.1f s, load average at the end %s\n",
                std::chrono::duration<double>(Clock::now() - t0).count(), load_end.c_str());
    if (!opt.json.empty()) {
      std::ofstream(opt.json) << make_json(env, command, load_start, load_end).dump(2) << "\n";
    }
    if (!opt.keep && opt.work_dir.empty() && env.report.failures.empty()) {
      std::error_code ec;
      fs::remove_all(env.work, ec);
    } else {
      std::printf("logs in %s\n", env.work.c_str());
    }
    return opt.check && !env.report.failures.empty() ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dds: %s\n", e.what());
    return 1;
  }
}
