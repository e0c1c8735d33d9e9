// bench_dds, hot swap (docs/performance.md, "DDS services"): while live state streams to the
// real coteach-policy-server at each rate, new policy versions are published from here and each
// is timed from publication to the first instruction carrying its version.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <thread>

#include "dds_fixture.hpp"

namespace coteach::bench {

namespace {

/// The plan's swaps at one rate: streams at `hz` in a thread, publishes versions after
/// `version` from here (advancing it), times each to its first instruction.
SwapResult swaps_at(Env& env, ServerPath& server, double hz, std::uint64_t& version) {
  Tracker& tracker = server.tracker();
  std::mutex send_mutex;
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
  return sr;
}

}  // namespace

/// Hot swap: stream at each rate in a thread, publish new versions from here, time publication
/// -> first instruction carrying the version.
void hot_swap_phase(Env& env, ServerPath& server) {
  std::uint64_t version = 1;
  for (double hz : env.plan.swap_hz) {
    if (g_stop.load()) break;
    env.report.swaps.push_back(swaps_at(env, server, hz, version));
    sleep_for(300ms);
  }
}

}  // namespace coteach::bench
