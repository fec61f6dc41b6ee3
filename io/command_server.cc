#include "io/command_server.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <future>
#include <stdexcept>
#include <thread>
#include <unordered_set>
#include <utility>  // before Asio: its awaitable.hpp uses std::exchange without including it

#include <boost/asio.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/protocol.h"
#include "io/timing_json.h"

namespace diffctl {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using SteadyClock = std::chrono::steady_clock;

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

bool IsLoopbackHost(const std::string& host) {
  if (host == "localhost") return true;
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(host, ec);
  if (!ec) return address.is_loopback();
  asio::io_context io;
  tcp::resolver resolver(io);
  const auto results = resolver.resolve(host, "", ec);
  if (ec || results.empty()) return false;
  for (const auto& r : results) {
    if (!r.endpoint().address().is_loopback()) return false;
  }
  return true;
}

std::string CheckListenSecurity(const std::string& host, const std::string& token) {
  if (!token.empty() || IsLoopbackHost(host)) return "";
  return "listening on " + host +
         " (not a loopback address) needs --token or --token-file: anyone who reaches it could "
         "drive the robot";
}

// --------------------------------------------------------------- status ----

namespace {

nlohmann::ordered_json PoseJson(const Pose2& p) { return {p.x, p.y, p.h}; }

std::string StatusBody(NodePort& port, const ServerCounters& c) {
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
  j["command_latency_us"] = HistogramBriefJson(port.CommandLatency());
  j["connections"] = {{"open", c.open.load(std::memory_order_relaxed)},
                      {"accepted", c.connections.load(std::memory_order_relaxed)},
                      {"refused", c.refused.load(std::memory_order_relaxed)}};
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

double Seconds(SteadyClock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

// ---------------------------------------------------------------- server ----

struct CommandServer::Impl {
  class Connection;

  Impl(const ServerOptions& o, const Params& p, NodePort* np)
      : options(o), params(p), port(np), acceptor(io) {
    if (!options.log) options.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  }

  void Accept();
  void Log(const std::string& line) { options.log("diffctl server: " + line); }
  // Auth failures: at most auth_failures_per_minute, then new connections are refused.
  bool AuthLockedOut(SteadyClock::time_point now) {
    while (!auth_failure_times.empty() && now - auth_failure_times.front() > std::chrono::minutes(1)) {
      auth_failure_times.pop_front();
    }
    return static_cast<int>(auth_failure_times.size()) >= options.auth_failures_per_minute;
  }
  void OnAuthFailure(const std::string& peer) {
    const auto now = SteadyClock::now();
    auth_failure_times.push_back(now);
    counters.auth_failures.fetch_add(1, std::memory_order_relaxed);
    ++auth_failures_unlogged;
    if (now - last_auth_log >= std::chrono::seconds(1)) {  // at most one line a second
      Log(fmt::format("authentication failed from {} ({} since the last report; {} in the last "
                      "minute{})",
                      peer, auth_failures_unlogged, auth_failure_times.size(),
                      AuthLockedOut(now) ? ": refusing new connections for the rest of it" : ""));
      auth_failures_unlogged = 0;
      last_auth_log = now;
    }
  }

  ServerOptions options;
  Params params;
  NodePort* port;
  asio::io_context io;
  tcp::acceptor acceptor;
  std::thread thread;
  ServerCounters counters;
  std::unordered_set<std::shared_ptr<Connection>> connections;
  std::deque<SteadyClock::time_point> auth_failure_times;
  SteadyClock::time_point last_auth_log{};
  std::int64_t auth_failures_unlogged = 0;
  int bound_port = 0;
  bool running = false;
};

class CommandServer::Impl::Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(Impl* server, tcp::socket socket)
      : server_(server),
        socket_(std::move(socket)),
        timer_(server->io),
        authed_(server->options.token.empty()),
        tokens_(server->options.limits.rate_burst) {
    boost::system::error_code ec;
    const auto ep = socket_.remote_endpoint(ec);
    peer_ = ec ? "?" : fmt::format("{}:{}", ep.address().to_string(), ep.port());
    last_byte_ = last_refill_ = SteadyClock::now();
  }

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
    server_->connections.erase(shared_from_this());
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
        Handle(e.line, arrival);
      });
      if (framer_.partial() && !was_partial) line_start_ = last_byte_;
      if (!closing_) Read();
    });
  }

  bool TakeRateToken() {
    const auto now = SteadyClock::now();
    const ServerParams& lim = server_->options.limits;
    tokens_ = std::min(lim.rate_burst, tokens_ + Seconds(now - last_refill_) * lim.rate_limit_hz);
    last_refill_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

  void Handle(std::string_view line, std::int64_t arrival_ns) {
    ServerCounters& c = server_->counters;
    c.requests.fetch_add(1, std::memory_order_relaxed);
    ParseResult p = ParseRequest(line, server_->params);
    if (!TakeRateToken()) {
      c.rate_limited.fetch_add(1, std::memory_order_relaxed);
      Send(EncodeError(fmt::format("rate limit: at most {:g} requests a second (bursts of {:g}) "
                                   "on a connection (server.rate_limit, server.rate_burst)",
                                   server_->options.limits.rate_limit_hz,
                                   server_->options.limits.rate_burst),
                       p.id_json));
      return;
    }
    if (!authed_) {
      if (!p.ok || p.request.kind != RequestKind::kAuth) {
        c.rejected.fetch_add(1, std::memory_order_relaxed);
        server_->OnAuthFailure(peer_);
        Refuse("authentication required: the first line must be {\"cmd\": \"auth\", \"token\": "
               "\"...\"}");
        return;
      }
      if (!TokenEquals(p.request.token, server_->options.token)) {
        c.rejected.fetch_add(1, std::memory_order_relaxed);
        server_->OnAuthFailure(peer_);
        Send(EncodeError("authentication failed: wrong token", p.id_json));
        closing_ = true;
        return;
      }
      authed_ = true;
      Send(EncodeOk(p.id_json));
      return;
    }
    if (!p.ok) {
      c.rejected.fetch_add(1, std::memory_order_relaxed);
      Send(EncodeError(p.error, p.id_json));
      return;
    }
    if (server_->port == nullptr) {
      Send(EncodeError("the controller is not running (starting or stopping)", p.id_json));
      return;
    }
    switch (p.request.kind) {
      case RequestKind::kAuth:
        Send(EncodeOk(p.id_json));  // already authenticated, or no token needed
        return;
      case RequestKind::kStatus:
        Send(EncodeObject(StatusBody(*server_->port, c), p.id_json));
        return;
      case RequestKind::kMotion:
        break;
    }
    if (p.request.command.type == CommandType::kHalt) {
      server_->port->Halt(arrival_ns);
      Send(EncodeOk(p.id_json));
      return;
    }
    if (!server_->port->Submit(p.request.command, p.request.points, arrival_ns)) {
      c.mailbox_full.fetch_add(1, std::memory_order_relaxed);
      Send(EncodeError("busy: the control task's command mailbox is full; send it again",
                       p.id_json));
      return;
    }
    Send(EncodeOk(p.id_json));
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
  std::string peer_;
  std::array<char, 4096> buffer_{};
  LineFramer framer_;
  std::deque<std::string> out_;
  std::size_t pending_bytes_ = 0;
  bool authed_;
  bool closing_ = false, closed_ = false;
  double tokens_;
  SteadyClock::time_point last_refill_, last_byte_, line_start_;
};

void CommandServer::Impl::Accept() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (!ec) {
      counters.connections.fetch_add(1, std::memory_order_relaxed);
      counters.open.fetch_add(1, std::memory_order_relaxed);
      auto c = std::make_shared<Connection>(this, std::move(socket));
      connections.insert(c);
      if (static_cast<int>(connections.size()) > options.limits.max_connections) {
        counters.refused.fetch_add(1, std::memory_order_relaxed);
        c->Refuse(fmt::format("too many connections: at most {} (server.max_connections)",
                              options.limits.max_connections));
      } else if (!options.token.empty() && AuthLockedOut(SteadyClock::now())) {
        counters.refused.fetch_add(1, std::memory_order_relaxed);
        c->Refuse(fmt::format("too many failed authentications ({} in a minute): try again later",
                              options.auth_failures_per_minute));
      }
      c->Start();
    }
    Accept();
  });
}

CommandServer::CommandServer(const ServerOptions& options, const Params& params, NodePort* port)
    : impl_(std::make_unique<Impl>(options, params, port)) {}

CommandServer::~CommandServer() { Stop(); }

void CommandServer::Start() {
  Impl& s = *impl_;
  if (s.running) return;
  const std::string where = fmt::format("{}:{}", s.options.listen.host, s.options.listen.port);
  if (const std::string why = CheckListenSecurity(s.options.listen.host, s.options.token); !why.empty()) {
    throw std::runtime_error(why);
  }
  boost::system::error_code ec;
  asio::ip::address address = asio::ip::make_address(s.options.listen.host, ec);
  if (ec) {
    tcp::resolver resolver(s.io);
    const auto results = resolver.resolve(s.options.listen.host, "", ec);
    if (ec || results.empty()) {
      throw std::runtime_error("cannot listen on " + where + ": unknown host");
    }
    address = results.begin()->endpoint().address();
  }
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(s.options.listen.port));
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  s.bound_port = s.acceptor.local_endpoint().port();
  s.Accept();
  s.running = true;
  s.thread = std::thread([&s] { s.io.run(); });
}

void CommandServer::Stop() {
  Impl& s = *impl_;
  if (!s.running) return;
  asio::post(s.io, [&s] {
    boost::system::error_code ec;
    s.acceptor.close(ec);
    const auto open = s.connections;  // Close erases
    for (const auto& c : open) c->Close();
    s.io.stop();
  });
  s.thread.join();
  s.running = false;
}

void CommandServer::SetPort(NodePort* port) {
  Impl& s = *impl_;
  if (!s.running) {
    s.port = port;
    return;
  }
  std::promise<void> done;
  asio::post(s.io, [&] {
    s.port = port;
    done.set_value();
  });
  done.get_future().wait();
}

int CommandServer::port() const { return impl_->bound_port; }

const ServerCounters& CommandServer::counters() const { return impl_->counters; }

}  // namespace diffctl
