#pragma once
// One Application per process: run() does the work on the calling thread until stop() is called
// (from the signal thread on SIGINT/SIGTERM, or by the application itself).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "coteach/app/config.hpp"

namespace coteach::app {

class Application {
 public:
  virtual ~Application() = default;

  /// The process's main loop; returns once stop() was called (or the work is done).
  virtual void run() = 0;

  /// Idempotent and thread-safe; never blocks. Called from the signal thread.
  void stop();
  bool stop_requested() const { return stop_.load(); }

 protected:
  /// Sleeps until stop() or timeout; returns true when stopping.
  bool wait_for_stop(std::chrono::milliseconds timeout);
  /// Called once from stop(), on the caller's thread, to wake a run() blocked elsewhere.
  virtual void on_stop() {}

 private:
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
};

/// What the standard command line gives a service.
struct LaunchOptions {
  std::optional<std::filesystem::path> config;  ///< --config FILE
  std::optional<int> domain;                    ///< --domain N overrides network.domain
  std::optional<std::string> log_level;         ///< --log-level overrides log_level
};

/// Loads the configuration file (or an empty mapping), reads the common settings, applies the
/// command-line overrides and the log level. The caller reads its own keys, then calls
/// config.finish().
ConfigMap load_config(const LaunchOptions& options, CommonConfig& common,
                      const std::string& default_name);

struct ServiceInfo {
  std::string name;         ///< executable name, e.g. "coteach-policy-server"
  std::string description;  ///< one line for --help
};

using Factory = std::function<std::unique_ptr<Application>(const LaunchOptions&)>;

/// The whole main(): --help, --version, --config FILE, --domain, --log-level; spdlog setup;
/// SIGINT/SIGTERM blocked in every thread and handled by a dedicated thread that calls stop();
/// the application is built by factory (its configuration errors exit with status 2) and run.
/// Returns the process exit status: 0 clean, 1 runtime error, 2 usage or configuration error.
int run_main(int argc, char** argv, const ServiceInfo& info, const Factory& factory);

}  // namespace coteach::app
