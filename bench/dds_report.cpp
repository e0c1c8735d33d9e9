// bench_dds, the report: the summary table, the targets and the JSON file
// (docs/performance.md, "DDS services").
#include <cstdio>
#include <fstream>
#include <thread>

#include "coteach/version.hpp"
#include "dds_fixture.hpp"

namespace coteach::bench {

namespace {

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

}  // namespace

std::string load_average() {
  std::string s = read_text("/proc/loadavg");
  return s.substr(0, s.find(' ', s.find(' ', s.find(' ') + 1) + 1));
}

namespace {

const StreamResult* find_steady(const Report& r, const std::string& path) {
  for (const auto& s : r.steady) {
    if (s.path == path) return &s;
  }
  return nullptr;
}

}  // namespace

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
