#include "display_http.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <algorithm>
#include <deque>
#include <map>
#include <stdexcept>
#include <string_view>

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

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

namespace {

using Response = http::response<http::string_body>;

// On every answer: no scripts, styles or connections but this page's own, no MIME sniffing, no
// referrer to other sites, no framing by another page, and never from a cache (a tablet must
// pick up a new version after an update).
void common_headers(http::fields& h) {
  h.set("Content-Security-Policy",
        "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
        "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'");
  h.set("X-Content-Type-Options", "nosniff");
  h.set("Referrer-Policy", "no-referrer");
  h.set("X-Frame-Options", "DENY");
  h.set(http::field::cache_control, "no-store");
}

Response answer(unsigned status, std::string body, std::string_view type) {
  Response res{static_cast<http::status>(status), 11};
  common_headers(res.base());
  if (!type.empty()) {
    res.set(http::field::content_type, beast::string_view(type.data(), type.size()));
  }
  res.body() = std::move(body);
  return res;
}

Response json_error(unsigned status, const std::string& message) {
  return answer(status, json_text(nlohmann::ordered_json{{"error", message}}), "application/json");
}

// A chunk to write on an event stream: text, or (null) the last chunk, after which it closes.
struct Chunk {
  std::shared_ptr<const std::string> text;
  std::uint64_t frame = 0;  // frame number; 0 = not a frame (never coalesced or skipped)
};

}  // namespace

class Session;

struct DisplayHttpServer::Impl {
  HttpConfig config;
  std::string layout;
  FrameHub* hub = nullptr;
  JoystickHandler joystick;
  int port = 0;
  std::atomic<int> streams{0};
  std::atomic<int> connections{0};
  std::atomic<std::uint64_t> refused{0};
  // I/O thread only:
  bool stopping = false;
  std::uint64_t next_id = 0;
  std::map<std::uint64_t, std::weak_ptr<Session>> sessions;  // every connection, accept order
  std::map<std::string, int> per_client;                     // open connections per address
  // Open event streams per address, oldest first. These own their sessions: a stream between
  // two frames has no operation pending that would keep it alive.
  std::map<std::string, std::deque<std::shared_ptr<Session>>> streams_of;
  // Declared after what sessions touch: destroying the context destroys the sessions it holds.
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  asio::steady_timer retry{ioc};
  std::thread io_thread;
  std::thread fanout_thread;
  std::atomic<bool> io_done{false};
  std::atomic<bool> stop_fanout{false};

  void accept();
  void on_accept(beast::error_code ec, tcp::socket socket);
  bool make_room();
  bool admit_stream(const std::string& client, const std::shared_ptr<Session>& s);
  void release_stream(const std::string& client, const Session* s);
  void broadcast(const Chunk& c);
  void end_streams();
  void fanout();
  nlohmann::ordered_json health() const;
  ~Impl() { streams_of.clear(); }  // while the context their sockets belong to exists
};

// One connection: requests in turn (keep-alive), or one event stream. Lives on the I/O thread.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, DisplayHttpServer::Impl& d, std::string client, std::uint64_t id)
      : stream_(std::move(socket)), d_(d), client_(std::move(client)), id_(id) {
    ++d_.connections;
    ++d_.per_client[client_];
  }
  ~Session() {
    if (--d_.per_client[client_] <= 0) d_.per_client.erase(client_);
    d_.sessions.erase(id_);
    --d_.connections;
  }
  void start() { read_request(); }
  /// Waiting for (the rest of) a request's line and headers: what an idle flood holds.
  bool awaiting_request() const { return state_ == State::kRequest; }
  /// Writing the end of its event stream; it closes itself after.
  bool ending() const { return state_ == State::kEnding; }
  /// Closes at once. May drop the last owner of an event stream: callers hold a reference.
  void close() {
    state_ = State::kClosed;
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.socket().close(ec);
    if (streaming_) {
      streaming_ = false;
      --d_.streams;
      d_.release_stream(client_, this);
    }
  }
  /// Event streams: queue a chunk. A frame replaces a queued frame not yet being written (a
  /// slow client gets the newest), and frames it already has are skipped.
  void push(const Chunk& c) {
    if (state_ != State::kStream) return;
    if (c.frame != 0) {
      if (c.frame <= last_frame_) return;
      last_frame_ = c.frame;
      if (queue_.size() > (writing_ ? 1u : 0u) && queue_.back().frame != 0) {
        queue_.back() = c;
        return;
      }
    }
    queue_.push_back(c);
    write_next();
  }
  /// Ends an event stream: `last` (may be empty), then the last chunk, then the connection.
  void end_stream(const std::string& last) {
    if (state_ != State::kStream) return;
    if (!last.empty()) queue_.push_back({std::make_shared<const std::string>(last), 0});
    queue_.push_back({nullptr, 0});
    state_ = State::kEnding;
    write_next();
  }

 private:
  enum class State { kRequest, kBusy, kStream, kEnding, kClosed };

  void read_request() {
    state_ = State::kRequest;
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(kMaxHeaderBytes));
    parser_->body_limit(kMaxBody);
    stream_.expires_after(std::chrono::milliseconds(d_.config.header_timeout_ms));
    http::async_read_header(stream_, buffer_, *parser_,
                            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              self->on_header(ec);
                            });
  }

  static bool is_parse_error(const beast::error_code& ec) {
    return &ec.category() == &http::make_error_code(http::error::bad_target).category() &&
           ec != http::error::end_of_stream;
  }

  void on_header(beast::error_code ec) {
    if (ec == http::error::header_limit) {
      // A request line longer than the target bound (no line end in it) is a long URL.
      const auto data = buffer_.data();
      const std::string_view seen(static_cast<const char*>(data.data()), data.size());
      const auto eol = seen.find("\r\n");
      if (eol == std::string_view::npos || eol > kMaxTarget) {
        return refuse(json_error(414, "URL longer than 8 KiB"));
      }
      return refuse(json_error(431, "request headers longer than 16 KiB"));
    }
    if (ec == http::error::body_limit) {  // a Content-Length over the bound, seen in the header
      return refuse(json_error(413, "request body larger than 64 KiB"));
    }
    if (ec && is_parse_error(ec)) return refuse(json_error(400, "malformed request"));
    if (ec) return close();  // closed, timed out (slowloris, idle keep-alive) or shut down
    state_ = State::kBusy;
    if (parser_->get().target().size() > kMaxTarget) {
      return refuse(json_error(414, "URL longer than 8 KiB"));
    }
    if (parser_->chunked()) {  // no client of this page sends one; its size is not known
      return refuse(json_error(411, "a body needs a Content-Length (no chunked uploads)"));
    }
    if (parser_->content_length().value_or(0) > kMaxBody) {
      return refuse(json_error(413, "request body larger than 64 KiB"));
    }
    if (parser_->is_done()) return route();
    http::async_read(stream_, buffer_, *parser_,  // within the same deadline
                     [self = shared_from_this()](beast::error_code e, std::size_t) {
                       if (e == http::error::body_limit) {
                         return self->refuse(json_error(413, "request body larger than 64 KiB"));
                       }
                       if (e) return self->close();
                       self->route();
                     });
  }

  void route();
  Response joystick(const http::request<http::string_body>& req) const;

  /// Sends res; then the next request on this connection, or a graceful close.
  void reply(Response res) {
    const auto& req = parser_->get();
    res.version(req.version());
    res.keep_alive(req.keep_alive() && !d_.stopping);
    res.prepare_payload();
    if (req.method() == http::verb::head) res.body().clear();
    write(std::move(res), false);
  }

  /// Sends res and closes, reading (and dropping) what the client still sends for up to 1 s, so
  /// that its kernel does not reset the connection before it has read the answer. No FIN is
  /// sent meanwhile: a client that sees one while it still writes may report a broken pipe
  /// instead of the answer (Node's does); it closes once it has read the answer.
  void refuse(Response res) {
    res.keep_alive(false);
    res.prepare_payload();
    write(std::move(res), true);
  }

  void write(Response res, bool linger) {
    state_ = State::kBusy;
    res_ = std::move(res);
    stream_.expires_after(kWriteTimeout);
    http::async_write(stream_, res_,
                      [self = shared_from_this(), linger](beast::error_code ec, std::size_t) {
                        if (ec) return self->close();
                        if (linger) return self->linger();
                        if (self->res_.keep_alive()) return self->read_request();
                        self->close();
                      });
  }

  void linger() {
    stream_.expires_after(std::chrono::seconds(1));
    drain();
  }
  void drain() {
    buffer_.consume(buffer_.size());
    stream_.async_read_some(buffer_.prepare(64 * 1024),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->drained_ += n;
                              if (ec || self->drained_ > 4 * 1024 * 1024) return self->close();
                              self->buffer_.commit(n);
                              self->drain();
                            });
  }

  void start_stream();
  void write_next() {
    if (writing_ || queue_.empty() || state_ == State::kClosed) return;
    writing_ = true;
    stream_.expires_after(kWriteTimeout);
    auto done = [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) return self->close();
      const bool last = !self->queue_.front().text;
      self->queue_.pop_front();
      if (last) return self->close();
      self->write_next();
    };
    const Chunk& c = queue_.front();
    if (!c.text) {
      asio::async_write(stream_, http::make_chunk_last(), std::move(done));
    } else {
      asio::async_write(stream_, http::make_chunk(asio::buffer(*c.text)), std::move(done));
    }
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Response res_;  // the answer being written
  DisplayHttpServer::Impl& d_;
  std::string client_;
  std::uint64_t id_;
  State state_ = State::kRequest;
  std::size_t drained_ = 0;
  // Event stream:
  bool streaming_ = false;
  bool writing_ = false;
  std::uint64_t last_frame_ = 0;
  std::deque<Chunk> queue_;  // front is being written while writing_
  std::unique_ptr<http::response<http::empty_body>> sse_header_;
  std::unique_ptr<http::response_serializer<http::empty_body>> sse_serializer_;
};

void Session::route() {
  const auto& req = parser_->get();
  const std::string_view target(req.target().data(), req.target().size());
  const std::string_view path = target.substr(0, target.find('?'));
  const http::verb m = req.method();
  const bool get = m == http::verb::get || m == http::verb::head;
  if (path == "/api/joystick") {
    if (m != http::verb::post) return reply(json_error(405, "POST only"));
    return reply(joystick(req));
  }
  if (!get) return reply(json_error(405, "GET only"));
  if (path == "/events") return start_stream();
  if (path == "/api/layout") return reply(answer(200, d_.layout, "application/json"));
  if (path == "/healthz") {
    return reply(answer(200, json_text(d_.health(), 2) + "\n", "application/json"));
  }
  if (path == "/favicon.ico") return reply(answer(204, "", ""));
  for (const WebAsset& a : web_assets()) {
    if (path == a.path || (path == "/" && a.path == std::string_view("/index.html"))) {
      return reply(answer(200, std::string(a.data), a.content_type));
    }
  }
  reply(json_error(404, "no such page"));
}

Response Session::joystick(const http::request<http::string_body>& req) const {
  if (!d_.joystick) {
    return json_error(403, "browser joystick input is off (accept_browser_joystick)");
  }
  // JSON only: a cross-site page cannot send it without a CORS preflight, which is refused.
  const auto type = req[http::field::content_type];
  if (type.substr(0, 16) != "application/json") {
    return json_error(415, "Content-Type must be application/json");
  }
  const std::string error = d_.joystick(req.body());
  if (!error.empty()) return json_error(400, error);
  return answer(204, "", "");
}

void Session::start_stream() {
  if (d_.stopping || d_.hub->closed()) return refuse(json_error(503, "shutting down"));
  if (!d_.admit_stream(client_, shared_from_this())) {
    return refuse(json_error(503, "too many event streams"));
  }
  streaming_ = true;
  ++d_.streams;
  state_ = State::kStream;
  sse_header_ = std::make_unique<http::response<http::empty_body>>(http::status::ok, 11);
  common_headers(sse_header_->base());
  sse_header_->set(http::field::content_type, "text/event-stream");
  sse_header_->set("X-Accel-Buffering", "no");
  sse_header_->chunked(true);
  sse_serializer_ = std::make_unique<http::response_serializer<http::empty_body>>(*sse_header_);
  writing_ = true;  // chunks queue behind the header
  queue_.push_back({std::make_shared<const std::string>("retry: 500\n\n"), 0});  // [ms]
  stream_.expires_after(kWriteTimeout);
  http::async_write_header(stream_, *sse_serializer_,
                           [self = shared_from_this()](beast::error_code ec, std::size_t) {
                             self->writing_ = false;
                             if (ec) return self->close();
                             self->write_next();
                           });
  if (auto item = d_.hub->wait_newer(0, std::chrono::milliseconds(0))) {  // the current frame
    push({std::make_shared<const std::string>("id: " + std::to_string(item->sequence) +
                                              "\ndata: " + item->frame + "\n\n"),
          item->sequence});
  }
}

void DisplayHttpServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    on_accept(ec, std::move(socket));
  });
}

void DisplayHttpServer::Impl::on_accept(beast::error_code ec, tcp::socket socket) {
  if (stopping || ec == asio::error::operation_aborted) return;
  if (ec) {  // e.g. out of file descriptors: try again shortly rather than spin
    spdlog::warn("http: accept failed: {}", ec.message());
    retry.expires_after(std::chrono::milliseconds(100));
    retry.async_wait([this](beast::error_code e) {
      if (!e && !stopping) accept();
    });
    return;
  }
  beast::error_code peer_ec;
  const auto peer = socket.remote_endpoint(peer_ec);
  const std::string client = peer_ec ? std::string("?") : peer.address().to_string();
  const auto mine = per_client.find(client);
  const bool over_client =
      mine != per_client.end() && mine->second >= config.connections_per_client;
  if (over_client || (connections.load() >= config.connections && !make_room())) {
    ++refused;
    socket.close(peer_ec);
  } else {
    const std::uint64_t id = next_id++;
    auto s = std::make_shared<Session>(std::move(socket), *this, client, id);
    sessions[id] = s;
    s->start();
  }
  accept();
}

bool DisplayHttpServer::Impl::make_room() {
  for (auto& [id, weak] : sessions) {
    if (auto s = weak.lock(); s && s->awaiting_request()) {
      s->close();
      return true;
    }
  }
  return false;
}

bool DisplayHttpServer::Impl::admit_stream(const std::string& client,
                                           const std::shared_ptr<Session>& s) {
  std::size_t open = 0;
  for (auto& [c, list] : streams_of) open += list.size();
  const bool full = static_cast<int>(open) >= config.streams;
  auto it = streams_of.find(client);
  if (full && it == streams_of.end()) return false;  // every slot is another address's
  auto& mine = it != streams_of.end() ? it->second : streams_of[client];
  if (full || static_cast<int>(mine.size()) >= config.streams_per_client) {
    // This client opened a newer stream: end its oldest and say why, so that page does not
    // reconnect and evict this one in turn.
    mine.front()->end_stream(
        "event: evicted\ndata: replaced by a newer page from this address\n\n");
    mine.pop_front();  // its pending write keeps it until its last chunk is out
  }
  mine.push_back(s);
  return true;
}

void DisplayHttpServer::Impl::release_stream(const std::string& client, const Session* s) {
  auto it = streams_of.find(client);
  if (it == streams_of.end()) return;
  auto& list = it->second;
  auto found = std::find_if(list.begin(), list.end(), [s](const auto& p) { return p.get() == s; });
  if (found == list.end()) return;
  std::shared_ptr<Session> keep = std::move(*found);  // destroyed after the erase, not during
  list.erase(found);
  if (list.empty()) streams_of.erase(it);
}

void DisplayHttpServer::Impl::broadcast(const Chunk& c) {
  for (auto& [client, list] : streams_of) {
    for (auto& s : list) s->push(c);
  }
}

void DisplayHttpServer::Impl::end_streams() {
  for (auto& [client, list] : streams_of) {
    for (auto& s : list) s->end_stream("");  // a clean end: the page reconnects (retry)
  }
}

// Waits on the hub and hands each new frame to the I/O thread; an idle comment after 1 s
// without frames finds connections that closed meanwhile.
void DisplayHttpServer::Impl::fanout() {
  std::uint64_t last = 0;
  auto last_sent = Clock::now();
  while (!stop_fanout) {
    const auto item = hub->wait_newer(last, 200ms);
    if (hub->closed()) {
      asio::post(ioc, [this] { end_streams(); });
      return;
    }
    Chunk c;
    if (item) {
      last = item->sequence;
      c = {std::make_shared<const std::string>("id: " + std::to_string(item->sequence) +
                                               "\ndata: " + item->frame + "\n\n"),
           item->sequence};
    } else if (Clock::now() - last_sent > 1s) {
      c = {std::make_shared<const std::string>(": idle\n\n"), 0};
    } else {
      continue;
    }
    last_sent = Clock::now();
    asio::post(ioc, [this, c] { broadcast(c); });
  }
}

nlohmann::ordered_json DisplayHttpServer::Impl::health() const {
  nlohmann::ordered_json h = hub->health();
  h["event_streams"] = streams.load();
  h["connections"] = connections.load();
  h["refused_connections"] = refused.load();
  return h;
}

DisplayHttpServer::DisplayHttpServer(const HttpConfig& config, std::string layout, FrameHub& hub,
                                     JoystickHandler joystick)
    : impl_(std::make_shared<Impl>()) {
  if (config.streams < 1 || config.streams_per_client < 1 || config.connections < 1 ||
      config.connections_per_client < 1 || config.header_timeout_ms < 100) {
    throw std::invalid_argument("http: limits must be >= 1 (header timeout >= 100 ms)");
  }
  Impl& d = *impl_;
  d.config = config;
  d.layout = std::move(layout);
  d.hub = &hub;
  d.joystick = std::move(joystick);
  const std::string where = config.bind + ":" + std::to_string(config.port);
  beast::error_code ec;
  tcp::resolver resolver(d.ioc);
  const auto found = resolver.resolve(config.bind, std::to_string(config.port),
                                      tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || found.empty()) throw std::runtime_error("http: cannot resolve " + where);
  const tcp::endpoint endpoint = found.begin()->endpoint();
  d.acceptor.open(endpoint.protocol(), ec);
  if (!ec) d.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) d.acceptor.bind(endpoint, ec);
  if (!ec) d.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("http: cannot listen on " + where + " (" + ec.message() +
                             "; address in use or not on this machine?)");
  }
  d.port = d.acceptor.local_endpoint().port();
}

DisplayHttpServer::~DisplayHttpServer() { stop(); }

int DisplayHttpServer::port() const { return impl_->port; }

void DisplayHttpServer::start() {
  Impl& d = *impl_;
  if (d.io_thread.joinable()) return;
  d.accept();
  d.io_thread = std::thread([&d] {
    d.ioc.run();
    d.io_done = true;
  });
  d.fanout_thread = std::thread([&d] { d.fanout(); });
}

void DisplayHttpServer::stop() {
  Impl& d = *impl_;
  if (!d.io_thread.joinable()) return;
  d.stop_fanout = true;
  d.fanout_thread.join();  // within 200 ms (its wait)
  asio::post(d.ioc, [&d] {
    d.stopping = true;
    beast::error_code ec;
    d.acceptor.close(ec);
    d.retry.cancel();
    std::vector<std::shared_ptr<Session>> open;
    for (auto& [id, weak] : d.sessions) {
      if (auto s = weak.lock(); s && !s->ending()) open.push_back(std::move(s));
    }
    for (auto& s : open) s->close();  // an ending stream sends its last chunk first (< 1 s)
  });
  // Every handler ends once its socket is closed; a bounded wait, then the loop is stopped.
  const auto until = Clock::now() + 1s;
  while (!d.io_done && Clock::now() < until) std::this_thread::sleep_for(5ms);
  d.ioc.stop();
  d.io_thread.join();
}

}  // namespace coteach::display
