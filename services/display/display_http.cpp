#include "display_http.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "display_model.hpp"
#include "web_assets.hpp"

namespace coteach::display {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

void FrameHub::publish(std::string frame, nlohmann::ordered_json health) {
  {
    std::lock_guard lock(mutex_);
    ++sequence_;
    frame_ = std::move(frame);
    health_ = std::move(health);
    published_ = Clock::now();
  }
  cv_.notify_all();
}

std::optional<FrameHub::Item> FrameHub::wait_newer(std::uint64_t after,
                                                   std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return closed_ || sequence_ > after; });
  if (closed_ || sequence_ <= after) return std::nullopt;
  return Item{sequence_, frame_};
}

nlohmann::ordered_json FrameHub::health() const {
  std::lock_guard lock(mutex_);
  nlohmann::ordered_json h = health_;
  h["frame_age"] = sequence_ == 0
                       ? nlohmann::ordered_json(nullptr)
                       : nlohmann::ordered_json(
                             std::chrono::duration<double>(Clock::now() - published_).count());
  return h;
}

void FrameHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool FrameHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

// An open event stream; `evicted` ends it at its next write (within 200 ms).
struct Stream {
  std::atomic<bool> evicted{false};
};

struct DisplayHttpServer::Impl {
  httplib::Server server;
  std::string layout;
  FrameHub* hub = nullptr;
  JoystickHandler joystick;
  int max_streams = 8;
  int per_client = 2;
  std::mutex mutex;  // guards by_client
  std::map<std::string, std::deque<std::shared_ptr<Stream>>> by_client;  // oldest first

  /// Admits a stream from `client`: ends that client's oldest when it holds per_client, and
  /// when every slot is taken only a client that holds one may replace it. Null: refused.
  std::shared_ptr<Stream> admit(const std::string& client, int open) {
    std::lock_guard lock(mutex);
    const bool full = open >= max_streams;
    auto it = by_client.find(client);
    if (full && it == by_client.end()) return nullptr;  // no entry kept for a refused client
    auto& mine = it != by_client.end() ? it->second : by_client[client];
    if (full || static_cast<int>(mine.size()) >= per_client) {
      mine.front()->evicted = true;
      mine.pop_front();
    }
    auto st = std::make_shared<Stream>();
    mine.push_back(st);
    return st;
  }
  void release(const std::string& client, const std::shared_ptr<Stream>& st) {
    std::lock_guard lock(mutex);
    auto it = by_client.find(client);
    if (it == by_client.end()) return;
    std::erase(it->second, st);
    if (it->second.empty()) by_client.erase(it);
  }
};

namespace {

void no_store(httplib::Response& res) { res.set_header("Cache-Control", "no-store"); }

void json_error(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  no_store(res);
  res.set_content(json_text(nlohmann::ordered_json{{"error", message}}), "application/json");
}

}  // namespace

DisplayHttpServer::DisplayHttpServer(const HttpConfig& config, std::string layout, FrameHub& hub,
                                     JoystickHandler joystick)
    : impl_(std::make_unique<Impl>()) {
  if (config.threads < 4) throw std::invalid_argument("http_threads must be >= 4");
  Impl& d = *impl_;
  d.layout = std::move(layout);
  d.hub = &hub;
  d.joystick = std::move(joystick);
  d.max_streams = config.threads / 2;
  d.per_client = std::max(1, config.streams_per_client);
  httplib::Server& s = d.server;
  const auto threads = static_cast<std::size_t>(config.threads);
  s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  // Short timeouts: an idle keep-alive connection or a stalled client holds a worker (and the
  // shutdown) at most this long; the stop requirement is 2 s.
  s.set_keep_alive_timeout(1);
  s.set_read_timeout(1, 0);
  s.set_write_timeout(1, 0);
  s.set_payload_max_length(64 * 1024);
  // The limit above holds for bodies with a Content-Length; cpp-httplib 0.11 reads a chunked
  // body whole (20 MB were read into memory in a test). No client of this page sends one.
  s.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!req.has_header("Transfer-Encoding")) return httplib::Server::HandlerResponse::Unhandled;
    json_error(res, 411, "a body needs a Content-Length (no chunked uploads)");
    return httplib::Server::HandlerResponse::Handled;
  });
  s.set_tcp_nodelay(true);
  // On every answer: no scripts, styles or connections but this page's own, no MIME sniffing,
  // no referrer to other sites, no framing by another page.
  s.set_default_headers({{"Content-Security-Policy",
                          "default-src 'self'; script-src 'self'; style-src 'self'; "
                          "img-src 'self' data:; connect-src 'self'; frame-ancestors 'none'; "
                          "base-uri 'none'; form-action 'none'"},
                         {"X-Content-Type-Options", "nosniff"},
                         {"Referrer-Policy", "no-referrer"},
                         {"X-Frame-Options", "DENY"}});

  serve_assets();
  serve_api();
  serve_events();
  serve_joystick();
  listen(config);
}

void DisplayHttpServer::serve_assets() {
  httplib::Server& s = impl_->server;
  for (const WebAsset& a : web_assets()) {
    const std::string path(a.path);
    auto handler = [a](const httplib::Request&, httplib::Response& res) {
      no_store(res);  // a tablet must pick up a new version after an update, not a cached one
      res.set_content(std::string(a.data), std::string(a.content_type));
    };
    s.Get(path, handler);
    if (path == "/index.html") s.Get("/", handler);
  }
  s.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
}

void DisplayHttpServer::serve_api() {
  httplib::Server& s = impl_->server;
  s.Get("/api/layout", [this](const httplib::Request&, httplib::Response& res) {
    ++requests_;
    no_store(res);
    res.set_content(impl_->layout, "application/json");
  });
  s.Get("/healthz", [this](const httplib::Request&, httplib::Response& res) {
    ++requests_;
    nlohmann::ordered_json h = impl_->hub->health();
    h["event_streams"] = streams_.load();
    no_store(res);
    res.set_content(json_text(h, 2) + "\n", "application/json");
  });
}

void DisplayHttpServer::serve_events() {
  httplib::Server& s = impl_->server;
  s.Get("/events", [this](const httplib::Request& req, httplib::Response& res) {
    ++requests_;
    if (impl_->hub->closed()) return json_error(res, 503, "shutting down");
    const std::string client = req.remote_addr;
    std::shared_ptr<Stream> stream = impl_->admit(client, streams_.load());
    if (!stream) return json_error(res, 503, "too many event streams");
    ++streams_;
    no_store(res);
    res.set_header("X-Accel-Buffering", "no");
    struct State {
      std::uint64_t last = 0;
      bool started = false;
      Clock::time_point last_write = Clock::now();
    };
    auto state = std::make_shared<State>();
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, state, stream](std::size_t, httplib::DataSink& sink) {
          if (!state->started) {
            state->started = true;
            const std::string hello = "retry: 500\n\n";  // [ms] browser reconnect delay
            if (!sink.write(hello.data(), hello.size())) return false;
          }
          if (stream->evicted) {  // this client opened a newer stream: end, and say why, so
            const std::string bye =  // the page does not reconnect and evict that one in turn
                "event: evicted\ndata: replaced by a newer page from this address\n\n";
            sink.write(bye.data(), bye.size());
            sink.done();
            return true;
          }
          const auto item = impl_->hub->wait_newer(state->last, 200ms);
          if (impl_->hub->closed()) {
            sink.done();  // a clean end: the browser reconnects after `retry`
            return true;
          }
          std::string out;
          if (item) {
            state->last = item->sequence;
            out = "id: " + std::to_string(item->sequence) + "\ndata: " + item->frame + "\n\n";
          } else if (Clock::now() - state->last_write > 1s) {
            out = ": idle\n\n";  // finds closed connections while no frames come
          } else {
            return true;
          }
          state->last_write = Clock::now();
          return sink.write(out.data(), out.size());
        },
        [this, client, stream](bool) {
          impl_->release(client, stream);
          --streams_;
        });
  });
}

void DisplayHttpServer::serve_joystick() {
  httplib::Server& s = impl_->server;
  s.Post("/api/joystick", [this](const httplib::Request& req, httplib::Response& res) {
    ++requests_;
    if (!impl_->joystick) {
      return json_error(res, 403, "browser joystick input is off (accept_browser_joystick)");
    }
    // JSON only: a cross-site page cannot send it without a CORS preflight, which is refused.
    if (req.get_header_value("Content-Type").rfind("application/json", 0) != 0) {
      return json_error(res, 415, "Content-Type must be application/json");
    }
    const std::string error = impl_->joystick(req.body);
    if (!error.empty()) return json_error(res, 400, error);
    res.status = 204;
  });
}

void DisplayHttpServer::listen(const HttpConfig& config) {
  httplib::Server& s = impl_->server;
  if (config.port == 0) {
    port_ = s.bind_to_any_port(config.bind);
    if (port_ < 0) throw std::runtime_error("http: cannot listen on " + config.bind + ":0");
  } else {
    if (!s.bind_to_port(config.bind, config.port)) {
      throw std::runtime_error("http: cannot listen on " + config.bind + ":" +
                               std::to_string(config.port) +
                               " (address in use or not on this machine?)");
    }
    port_ = config.port;
  }
}

DisplayHttpServer::~DisplayHttpServer() { stop(); }

void DisplayHttpServer::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { impl_->server.listen_after_bind(); });
  // stop() is a no-op until the server runs: wait for it (bounded), so a stop never gets lost.
  const auto until = Clock::now() + 2s;
  while (!impl_->server.is_running() && Clock::now() < until) std::this_thread::sleep_for(1ms);
  if (!impl_->server.is_running()) spdlog::warn("http: server not running after 2 s");
}

void DisplayHttpServer::stop() {
  if (!thread_.joinable()) return;
  // is_running() turns true a moment after listen_after_bind() starts; start() waited for it,
  // this bounded wait only covers a start() that timed out.
  const auto until = Clock::now() + 2s;
  while (!impl_->server.is_running() && Clock::now() < until) std::this_thread::sleep_for(1ms);
  impl_->server.stop();
  thread_.join();
}

}  // namespace coteach::display
