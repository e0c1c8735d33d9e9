#pragma once
// The display's web server (Boost.Beast on one Asio I/O thread): the page and its assets
// (embedded in the binary at build time from services/display/web/), Server-Sent Events with one
// frame per update, a health endpoint, the layout, and (optionally) joystick input from the
// browser.
//
// Hostile clients (docs/display.md, "HTTP interface"): connections are capped in total and per
// client address, a request's line and headers must arrive within a deadline (slowloris), idle
// keep-alive connections end after it, sizes are bounded and refused the same way every time.
// No connection holds a thread: idle ones cost a socket and a few hundred bytes.
//
// Threading: the owner's thread publishes frames into a FrameHub; a fan-out thread waits on it
// and hands each frame to the I/O thread, which alone touches sockets and sessions.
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
  int streams = 8;                 ///< open event streams (pages) in all
  /// Event streams one client address may hold; its oldest is ended for a new one (a reloaded
  /// or second page replaces its first; one address cannot take every slot).
  int streams_per_client = 2;
  /// Open connections in all; at the cap a new one replaces the oldest that has not sent a
  /// complete request yet (so idle floods cannot lock out a new page), else it is refused.
  int connections = 256;
  int connections_per_client = 32;  ///< open connections of one client address
  /// [ms] a request line and its headers must be complete this long after the connection opened
  /// or the previous answer was sent (slowloris; also the keep-alive idle time). The body, if
  /// any, must follow within the same deadline.
  int header_timeout_ms = 2000;
};

/// Fixed bounds (docs/display.md): longer targets are answered 414, larger header sections
/// 431, larger bodies 413; an answer a client does not take within kWriteTimeout ends it.
inline constexpr std::size_t kMaxTarget = 8 * 1024;        // [bytes]
inline constexpr std::size_t kMaxHeaderBytes = 16 * 1024;  // [bytes] request line + headers
inline constexpr std::size_t kMaxBody = 64 * 1024;         // [bytes]
inline constexpr std::chrono::milliseconds kWriteTimeout{2000};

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

  /// Starts serving on its own threads; connections are accepted once this returns.
  void start();
  /// Closes the listening socket and every connection, joins the threads. Call hub.close()
  /// first so open event streams end with a clean last chunk. Idempotent.
  void stop();

  int port() const;

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace coteach::display
