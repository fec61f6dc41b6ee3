// The page's server (docs/telemetry.md): static files at /, a WebSocket at
// /ws that streams telemetry frames and takes protocol requests. Part of
// CommandServer (io/command_server.h), on its thread.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/server_impl.h"

namespace diffctl {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;

namespace {

constexpr std::size_t kMaxWsMessage = 64 * 1024;  // above: the connection fails (close 1009)
constexpr int kTimingEvery = 30;                  // frames between two with timing
constexpr std::size_t kMaxScenePath = 2000;       // path points sent for display
constexpr int kSendBuffer = 64 * 1024;            // SO_SNDBUF of a WebSocket [bytes]
constexpr auto kRequestTimeout = std::chrono::seconds(30);  // an HTTP request's read
constexpr auto kRefusedTimeout = std::chrono::seconds(2);   // a refused connection's request

std::string Dump(const nlohmann::ordered_json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::ordered_json Pose(const Pose2& p) { return {p.x, p.y, p.h}; }

std::string_view MimeType(std::string_view path) {
  const auto ext = path.substr(std::min(path.size(), path.rfind('.')));
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".woff2") return "font/woff2";
  return "application/octet-stream";
}

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// A header's value quoted in a message: clipped, printable ASCII only.
std::string Quoted(std::string_view text) {
  std::string out;
  for (char c : text.substr(0, 80)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (text.size() > 80) out += "...";
  return out;
}

// Whether a request's Host names this server by a loopback address (a
// literal, 127.0.0.0/8 or [::1]) or `localhost`, with the bound port. A DNS
// name is never accepted without a token: a site can point its own name at
// 127.0.0.1 (DNS rebinding) and its page would then be "same origin".
bool IsLoopbackHostHeader(std::string_view host_header, int bound_port) {
  const std::string host = Lower(host_header);
  std::string name, port;
  bool has_port = false;
  if (!host.empty() && host.front() == '[') {
    const std::size_t close = host.find(']');
    if (close == std::string::npos) return false;
    name = host.substr(1, close - 1);
    const std::string rest = host.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return false;
      has_port = true;
      port = rest.substr(1);
    }
    boost::system::error_code ec;
    const auto address = asio::ip::make_address_v6(name, ec);
    if (ec || !address.is_loopback()) return false;
  } else {
    const std::size_t colon = host.find(':');
    name = host.substr(0, colon);
    if (colon != std::string::npos) {
      has_port = true;
      port = host.substr(colon + 1);
    }
    if (name != "localhost") {
      boost::system::error_code ec;
      const auto address = asio::ip::make_address_v4(name, ec);
      if (ec || !address.is_loopback()) return false;
    }
  }
  if (!has_port) return bound_port == 80;
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  return std::stoi(port) == bound_port;
}

// The drawn body's length per track width: the page's default robot drawing,
// 75 mm long on its 70 mm track (web/src/decode.js), scaled with the track.
constexpr double kDrawnLengthPerTrack = 1.07;

constexpr const char* kNotBuiltPage =
    "<!doctype html><meta charset=utf-8><title>diffctl</title>"
    "<body style='font-family:sans-serif;background:#111;color:#ddd;padding:2em'>"
    "<h1>diffctl</h1><p>The page is not built. Run <code>./dev build</code> (it runs "
    "<code>npm ci &amp;&amp; npm run build</code> in <code>web/</code>), or give "
    "<code>--web-root DIR</code>. The WebSocket <code>/ws</code> works already.</p>";

}  // namespace

// ------------------------------------------------------------ WebSocket ----

class WebSession : public std::enable_shared_from_this<WebSession> {
 public:
  using Impl = CommandServer::Impl;
  WebSession(Impl* server, tcp::socket&& socket, std::string peer, std::string address)
      : server_(server), ws_(std::move(socket)), client_(server->options) {
    client_.peer = std::move(peer);
    client_.address = std::move(address);
  }

  /// Accepts the WebSocket; with `refuse`, says why (an error reply) and closes.
  void Start(http::request<http::string_body> request, std::string refuse = "") {
    // A message a little over the line limit still gets its error reply; far over, the close.
    ws_.read_message_max(std::max(kMaxWsMessage, 2 * MaxLine()));
    // A small kernel send buffer: a client that stalls is dropped frames after
    // about 2 s of them at 30 Hz, instead of getting seconds of stale ones later.
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().set_option(asio::socket_base::send_buffer_size(kSendBuffer), ec);
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(10);
    timeout.idle_timeout = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(server_->options.limits.idle_timeout_s));
    timeout.keep_alive_pings = true;
    ws_.set_option(timeout);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "diffctl"); }));
    auto self = shared_from_this();
    ws_.async_accept(request, [this, self, refuse = std::move(refuse)](beast::error_code ec) {
      if (ec) {
        Close();
        return;
      }
      open_ = true;
      server_->counters.ws_open.fetch_add(1, std::memory_order_relaxed);
      if (!refuse.empty()) {
        closing_ = true;  // closed (1008) once the reply is written
        Queue(Strip(EncodeError(refuse, "")), false);
        return;
      }
      Queue(server_->HelloMessage(), false);
      if (client_.authed) SendHistoryAndScene();
      Read();
    });
  }

  /// A frame for this client: dropped when the previous one is still queued.
  void SendFrame(const std::string& body) {
    if (!open_ || !client_.authed) return;
    ++seq_;
    if (frame_queued_) {
      ++dropped_;
      server_->counters.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    frame_queued_ = true;
    Queue(fmt::format("{{\"type\":\"frame\",\"seq\":{},\"dropped\":{},{}", seq_, dropped_, body), true);
  }

  void SendScene(const std::string& scene) {
    if (open_ && client_.authed) Queue(scene, false);
  }

  void Close() {
    if (closed_) return;
    closed_ = true;
    if (open_) server_->counters.ws_open.fetch_sub(1, std::memory_order_relaxed);
    open_ = false;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
    server_->counters.open.fetch_sub(1, std::memory_order_relaxed);
    server_->web_sessions.erase(shared_from_this());
  }

 private:
  std::size_t MaxLine() const { return static_cast<std::size_t>(server_->params.server.max_line_bytes); }

  void Read() {
    auto self = shared_from_this();
    ws_.async_read(buffer_, [this, self](beast::error_code ec, std::size_t) {
      if (ec || closed_) {
        Close();  // closed by the client, a protocol error, or a message over 64 KiB
        return;
      }
      const std::int64_t arrival = MonotonicNs();
      const std::string text = beast::buffers_to_string(buffer_.data());
      buffer_.consume(buffer_.size());
      if (!ws_.got_text()) {
        server_->counters.rejected.fetch_add(1, std::memory_order_relaxed);
        Queue(Strip(EncodeError("binary messages are not requests: send each request as a text "
                                "message (a JSON object, docs/protocol.md)",
                                "")),
              false);
      } else if (text.size() > MaxLine()) {
        server_->counters.requests.fetch_add(1, std::memory_order_relaxed);
        server_->counters.too_long.fetch_add(1, std::memory_order_relaxed);
        server_->counters.rejected.fetch_add(1, std::memory_order_relaxed);
        Queue(Strip(EncodeError(fmt::format("message is {} bytes; at most {} allowed "
                                            "(server.max_line_bytes)",
                                            text.size(), MaxLine()),
                                "")),
              false);
      } else {
        const bool was_authed = client_.authed;
        HandleResult r = server_->Handle(client_, text, arrival);
        Queue(Strip(r.reply), false);
        if (!was_authed && client_.authed) SendHistoryAndScene();
        if (r.close) {
          closing_ = true;
          return;
        }
      }
      Read();
    });
  }

  // What a late viewer missed: the trails so far, then what is running.
  void SendHistoryAndScene() {
    Queue(server_->HistoryMessage(), false);
    if (!server_->scene.empty()) Queue(server_->scene, false);
  }

  static std::string Strip(std::string line) {
    if (!line.empty() && line.back() == '\n') line.pop_back();
    return line;
  }

  struct Out {
    std::string text;
    bool frame;
  };

  void Queue(std::string text, bool frame) {
    if (closed_) return;
    pending_bytes_ += text.size();
    out_.push_back({std::move(text), frame});
    if (pending_bytes_ > server_->options.max_pending_reply_bytes) {
      Close();  // the client does not read: it is not waited for
      return;
    }
    if (out_.size() == 1) Write();
  }

  void Write() {
    auto self = shared_from_this();
    ws_.text(true);
    ws_.async_write(asio::buffer(out_.front().text), [this, self](beast::error_code ec, std::size_t) {
      if (ec || closed_) {
        Close();
        return;
      }
      if (out_.front().frame) {
        frame_queued_ = false;
        server_->counters.frames_sent.fetch_add(1, std::memory_order_relaxed);
      }
      pending_bytes_ -= out_.front().text.size();
      out_.pop_front();
      if (!out_.empty()) {
        Write();
      } else if (closing_) {
        auto s = shared_from_this();
        ws_.async_close(websocket::close_code::policy_error, [this, s](beast::error_code) { Close(); });
      }
    });
  }

  Impl* server_;
  websocket::stream<beast::tcp_stream> ws_;
  ClientState client_;
  beast::flat_buffer buffer_;
  std::deque<Out> out_;
  std::size_t pending_bytes_ = 0;
  std::int64_t seq_ = 0, dropped_ = 0;
  bool frame_queued_ = false;
  bool open_ = false, closing_ = false, closed_ = false;
};

// ----------------------------------------------------------------- HTTP ----

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  using Impl = CommandServer::Impl;
  HttpSession(Impl* server, tcp::socket&& socket) : server_(server), stream_(std::move(socket)) {
    beast::error_code ec;
    const auto ep = stream_.socket().remote_endpoint(ec);
    address_ = ec ? "?" : ep.address().to_string();
    peer_ = ec ? "?" : fmt::format("{}:{}", address_, ep.port());
  }

  void Start() { Read(); }
  /// Answers the connection's first request with 503 and `why`, then closes.
  void Refuse(std::string why) { refuse_ = std::move(why); }
  void Close() { Done(); }

 private:
  void Read() {
    parser_.emplace();
    parser_->header_limit(8192);
    parser_->body_limit(8192);
    stream_.expires_after(refuse_.empty() ? kRequestTimeout : kRefusedTimeout);
    auto self = shared_from_this();
    http::async_read(stream_, buffer_, *parser_, [this, self](beast::error_code ec, std::size_t) {
      if (ec) {
        Done();
        return;
      }
      OnRequest(parser_->release());
    });
  }

  void OnRequest(http::request<http::string_body> req) {
    server_->counters.http_requests.fetch_add(1, std::memory_order_relaxed);
    if (!refuse_.empty()) {
      auto res = Text(req, http::status::service_unavailable, refuse_ + "\n");
      res.keep_alive(false);
      return Reply(std::move(res));
    }
    const std::string host(req[http::field::host]);
    const int port = server_->bound_http_port;
    if (server_->options.token.empty() && !IsLoopbackHostHeader(host, port)) {
      // Every request, the page's files too: a rebound name gets nothing from this server.
      return Reply(Text(req, http::status::forbidden,
                        fmt::format("Host '{}' refused: without a token this server answers only to "
                                    "http://127.0.0.1:{}/, http://localhost:{}/ or "
                                    "http://[::1]:{}/ (another name may be a site's own name "
                                    "pointed at this machine); open one of those, or give the "
                                    "server a token (--token-file)\n",
                                    Quoted(host), port, port, port)));
    }
    if (websocket::is_upgrade(req)) {
      if (req.target() != "/ws") return Reply(Text(req, http::status::not_found, "no WebSocket here: use /ws\n"));
      // Only pages of this server (or non-browser clients, without Origin) may
      // open the WebSocket: another site open in the same browser may not.
      const auto origin = req[http::field::origin];
      if (!origin.empty() && Lower(std::string_view(origin.data(), origin.size())) != "http://" + Lower(host)) {
        return Reply(Text(req, http::status::forbidden,
                          "WebSocket from another origin refused: open the page from this server\n"));
      }
      std::string refuse;
      if (!server_->options.token.empty() && server_->AuthLockedOut(address_, SteadyClock::now())) {
        server_->counters.refused.fetch_add(1, std::memory_order_relaxed);
        refuse = server_->LockOutMessage();
      }
      stream_.expires_never();
      auto session = std::make_shared<WebSession>(server_, stream_.release_socket(), peer_, address_);
      server_->web_sessions.insert(session);  // the connection is the WebSession's now
      handed_over_ = true;
      server_->http_sessions.erase(shared_from_this());
      session->Start(std::move(req), std::move(refuse));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return Reply(Text(req, http::status::method_not_allowed, "GET only\n"));
    }
    std::string target(req.target().substr(0, req.target().find('?')));
    if (target == "/") target = "/index.html";
    if (target.empty() || target.front() != '/' || target.find("..") != std::string::npos ||
        target.find('\0') != std::string::npos || target.find('\\') != std::string::npos) {
      return Reply(Text(req, http::status::bad_request, "bad path\n"));
    }
    const std::string root = server_->options.web_root;
    const std::string path = root + target;
    beast::error_code ec;
    http::file_body::value_type body;
    if (!root.empty()) body.open(path.c_str(), beast::file_mode::scan, ec);
    if (root.empty() || ec) {
      if (target == "/index.html") {
        return Reply(Text(req, http::status::ok, kNotBuiltPage, "text/html; charset=utf-8"));
      }
      return Reply(Text(req, http::status::not_found, "not found\n"));
    }
    const auto size = body.size();
    http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                        std::make_tuple(http::status::ok, req.version())};
    res.set(http::field::server, "diffctl");
    res.set(http::field::content_type, std::string(MimeType(path)));
    res.set(http::field::cache_control, "no-cache");
    res.content_length(size);
    res.keep_alive(req.keep_alive());
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> head{http::status::ok, req.version()};
      head.set(http::field::content_type, std::string(MimeType(path)));
      head.content_length(size);
      head.keep_alive(req.keep_alive());
      return Reply(std::move(head));
    }
    Reply(std::move(res));
  }

  static http::response<http::string_body> Text(const http::request<http::string_body>& req,
                                                http::status status, std::string body,
                                                std::string_view type = "text/plain; charset=utf-8") {
    http::response<http::string_body> res{status, req.version()};
    res.set(http::field::server, "diffctl");
    res.set(http::field::content_type, std::string(type));
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
  }

  template <class Body>
  void Reply(http::response<Body>&& res) {
    auto sp = std::make_shared<http::response<Body>>(std::move(res));
    auto self = shared_from_this();
    http::async_write(stream_, *sp, [this, self, sp](beast::error_code ec, std::size_t) {
      if (ec || !sp->keep_alive()) {
        beast::error_code e;
        stream_.socket().shutdown(tcp::socket::shutdown_send, e);
        Done();
        return;
      }
      Read();
    });
  }

  void Done() {
    if (done_ || handed_over_) return;
    done_ = true;
    server_->counters.open.fetch_sub(1, std::memory_order_relaxed);
    beast::error_code ec;
    stream_.socket().close(ec);
    server_->http_sessions.erase(shared_from_this());
  }

  Impl* server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string peer_, address_;
  std::string refuse_;  // not empty: over server.max_connections
  bool handed_over_ = false, done_ = false;
};

void CommandServer::Impl::AcceptHttp() {
  http_acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (!http_acceptor.is_open()) return;
    if (!ec) {
      counters.connections.fetch_add(1, std::memory_order_relaxed);
      counters.open.fetch_add(1, std::memory_order_relaxed);
      auto session = std::make_shared<HttpSession>(this, std::move(socket));
      http_sessions.insert(session);
      if (Refusing(OpenSessions())) {
        counters.refused.fetch_add(1, std::memory_order_relaxed);
        session->Refuse(TooManyMessage());
      }
      session->Start();
    }
    AcceptHttp();
  });
}

void CommandServer::Impl::CloseWebSessions() {
  const auto http_open = http_sessions;  // Close erases
  for (const auto& s : http_open) s->Close();
  const auto open = web_sessions;
  for (const auto& s : open) s->Close();
}

// ------------------------------------------------------------ telemetry ----

std::string CommandServer::Impl::HelloMessage() const {
  nlohmann::ordered_json j;
  j["type"] = "hello";
  j["version"] = 1;
  j["source"] = options.source;
  j["field"] = {{"x_min", params.field.x_min_m},
                {"x_max", params.field.x_max_m},
                {"y_min", params.field.y_min_m},
                {"y_max", params.field.y_max_m}};
  j["robot"] = {{"track_width", params.robot.track_width_m},
                {"wheel_radius", params.robot.wheel_radius_m},
                {"length", kDrawnLengthPerTrack * params.robot.track_width_m}};
  j["limits"] = {{"v_max", params.limits.v_max_mps}, {"w_max", params.limits.w_max_radps}};
  j["controller_period"] = params.controller.period_s;
  j["telemetry_rate"] = options.telemetry_rate_hz;
  j["simulated"] = options.simulated;
  j["requires_token"] = !options.token.empty();
  if (options.source == "replay") {
    j["replay"] = {{"t_start", options.replay_t_start},
                   {"t_end", options.replay_t_end},
                   {"file", options.replay_file},
                   {"speed", options.replay_speed}};
  }
  return Dump(j);
}

std::string CommandServer::Impl::SceneMessage(const LiveStatus& s) const {
  nlohmann::ordered_json j;
  j["type"] = "scene";
  j["version"] = s.command_id * 1'000'000 + s.virtual_points_version % 1'000'000;
  nlohmann::ordered_json vp = nlohmann::ordered_json::array();
  for (int i = 0; i < s.num_virtual_points; ++i) vp.push_back(Pose(s.virtual_points[i]));
  j["virtual_points"] = vp;
  // What is running: the last command applied, from the script or a client.
  const Command* command = nullptr;
  std::span<const Waypoint> points;
  if (s.last_from_port) {
    for (const SubmittedCommand& c : submitted) {
      if (c.seq == s.last_port_command) {
        command = &c.command;
        points = c.points;
      }
    }
  } else if (port != nullptr && s.last_script_command >= 0 &&
             s.last_script_command < static_cast<std::int64_t>(port->ScriptCommands().size())) {
    command = &port->ScriptCommands()[static_cast<std::size_t>(s.last_script_command)].command;
    points = command->points;
  }
  nlohmann::ordered_json targets = nlohmann::ordered_json::array();
  nlohmann::ordered_json path = nlohmann::ordered_json::array();
  auto target = [](const Waypoint& w) {
    return nlohmann::ordered_json{w.x_m, w.y_m, w.has_heading ? nlohmann::ordered_json(w.h_rad) : nullptr};
  };
  if (command != nullptr && s.mode != MotionMode::kHalted && s.mode != MotionMode::kIdle) {
    if (command->type == CommandType::kSetPoint) targets.push_back(target(command->target));
    if (command->type == CommandType::kSetTrajectory) {
      for (const Waypoint& w : points) targets.push_back(target(w));
    }
    if (command->type == CommandType::kFollowPath && !points.empty()) {
      const std::size_t step = (points.size() + kMaxScenePath - 1) / kMaxScenePath;
      for (std::size_t i = 0; i < points.size(); i += step) path.push_back({points[i].x_m, points[i].y_m});
      if ((points.size() - 1) % step != 0) path.push_back({points.back().x_m, points.back().y_m});
      targets.push_back(target(points.back()));
    }
  }
  j["targets"] = targets;
  j["path"] = path;
  return Dump(j);
}

// The timer looks for a new snapshot four times a frame period: a frame goes out as soon as the control task has published a
// new cycle and a frame period has passed since the last one. So frames never
// repeat a cycle, and a cycle reaches the page within about a quarter of a
// frame period (or the control period, if that is longer than the frame's).
void CommandServer::Impl::StartTelemetry() {
  const double rate = std::clamp(options.telemetry_rate_hz, 0.1, 1000.0);
  const double tick = std::clamp(0.25 / rate, 0.001, 0.05);
  telemetry_timer.expires_after(std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(tick)));
  telemetry_timer.async_wait([this](beast::error_code ec) {
    if (ec) return;
    TelemetryTick();
    StartTelemetry();
  });
}

// Frames are built here, on the server's thread, from the snapshot the
// control task publishes every cycle (never on the control task).
void CommandServer::Impl::TelemetryTick() {
  if (port == nullptr) return;
  const LiveStatus& s = port->ReadStatus();
  if (s.cycles == 0) return;  // nothing to show before the first control cycle
  const SteadyClock::time_point now = SteadyClock::now();
  const double rate = std::clamp(options.telemetry_rate_hz, 0.1, 1000.0);
  const auto frame_period = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(0.95 / rate));  // (a tick's jitter must not skip a frame)
  if (s.cycles == last_frame_cycles && s.t_s == last_frame_t) return;  // nothing new (a replay seeks: t moves)
  if (now - last_frame_sent < frame_period) return;
  last_frame_cycles = s.cycles;
  last_frame_t = s.t_s;
  last_frame_sent = now;
  // Recorded and the scene kept up to date with nobody watching: a page that opens later gets them.
  RecordHistory(s);
  const bool command_changed = s.command_id != scene_command_id;
  if (command_changed || (s.virtual_points_version != scene_points_version &&
                          now - last_scene_sent >= std::chrono::milliseconds(200))) {
    scene = SceneMessage(s);
    scene_command_id = s.command_id;
    scene_points_version = s.virtual_points_version;
    last_scene_sent = now;
    for (const auto& w : web_sessions) w->SendScene(scene);
  }
  if (web_sessions.empty()) return;
  nlohmann::ordered_json j;
  j["t"] = s.t_s;
  if (s.published_ns > 0) j["published_ns"] = s.published_ns;
  j["pose"] = Pose(s.estimate);
  j["cov"] = s.covariance;
  if (s.has_truth) j["truth"] = Pose(s.truth);
  j["ref"] = Pose(s.ref);
  j["error"] = {s.error.x, s.error.y, s.error.h};
  j["vel"] = {{"ref", {s.reference.v, s.reference.w}},
              {"des", {s.desired.v, s.desired.w}},
              {"meas", {s.measured.v, s.measured.w}}};
  j["duty"] = {s.duty_pct.left, s.duty_pct.right};
  j["theta"] = s.theta;
  j["mode"] = MotionModeName(s.mode);
  j["reason"] = s.mode == MotionMode::kHalted ? nlohmann::ordered_json(HaltReasonName(s.halt_reason))
                                              : nlohmann::ordered_json(nullptr);
  j["vision"] = s.vision ? 1 : 0;
  if (s.has_link) {
    // The link's health, brief (status has all of it).
    j["board"] = {{"state", s.link.state.data()},
                  {"lost", s.link.lost},
                  {"age_ms", std::isfinite(s.link.state_age_s) ? s.link.state_age_s * 1e3 : -1.0},
                  {"bad", s.link.bad_frames_host + s.link.bad_frames_board},
                  {"duty_lost", s.link.duty_dropped + s.link.duty_not_applied},
                  {"status", s.link.status},
                  {"battery_mv", s.link.battery_mv}};
  }
  if (s.has_poses) {
    // A network pose source's health, brief (status has all of it).
    const PoseSourceHealth& p = s.poses;
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
    const std::int64_t dropped = p.malformed + p.oversized + p.no_detection + p.camera +
                                 p.wrong_robot + p.low_confidence + p.non_finite +
                                 p.no_orientation + p.out_of_field + p.flood + p.queue_full;
    j["poses"] = {{"type", p.type.data()},
                  {"fps", p.fixes_per_s},
                  {"offset_s", p.offset_valid ? num(p.clock_offset_s) : nlohmann::ordered_json(nullptr)},
                  {"lat_p50_ms", num(p.latency_p50_ms)},
                  {"lat_p99_ms", num(p.latency_p99_ms)},
                  {"age_s", num(p.last_fix_age_s)},
                  {"fixes", p.fixes},
                  {"dropped", dropped},
                  {"filtered", p.gated + p.too_old + p.from_future}};
  }
  if (frames_built++ % kTimingEvery == 0) {
    nlohmann::ordered_json timing;
    for (NodeTask t : kNodeTasks) {
      const TaskStats& st = port->Stats(t);
      timing[NodeTaskName(t)] = {{"runs", st.activations.value()},
                                 {"overruns", st.overruns.value()},
                                 {"wake_p99_us", st.wake_latency.Percentile(0.99) * 1e-3},
                                 {"exec_p99_us", st.execution.Percentile(0.99) * 1e-3},
                                 {"exec_max_us", st.execution.max_ns() * 1e-3}};
    }
    j["timing"] = timing;
  }
  std::string body = Dump(j);
  body.erase(0, 1);  // "{" : SendFrame puts type, seq and dropped first
  for (const auto& w : web_sessions) w->SendFrame(body);
}

// -------------------------------------------------------------- history ----

void TrailRing::Push(double x, double y) {
  if (!std::isfinite(x) || !std::isfinite(y) || xy_.empty()) return;
  const std::size_t cap = capacity();
  if (size_ > 0) {
    const std::size_t last = (head_ + cap - 1) % cap;
    if (std::abs(x - xy_[2 * last]) < kMinStep && std::abs(y - xy_[2 * last + 1]) < kMinStep) return;
  }
  xy_[2 * head_] = x;
  xy_[2 * head_ + 1] = y;
  head_ = (head_ + 1) % cap;
  size_ = std::min(size_ + 1, cap);
}

void CommandServer::Impl::RecordHistory(const LiveStatus& s) {
  if (history_any && s.t_s < history_t_last - 1e-9) ClearHistory();  // a replay went back (seek, loop)
  if (!history_any) history_t_first = s.t_s;
  history_any = true;
  history_t_last = s.t_s;
  history_estimate.Push(s.estimate.x, s.estimate.y);
  if (s.has_truth) history_truth.Push(s.truth.x, s.truth.y);
  history_ref.Push(s.ref.x, s.ref.y);
}

void CommandServer::Impl::ClearHistory() {
  history_estimate.Clear();
  history_truth.Clear();
  history_ref.Clear();
  history_any = false;
  history_t_first = history_t_last = 0.0;
}

// Written by hand: up to 30 000 points, at 0.1 mm (the trails' dots are 2 mm apart).
std::string CommandServer::Impl::HistoryMessage() const {
  std::string out;
  out.reserve(64 + 18 * (history_estimate.size() + history_truth.size() + history_ref.size()));
  auto it = std::back_inserter(out);
  if (history_any) {
    fmt::format_to(it, R"({{"type":"history","t_first":{},"t_last":{})", history_t_first, history_t_last);
  } else {
    out += R"({"type":"history","t_first":null,"t_last":null)";
  }
  auto trail = [&](const char* name, const TrailRing& ring) {
    fmt::format_to(it, R"(,"{}":[)", name);
    bool first = true;
    ring.ForEach([&](double x, double y) {
      fmt::format_to(it, "{}[{:.4f},{:.4f}]", first ? "" : ",", x, y);
      first = false;
    });
    out += ']';
  };
  trail("trail", history_estimate);
  trail("truth", history_truth);
  trail("ref", history_ref);
  out += '}';
  return out;
}

}  // namespace diffctl
