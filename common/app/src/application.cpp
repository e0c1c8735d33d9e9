#include "coteach/app/application.hpp"

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <thread>

#include "coteach/version.hpp"

namespace coteach::app {

void Application::stop() {
  if (stop_.exchange(true)) return;
  {
    std::lock_guard lock(mutex_);  // pairs with wait_for_stop's predicate check
  }
  cv_.notify_all();
  on_stop();
}

bool Application::wait_for_stop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return stop_.load(); });
}

ConfigMap load_config(const LaunchOptions& options, CommonConfig& common,
                      const std::string& default_name) {
  ConfigMap config = options.config ? ConfigMap::load_file(*options.config) : ConfigMap();
  read_common(config, common, default_name);
  if (options.domain) {
    common.network.domain = *options.domain;
    dds::validate_network_config(common.network);
  }
  if (options.log_level) common.log_level = *options.log_level;
  spdlog::set_level(spdlog::level::from_str(common.log_level));
  return config;
}

int run_main(int argc, char** argv, const ServiceInfo& info, const Factory& factory) {
  CLI::App cli(info.description, info.name);
  cli.set_version_flag("--version", std::string(info.name) + " " + kVersion);
  LaunchOptions options;
  std::string config_path;
  int domain = -1;
  std::string log_level;
  cli.add_option("--config", config_path, "YAML configuration file (unknown keys are rejected)")
      ->check(CLI::ExistingFile);
  cli.add_option("--domain", domain, "DDS domain id, overrides network.domain")
      ->check(CLI::Range(0, 232));
  cli.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }
  if (!config_path.empty()) options.config = config_path;
  if (domain >= 0) options.domain = domain;
  if (!log_level.empty()) options.log_level = log_level;

  auto logger = spdlog::stderr_color_mt(info.name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %n [%^%l%$] %v");

  // Block the stop signals before any thread exists, so every thread (DDS's included) inherits
  // the mask and only the signal thread below receives them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);  // private: ends the signal thread after run()
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::unique_ptr<Application> application;
  try {
    application = factory(options);
  } catch (const io::InputError& e) {
    spdlog::error("configuration: {}", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    spdlog::error("configuration: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("cannot start: {}", e.what());
    return 1;
  }

  Application* app = application.get();
  std::thread signal_thread([app, &signals] {
    for (;;) {
      int sig = 0;
      if (sigwait(&signals, &sig) != 0) continue;
      if (sig == SIGUSR1) return;
      spdlog::info("{} received, stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
      app->stop();
    }
  });

  int status = 0;
  try {
    app->run();
    spdlog::info("stopped");
  } catch (const std::exception& e) {
    spdlog::error("fatal: {}", e.what());
    status = 1;
  }
  pthread_kill(signal_thread.native_handle(), SIGUSR1);
  signal_thread.join();
  application.reset();  // DDS entities are deleted here, before main returns
  spdlog::shutdown();
  return status;
}

}  // namespace coteach::app
