#pragma once
// The display's web server (cpp-httplib): the page and its assets (embedded in the binary at
// build time from services/display/web/), Server-Sent Events with one frame per update, a health
// endpoint, the layout, and (optionally) joystick input from the browser.
//
// Threading: the owner's thread publishes frames into a FrameHub; the HTTP worker threads only
// read it. Each open event stream holds one worker thread; the number of streams is capped so
// that workers stay free for the other routes.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

namespace coteach::display {

/// Latest frame and health snapshot, handed from the owner's thread to the HTTP threads.
class FrameHub {
 public:
  /// Thread-safe: replaces the frame (sequence + 1) and wakes every waiting stream.
  void publish(std::string frame, nlohmann::ordered_json health);
  struct Item {
    std::uint64_t sequence = 0;
    std::string frame;
  };
  /// Waits up to timeout for a frame with a sequence > after; nullopt on timeout or when closed.
  std::optional<Item> wait_newer(std::uint64_t after, std::chrono::milliseconds timeout);
  /// Health JSON plus "frame_age" [s] (time since the last publish).
  nlohmann::ordered_json health() const;
  /// Ends every stream (they finish their response) and makes wait_newer return at once.
  void close();
  bool closed() const;

 private:
  mutable std::mutex mutex_;  // guards all below
  std::condition_variable cv_;
  std::uint64_t sequence_ = 0;
  std::string frame_;
  nlohmann::ordered_json health_ = nlohmann::ordered_json::object();
  std::chrono::steady_clock::time_point published_{};
  bool closed_ = false;
};

struct HttpConfig {
  std::string bind = "127.0.0.1";  ///< address to listen on; "0.0.0.0" = every interface
  int port = 8470;                 ///< TCP port; 0 = any free port (logged)
  int threads = 16;                ///< worker threads; event streams are capped at half of them
  /// Event streams one client address may hold; its oldest is ended for a new one (a reloaded
  /// or second page replaces its first; one address cannot take every slot).
  int streams_per_client = 2;
};

class DisplayHttpServer {
 public:
  /// Returns "" when accepted, else an error message (HTTP 400). Called on an HTTP thread.
  using JoystickHandler = std::function<std::string(const std::string& body)>;

  /// Binds at once (throws std::runtime_error naming address and port when it cannot).
  /// `layout` is served at /api/layout; joystick == nullptr answers the POST with 403.
  DisplayHttpServer(const HttpConfig& config, std::string layout, FrameHub& hub,
                    JoystickHandler joystick);
  ~DisplayHttpServer();
  DisplayHttpServer(const DisplayHttpServer&) = delete;
  DisplayHttpServer& operator=(const DisplayHttpServer&) = delete;

  /// Starts serving on its own thread; returns once the server accepts connections.
  void start();
  /// Closes the listening socket and joins every worker. Call hub.close() first so open event
  /// streams end. Idempotent.
  void stop();

  int port() const { return port_; }
  int streams() const { return streams_.load(); }
  std::uint64_t requests() const { return requests_.load(); }

 private:
  void serve_assets();     // the page, its scripts and styles
  void serve_api();        // /api/layout, /healthz
  void serve_events();     // /events: the frame stream (server-sent events)
  void serve_joystick();   // POST /api/joystick
  void listen(const HttpConfig& config);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
  std::thread thread_;
  std::atomic<int> streams_{0};
  std::atomic<std::uint64_t> requests_{0};
};

}  // namespace coteach::display
