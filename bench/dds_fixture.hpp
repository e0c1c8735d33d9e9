#pragma once
// bench_dds's shared fixture (docs/performance.md, "DDS services"): the stop flag and waits,
// service binaries as child processes, a listener reader that stamps arrivals, the round-trip
// tracker and its percentiles, the workload (a policy trained here, its instruction and states),
// options, plan and report, and the policy-server path that the round trip and the hot swap
// share. What each part measures is in its own file: dds_round_trip.cpp (raw and policy-server
// round trip at 25 Hz and along the rate ramp, with the echo peer), dds_hot_swap.cpp,
// dds_memory.cpp; dds_report.cpp prints and writes the figures; bench_dds.cpp is the command.
//
// Times are taken with std::chrono::steady_clock in this process only (send before write(),
// receive in the reader's listener right after take), so no clocks of two processes are compared.
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"

namespace coteach::bench {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

// Bench-only topics of the raw round trip (never used by a service).
inline constexpr const char* kPingTopic = "rt/coteach/bench/ping";
inline constexpr const char* kPongTopic = "rt/coteach/bench/pong";
inline constexpr const char* kRobotId = "bench1";
inline constexpr auto kStateDeadline = 200ms;  // the policy server's default state_deadline_ms
inline constexpr double kDataPeriod = 0.04;    // [s] stamps advance like a 25 Hz robot at every rate

extern std::atomic<bool> g_stop;  ///< set by SIGINT / SIGTERM

void install_signal_handlers();
std::int64_t now_ns();
/// Sleeps up to `d` in small steps; returns false when a stop was requested.
bool sleep_for(std::chrono::milliseconds d);
/// Waits (bounded, interruptible) until pred() holds.
bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout);
std::string read_text(const fs::path& p);
/// The last non-empty lines of a log, for error reports.
std::string tail_lines(const fs::path& p, std::size_t n);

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

Memory read_memory(pid_t pid);

// ---------------------------------------------------------------------------------------------
// DDS helpers

/// A reader whose listener hands every valid sample, with its arrival time, to a callback on
/// the Fast DDS thread (no queue, no thread switch: the receive time is taken right after take).
template <class PubSubType>
class ListenerReader : public fdds::DataReaderListener {
 public:
  using Message = typename PubSubType::type;
  using Callback = std::function<void(const Message&, std::int64_t arrival_ns)>;

  /// A reader on a topic of the table, with the table's QoS (as the services' readers).
  ListenerReader(dds::Participant& p, dds::Topic<PubSubType> topic, Callback callback)
      : ListenerReader(p, topic.name(), dds::qos::reader_qos(topic.spec(), {}),
                       std::move(callback)) {}
  /// A reader on a raw path of the bench's own (not a topic of the table).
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

dds::NetworkConfig network(int domain, bool shm);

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
Percentiles percentiles(std::vector<double> v);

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
StreamResult merge(const std::vector<StreamResult>& blocks);
/// Waits up to `timeout` for the answers of [first, last), then fills r's counts and RTTs.
void collect(StreamResult& r, const Tracker& tracker, std::uint64_t first, std::uint64_t last,
             std::chrono::milliseconds timeout);
/// Streams `count` samples at `rate_hz` (send(seq) writes one), then waits up to `timeout` for
/// the last answers. Deadline-scheduled: a late wakeup sends at once, the schedule does not slip.
StreamResult stream(const std::string& path, Tracker& tracker, double rate_hz, std::size_t count,
                    const std::function<void(std::uint64_t)>& send,
                    std::chrono::milliseconds timeout = 1000ms);
/// Streams at rate until an answer arrives (plus `settle` more samples); false when none came.
bool warm_up(Tracker& tracker, const std::function<void(std::uint64_t)>& send,
             std::chrono::milliseconds timeout, std::size_t settle);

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

msg::PolicyModel policy_message(const Workload& w, std::uint64_t version);
msg::TaskConfig task_message(const Demonstration& demo);
/// Trains a policy on simulated truck loading (6 demos of 3 cycles, a typical small dataset),
/// replays a held-out demo through the Instructor and keeps an instruction from its middle.
Workload make_workload(const fs::path& robot_file);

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

Plan make_plan(const Options& o);
std::size_t samples(double rate_hz, double seconds);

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

nlohmann::json to_json(const Percentiles& p);
nlohmann::json to_json(const StreamResult& r);
void print_stream(const StreamResult& r);

// ---------------------------------------------------------------------------------------------
// The run and its paths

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

/// Live state to the real coteach-policy-server, instructions back; it also publishes the task
/// configuration and the policy versions.
class ServerPath : public Path {
 public:
  /// Publishes the task configuration and policy version 1 (durable), starts the server.
  ServerPath(Env& env, dds::Participant& p, const std::string& exe, const fs::path& robot_file);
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

struct ServiceExes {
  std::string policy_server, sim, display, ingest, segmenter, trainer;
};

/// SIGTERM to a peer; a warning unless it exits with 0.
void stop_peer(Env& env, Child& c);

// The measurements (one file each) and the report.

/// bench_dds --echo: the raw round trip's other process (dds_round_trip.cpp).
int run_echo(int domain, bool shm, const std::string& mode);
/// Raw and policy-server round trips at 25 Hz and along the ramp, then the hot swap
/// (dds_round_trip.cpp).
void dds_phases(Env& env, bool raw, bool server, const std::string& server_exe,
                const fs::path& robot_file);
/// Publication of a policy version -> first instruction carrying it, while streaming
/// (dds_hot_swap.cpp).
void hot_swap_phase(Env& env, ServerPath& server);
/// VmRSS / VmHWM of the six services in a typical loopback deployment (dds_memory.cpp).
void memory_phase(Env& env, const ServiceExes& exe, const fs::path& robot_file);
/// The first three fields of /proc/loadavg (dds_report.cpp).
std::string load_average();
nlohmann::json make_json(const Env& env, const std::string& command, const std::string& load_start,
                         const std::string& load_end);
void print_summary(const Env& env);

}  // namespace coteach::bench
