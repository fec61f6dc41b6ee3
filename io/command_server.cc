#include "io/command_server.h"
#include "io/summary_json.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <future>
#include <pthread.h>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/board_protocol.h"
#include "io/server_impl.h"
#include "io/timing_json.h"

namespace diffctl {

// ------------------------------------------------------------ addresses ----

ListenAddress ParseListenAddress(const std::string& text) {
  ListenAddress a;
  std::string host, port;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      throw std::invalid_argument("'" + text + "': expected [IPV6]:PORT");
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string::npos) {
      port = text;
    } else {
      host = text.substr(0, colon);
      port = text.substr(colon + 1);
    }
  }
  if (!host.empty()) a.host = host;
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    throw std::invalid_argument("'" + text + "': expected HOST:PORT with PORT 0-65535");
  }
  a.port = std::stoi(port);
  if (a.port > 65535) throw std::invalid_argument("'" + text + "': PORT must be 0-65535");
  return a;
}

namespace {

// A literal is its own address; a name is asked of the system's resolver.
std::vector<std::string> SystemResolve(const std::string& host) {
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(host, ec);
  if (!ec) return {address.to_string()};
  asio::io_context io;
  tcp::resolver resolver(io);
  const auto results = resolver.resolve(host, "", ec);
  std::vector<std::string> out;
  if (ec) return out;
  for (const auto& r : results) out.push_back(r.endpoint().address().to_string());
  return out;
}

std::string NotLoopbackMessage(const std::string& host) {
  return "listening on " + host +
         " (not a loopback address) needs --token or --token-file: anyone who reaches it could "
         "drive the robot";
}

}  // namespace

bool IsLoopbackHost(const std::string& host) {
  if (host == "localhost") return true;
  const std::vector<std::string> addresses = SystemResolve(host);
  if (addresses.empty()) return false;
  for (const std::string& a : addresses) {
    boost::system::error_code ec;
    const asio::ip::address address = asio::ip::make_address(a, ec);
    if (ec || !address.is_loopback()) return false;
  }
  return true;
}

std::string CheckListenSecurity(const std::string& host, const std::string& token) {
  if (!token.empty() || IsLoopbackHost(host)) return "";
  return NotLoopbackMessage(host);
}

// --------------------------------------------------------------- status ----

namespace {

nlohmann::ordered_json PoseJson(const Pose2& p) { return {p.x, p.y, p.h}; }

}  // namespace

// A motor board's link in `status` (docs/protocol.md "status", docs/board.md).
static nlohmann::ordered_json LinkJson(const LinkHealth& l) {
  auto bits = [](std::uint8_t b) {
    nlohmann::ordered_json names = nlohmann::ordered_json::array();
    for (int i = 0; i < 8; ++i) {
      if ((b >> i) & 1) names.push_back(board::StatusBitName(i));
    }
    return names;
  };
  nlohmann::ordered_json j;
  j["state"] = l.state.data();
  j["lost"] = l.lost;
  j["firmware"] = l.firmware.data();
  j["protocol_version"] = l.protocol_version;
  j["state_age_ms"] = std::isfinite(l.state_age_s) ? nlohmann::ordered_json(l.state_age_s * 1e3)
                                                   : nlohmann::ordered_json(nullptr);
  j["states"] = l.states;
  j["bad_frames"] = {{"host", l.bad_frames_host}, {"board", l.bad_frames_board}};
  j["duty"] = {{"sent", l.duty_sent}, {"dropped", l.duty_dropped}, {"not_applied", l.duty_not_applied}};
  j["status"] = bits(l.status);
  j["status_seen"] = bits(l.status_seen);
  j["battery_mv"] = l.battery_mv;
  j["opens"] = l.opens;
  j["reinits"] = l.reinits;
  j["clock_offset_us"] = l.clock_offset_us;
  return j;
}

std::string CommandServer::Impl::StatusBody() {
  NodePort& port = *this->port;
  const ServerCounters& c = counters;
  const LiveStatus& s = port.ReadStatus();
  nlohmann::ordered_json j;
  j["ok"] = true;
  j["t"] = s.t_s;
  j["pose"] = PoseJson(s.estimate);
  j["covariance"] = s.covariance;
  if (s.has_truth) j["truth"] = PoseJson(s.truth);
  j["mode"] = MotionModeName(s.mode);
  if (s.mode == MotionMode::kHalted) j["reason"] = HaltReasonName(s.halt_reason);
  nlohmann::ordered_json target = nullptr;
  if (s.target.active) {
    target = {{"index", s.target.index},
              {"count", s.target.count},
              {"x", s.target.target.x_m},
              {"y", s.target.target.y_m}};
    if (s.target.target.has_heading) target["h"] = s.target.target.h_rad;
    target["final"] = s.target.final;
  }
  j["target"] = target;
  j["velocity"] = {{"reference", {s.reference.v, s.reference.w}},
                   {"desired", {s.desired.v, s.desired.w}},
                   {"measured", {s.measured.v, s.measured.w}}};
  j["duty"] = {s.duty_pct.left, s.duty_pct.right};
  j["theta"] = s.theta;
  j["cycles"] = s.cycles;
  nlohmann::ordered_json commands;
  commands["accepted"] = s.commands_accepted;
  commands["rejected"] = s.commands_rejected + c.rejected.load(std::memory_order_relaxed);
  commands["rejected_by_controller"] = s.commands_rejected;
  commands["rejected_by_server"] = c.rejected.load(std::memory_order_relaxed);
  commands["rate_limited"] = c.rate_limited.load(std::memory_order_relaxed);
  commands["mailbox_full"] = c.mailbox_full.load(std::memory_order_relaxed);
  commands["discarded_by_halt"] = s.commands_discarded;
  commands["watchdog_stops"] = s.watchdog_stops;
  if (!s.last_rejection.empty()) commands["last_rejection"] = s.last_rejection.str();
  j["commands"] = commands;
  nlohmann::ordered_json timing;
  for (NodeTask t : kNodeTasks) timing[NodeTaskName(t)] = TaskStatsToJson(port.Stats(t));
  j["timing"] = timing;
  if (s.has_link) j["board"] = LinkJson(s.link);
  if (s.has_poses) j["pose_source"] = PoseSourceHealthJson(s.poses);
  j["command_latency_us"] = HistogramBriefJson(port.CommandLatency());
  j["connections"] = {{"open", c.open.load(std::memory_order_relaxed)},
                      {"accepted", c.connections.load(std::memory_order_relaxed)},
                      {"refused", c.refused.load(std::memory_order_relaxed)},
                      {"websocket", c.ws_open.load(std::memory_order_relaxed)}};
  j["telemetry"] = {{"frames_sent", c.frames_sent.load(std::memory_order_relaxed)},
                    {"frames_dropped", c.frames_dropped.load(std::memory_order_relaxed)}};
  std::string body = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  body.pop_back();  // the closing brace: EncodeObject adds the id and closes
  body.erase(0, 1);
  return body;
}

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

namespace {
double Seconds(SteadyClock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

// ---------------------------------------------------------------- server ----

CommandServer::Impl::Impl(const ServerOptions& o, const Params& p, NodePort* np)
    : options(o), params(p), port(np), acceptor(io), http_acceptor(io), telemetry_timer(io) {
  if (!options.log) {
    options.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  }
}

namespace {
constexpr std::size_t kMaxAuthAddresses = 1024;  // addresses whose failures are remembered
constexpr auto kAuthWindow = std::chrono::minutes(1);
}  // namespace

// Auth failures: at most auth_failures_per_minute from one address, then new
// connections from it are refused for the rest of the minute.
bool CommandServer::Impl::AuthLockedOut(const std::string& address, SteadyClock::time_point now) {
  const auto it = auth_failures_by_address.find(address);
  if (it == auth_failures_by_address.end()) return false;
  std::deque<SteadyClock::time_point>& times = it->second;
  while (!times.empty() && now - times.front() > kAuthWindow) times.pop_front();
  if (times.empty()) {
    auth_failures_by_address.erase(it);
    return false;
  }
  return static_cast<int>(times.size()) >= options.auth_failures_per_minute;
}

void CommandServer::Impl::OnAuthFailure(const ClientState& client) {
  const auto now = SteadyClock::now();
  auto& by_address = auth_failures_by_address;
  if (by_address.size() >= kMaxAuthAddresses && !by_address.contains(client.address)) {
    // Bounded memory under failures from many addresses: forget the expired, then the stalest.
    std::erase_if(by_address, [&](const auto& e) { return now - e.second.back() > kAuthWindow; });
    if (by_address.size() >= kMaxAuthAddresses) {
      by_address.erase(std::min_element(by_address.begin(), by_address.end(), [](const auto& a, const auto& b) {
        return a.second.back() < b.second.back();
      }));
    }
  }
  by_address[client.address].push_back(now);
  counters.auth_failures.fetch_add(1, std::memory_order_relaxed);
  ++auth_failures_unlogged;
  if (now - last_auth_log >= std::chrono::seconds(1)) {  // at most one line a second
    const bool locked = AuthLockedOut(client.address, now);
    const auto it = by_address.find(client.address);
    Log(fmt::format("authentication failed from {} ({} since the last report; {} from {} in the "
                    "last minute{})",
                    client.peer, auth_failures_unlogged, it == by_address.end() ? 0 : it->second.size(),
                    client.address,
                    locked ? ": refusing its new connections for the rest of it" : ""));
    auth_failures_unlogged = 0;
    last_auth_log = now;
  }
}

std::string CommandServer::Impl::LockOutMessage() const {
  return fmt::format("too many failed authentications from this address ({} in a minute): try "
                     "again later",
                     options.auth_failures_per_minute);
}

bool CommandServer::Impl::Refusing(std::size_t open_now) const {
  return static_cast<int>(open_now) > options.limits.max_connections;
}

std::string CommandServer::Impl::TooManyMessage() const {
  return fmt::format("too many connections: at most {} (server.max_connections)",
                     options.limits.max_connections);
}

bool CommandServer::Impl::TakeRateToken(ClientState& client) {
  const auto now = SteadyClock::now();
  const ServerParams& lim = options.limits;
  client.tokens =
      std::min(lim.rate_burst, client.tokens + Seconds(now - client.last_refill) * lim.rate_limit_hz);
  client.last_refill = now;
  if (client.tokens < 1.0) return false;
  client.tokens -= 1.0;
  return true;
}

HandleResult CommandServer::Impl::Handle(ClientState& client, std::string_view line,
                                         std::int64_t arrival_ns) {
  ServerCounters& c = counters;
  c.requests.fetch_add(1, std::memory_order_relaxed);
  // The token first: a flood costs a bucket update a line, not a parse (so the reply has no id).
  if (!TakeRateToken(client)) {
    c.rate_limited.fetch_add(1, std::memory_order_relaxed);
    return {EncodeError(fmt::format("rate limit: at most {:g} requests a second (bursts of {:g}) "
                                    "on a connection (server.rate_limit, server.rate_burst)",
                                    options.limits.rate_limit_hz, options.limits.rate_burst),
                        "")};
  }
  ParseResult p =
      ParseRequest(line, params, options.source == "replay" ? Receiver::kReplay : Receiver::kLive);
  if (!client.authed) {
    if (!p.ok || p.request.kind != RequestKind::kAuth) {
      c.rejected.fetch_add(1, std::memory_order_relaxed);
      OnAuthFailure(client);
      return {EncodeError("authentication required: the first line must be {\"cmd\": \"auth\", "
                          "\"token\": \"...\"}",
                          ""),
              true};
    }
    if (!TokenEquals(p.request.token, options.token)) {
      c.rejected.fetch_add(1, std::memory_order_relaxed);
      OnAuthFailure(client);
      return {EncodeError("authentication failed: wrong token", p.id_json), true};
    }
    client.authed = true;
    return {EncodeOk(p.id_json)};
  }
  if (!p.ok) {
    c.rejected.fetch_add(1, std::memory_order_relaxed);
    return {EncodeError(p.error, p.id_json)};
  }
  if (p.request.kind == RequestKind::kAuth) return {EncodeOk(p.id_json)};  // no token needed, or done
  if (port == nullptr) {
    return {EncodeError("the controller is not running (starting or stopping)", p.id_json)};
  }
  if (p.request.kind == RequestKind::kStatus) return {EncodeObject(StatusBody(), p.id_json)};
  const bool replay = options.source == "replay";
  if (p.request.kind == RequestKind::kReplaySeek || p.request.kind == RequestKind::kReplaySpeed) {
    const bool seek = p.request.kind == RequestKind::kReplaySeek;
    if (!replay || !(seek ? port->ReplaySeek(p.request.value) : port->ReplaySpeed(p.request.value))) {
      return {EncodeError(std::string(seek ? "replay_seek" : "replay_speed") +
                              ": only a replay (diffctl replay LOG.csv) plays back",
                          p.id_json)};
    }
    return {EncodeOk(p.id_json)};
  }
  if (replay) {
    return {EncodeError("this is a replay of " + options.replay_file +
                            ": it takes replay_seek, replay_speed and status, not motion commands",
                        p.id_json)};
  }
  if (p.request.command.type == CommandType::kHalt) {
    port->Halt(arrival_ns);
    return {EncodeOk(p.id_json)};
  }
  // A follow_path is fitted and profiled, a set_trajectory checked and copied, in
  // Submit, here on the server's thread (core/prepared.h).
  SubmitNote note;
  if (!port->Submit(p.request.command, p.request.points, arrival_ns, &note)) {
    if (note.error.empty() || note.error.view().starts_with("busy")) {
      c.mailbox_full.fetch_add(1, std::memory_order_relaxed);
    } else {
      c.rejected.fetch_add(1, std::memory_order_relaxed);
    }
    return {EncodeError(note.error.empty()
                            ? std::string_view("busy: the control task's command mailbox is full; "
                                               "send it again")
                            : note.error.view(),
                        p.id_json)};
  }
  // Kept for the page's scene (the targets and the path of what is running).
  submitted.push_back({next_seq++, p.request.command, std::move(p.request.points)});
  if (submitted.size() > 64) submitted.pop_front();
  if (!note.warning.empty()) {
    // Queued, but the sender should know (a path whose curvature caps its speed).
    return {EncodeObject("\"ok\":true,\"warning\":" + nlohmann::json(note.warning.str()).dump(),
                         p.id_json)};
  }
  return {EncodeOk(p.id_json)};
}

// ----------------------------------------------------------- TCP sessions ----

class TcpSession : public std::enable_shared_from_this<TcpSession> {
 public:
  using Impl = CommandServer::Impl;
  TcpSession(Impl* server, tcp::socket socket)
      : server_(server),
        socket_(std::move(socket)),
        timer_(server->io),
        client_(server->options),
        framer_(static_cast<std::size_t>(server->params.server.max_line_bytes)) {
    boost::system::error_code ec;
    const auto ep = socket_.remote_endpoint(ec);
    client_.address = ec ? "?" : ep.address().to_string();
    client_.peer = ec ? "?" : fmt::format("{}:{}", client_.address, ep.port());
    last_byte_ = SteadyClock::now();
  }

  const std::string& address() const { return client_.address; }

  void Start() {
    Read();
    ArmTimer();
  }

  /// Says why and closes once the reply is written.
  void Refuse(const std::string& why) {
    Send(EncodeError(why, ""));
    closing_ = true;
  }

  void Close() {
    if (closed_) return;
    closed_ = true;
    boost::system::error_code ec;
    timer_.cancel();
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    server_->counters.open.fetch_sub(1, std::memory_order_relaxed);
    server_->tcp_sessions.erase(shared_from_this());
  }

 private:
  void Read() {
    if (closing_ || closed_) return;
    auto self = shared_from_this();
    socket_.async_read_some(asio::buffer(buffer_), [this, self](boost::system::error_code ec, std::size_t n) {
      if (ec || closed_) {
        Close();  // the client went away (mid-line or not): nothing is queued from a partial line
        return;
      }
      const std::int64_t arrival = MonotonicNs();
      last_byte_ = SteadyClock::now();
      const bool was_partial = framer_.partial();
      framer_.Feed(std::string_view(buffer_.data(), n), [&](const LineFramer::Event& e) {
        if (closing_) return;
        if (e.kind == LineFramer::Event::kTooLong) {
          server_->counters.requests.fetch_add(1, std::memory_order_relaxed);
          server_->counters.too_long.fetch_add(1, std::memory_order_relaxed);
          server_->counters.rejected.fetch_add(1, std::memory_order_relaxed);
          Send(EncodeError(TooLongLineError(framer_.max_line()), ""));
          line_start_ = last_byte_;  // the rest of it is still a line in progress
          return;
        }
        HandleResult r = server_->Handle(client_, e.line, arrival);
        Send(std::move(r.reply));
        if (r.close) closing_ = true;
      });
      if (framer_.partial() && !was_partial) line_start_ = last_byte_;
      if (!closing_) Read();
    });
  }

  void Send(std::string reply) {
    if (closed_) return;
    pending_bytes_ += reply.size();
    out_.push_back(std::move(reply));
    if (pending_bytes_ > server_->options.max_pending_reply_bytes) {
      // The client does not read its replies: it is not waited for.
      Close();
      return;
    }
    if (out_.size() == 1) Write();
  }

  void Write() {
    auto self = shared_from_this();
    asio::async_write(socket_, asio::buffer(out_.front()),
                      [this, self](boost::system::error_code ec, std::size_t) {
                        if (ec || closed_) {
                          Close();
                          return;
                        }
                        pending_bytes_ -= out_.front().size();
                        out_.pop_front();
                        if (!out_.empty()) {
                          Write();
                        } else if (closing_) {
                          Close();
                        }
                      });
  }

  // Checks the idle and line timeouts ten times a second.
  void ArmTimer() {
    auto self = shared_from_this();
    timer_.expires_after(std::chrono::milliseconds(100));
    timer_.async_wait([this, self](boost::system::error_code ec) {
      if (ec || closed_) return;
      const auto now = SteadyClock::now();
      const ServerParams& lim = server_->options.limits;
      if (!closing_ && framer_.partial() && Seconds(now - line_start_) > lim.line_timeout_s) {
        server_->counters.timeouts.fetch_add(1, std::memory_order_relaxed);
        Refuse(fmt::format("line not ended within {:g} s of its first byte (server.line_timeout): "
                           "closing",
                           lim.line_timeout_s));
      } else if (!closing_ && Seconds(now - last_byte_) > lim.idle_timeout_s) {
        server_->counters.timeouts.fetch_add(1, std::memory_order_relaxed);
        Refuse(fmt::format("idle for {:g} s (server.idle_timeout): closing", lim.idle_timeout_s));
      }
      if (closing_ && out_.empty()) {
        Close();
        return;
      }
      ArmTimer();
    });
  }

  Impl* server_;
  tcp::socket socket_;
  asio::steady_timer timer_;
  ClientState client_;
  std::array<char, 4096> buffer_{};
  LineFramer framer_;
  std::deque<std::string> out_;
  std::size_t pending_bytes_ = 0;
  bool closing_ = false, closed_ = false;
  SteadyClock::time_point last_byte_, line_start_;
};

void CommandServer::Impl::CloseAll() {
  const auto open = tcp_sessions;  // Close erases
  for (const auto& c : open) c->Close();
  CloseWebSessions();
}

void CommandServer::Impl::AcceptTcp() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (!ec) {
      counters.connections.fetch_add(1, std::memory_order_relaxed);
      counters.open.fetch_add(1, std::memory_order_relaxed);
      auto c = std::make_shared<TcpSession>(this, std::move(socket));
      tcp_sessions.insert(c);
      if (Refusing(OpenSessions())) {
        counters.refused.fetch_add(1, std::memory_order_relaxed);
        c->Refuse(TooManyMessage());
      } else if (!options.token.empty() && AuthLockedOut(c->address(), SteadyClock::now())) {
        counters.refused.fetch_add(1, std::memory_order_relaxed);
        c->Refuse(LockOutMessage());
      }
      c->Start();
    }
    AcceptTcp();
  });
}

// ---------------------------------------------------------------- server ----

namespace {

// The address to bind for `a`, resolved once: a name that resolves to loopback
// when checked and elsewhere when bound would otherwise slip past the check.
// Throws naming the address (unknown, or off loopback without a token).
asio::ip::address ResolveChecked(const ServerOptions& o, const ListenAddress& a, const char* flag) {
  const std::string where = fmt::format("{}:{}", a.host, a.port);
  const std::vector<std::string> names = o.resolve ? o.resolve(a.host) : SystemResolve(a.host);
  std::vector<asio::ip::address> addresses;
  for (const std::string& n : names) {
    boost::system::error_code ec;
    const asio::ip::address address = asio::ip::make_address(n, ec);
    if (!ec) addresses.push_back(address);
  }
  if (addresses.empty()) throw std::runtime_error("cannot listen on " + where + ": unknown host");
  if (o.token.empty()) {
    for (const asio::ip::address& address : addresses) {
      if (!address.is_loopback()) throw std::runtime_error(NotLoopbackMessage(a.host) + flag);
    }
  }
  return addresses.front();
}

// Binds `acceptor` to address:port; throws naming the address.
void Listen(tcp::acceptor& acceptor, const ListenAddress& a, const asio::ip::address& address) {
  const std::string where = fmt::format("{}:{}", a.host, a.port);
  boost::system::error_code ec;
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(a.port));
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
}

}  // namespace

CommandServer::CommandServer(const ServerOptions& options, const Params& params, NodePort* port)
    : impl_(std::make_unique<Impl>(options, params, port)) {}

CommandServer::~CommandServer() { Stop(); }

void CommandServer::Start() {
  Impl& s = *impl_;
  if (s.running) return;
  // Both addresses are checked before either is bound.
  asio::ip::address tcp_address, http_address;
  if (s.options.tcp) tcp_address = ResolveChecked(s.options, s.options.listen, "");
  if (s.options.http) http_address = ResolveChecked(s.options, s.options.http_listen, " (--http)");
  if (s.options.tcp) {
    Listen(s.acceptor, s.options.listen, tcp_address);
    s.bound_port = s.acceptor.local_endpoint().port();
    s.AcceptTcp();
  }
  if (s.options.http) {
    Listen(s.http_acceptor, s.options.http_listen, http_address);
    s.bound_http_port = s.http_acceptor.local_endpoint().port();
    s.AcceptHttp();
    s.StartTelemetry();
  }
  s.running = true;
  s.thread = std::thread([&s] {
    pthread_setname_np(pthread_self(), "diffctl-server");  // for top -H and the benchmarks
    s.io.run();
  });
}

void CommandServer::Stop() {
  Impl& s = *impl_;
  if (!s.running) return;
  asio::post(s.io, [&s] {
    boost::system::error_code ec;
    s.acceptor.close(ec);
    s.http_acceptor.close(ec);
    s.telemetry_timer.cancel();
    s.CloseAll();
    s.io.stop();
  });
  s.thread.join();
  s.running = false;
}

void CommandServer::SetPort(NodePort* port) {
  Impl& s = *impl_;
  auto set = [&s, port] {
    s.port = port;
    s.submitted.clear();  // a new node counts its commands from 0
    s.next_seq = 0;
    s.scene_command_id = s.scene_points_version = ~0ull;
    s.ClearHistory();  // another run
  };
  if (!s.running) {
    set();
    return;
  }
  std::promise<void> done;
  asio::post(s.io, [&] {
    set();
    done.set_value();
  });
  done.get_future().wait();
}

int CommandServer::port() const { return impl_->bound_port; }
int CommandServer::http_port() const { return impl_->bound_http_port; }

const ServerCounters& CommandServer::counters() const { return impl_->counters; }

}  // namespace diffctl
