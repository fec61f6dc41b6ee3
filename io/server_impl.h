// Internal to io/: the server's shared state and request handling, used by
// the TCP sessions (command_server.cc) and the HTTP + WebSocket sessions
// (web_server.cc). Everything here runs on the server's one thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_set>
#include <utility>  // before Asio: its awaitable.hpp uses std::exchange without including it
#include <vector>

#include <boost/asio.hpp>

#include "io/command_server.h"
#include "io/protocol.h"

namespace diffctl {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using SteadyClock = std::chrono::steady_clock;

std::int64_t MonotonicNs();

/// What a client connection carries between its requests.
struct ClientState {
  explicit ClientState(const ServerOptions& o)
      : authed(o.token.empty()), tokens(o.limits.rate_burst), last_refill(SteadyClock::now()) {}
  bool authed;
  double tokens;  // the rate limit's bucket
  SteadyClock::time_point last_refill;
  std::string peer;
};

/// The outcome of one request line.
struct HandleResult {
  std::string reply;   // one line, '\n'-terminated
  bool close = false;  // close the connection once the reply is written
};

/// A command the server queued, kept for the page's scene.
struct SubmittedCommand {
  std::int64_t seq = 0;
  Command command;               // points: empty; see points
  std::vector<Waypoint> points;
};

class TcpSession;
class WebSession;

struct CommandServer::Impl {
  Impl(const ServerOptions& o, const Params& p, NodePort* np);

  // Shared request handling: rate limit, authentication, parsing,
  // dispatch to the node; one reply a request.
  HandleResult Handle(ClientState& client, std::string_view line, std::int64_t arrival_ns);
  std::string StatusBody();
  bool TakeRateToken(ClientState& client);

  void AcceptTcp();
  void AcceptHttp();
  void Log(const std::string& line) { options.log("diffctl server: " + line); }
  bool AuthLockedOut(SteadyClock::time_point now);
  void OnAuthFailure(const std::string& peer);
  bool Refusing(std::size_t open_now);  // over max_connections
  void CloseAll();                      // every session
  void CloseWebSessions();              // (web_server.cc)

  // Telemetry (web_server.cc): frames at options.telemetry_rate_hz.
  void StartTelemetry();
  void TelemetryTick();
  std::string HelloMessage() const;
  std::string SceneMessage(const LiveStatus& s) const;

  ServerOptions options;
  Params params;
  NodePort* port;
  asio::io_context io;
  tcp::acceptor acceptor;       // TCP commands
  tcp::acceptor http_acceptor;  // the page and /ws
  asio::steady_timer telemetry_timer;
  std::thread thread;
  ServerCounters counters;
  std::unordered_set<std::shared_ptr<TcpSession>> tcp_sessions;
  std::unordered_set<std::shared_ptr<WebSession>> web_sessions;
  std::deque<SteadyClock::time_point> auth_failure_times;
  SteadyClock::time_point last_auth_log{};
  std::int64_t auth_failures_unlogged = 0;
  int bound_port = 0, bound_http_port = 0;
  bool running = false;
  // The scene: the commands the server queued (the newest 64), and what was sent.
  std::deque<SubmittedCommand> submitted;
  std::int64_t next_seq = 0;
  std::uint64_t scene_command_id = ~0ull, scene_points_version = ~0ull;
  std::string scene;  // the last scene message, for new clients
  SteadyClock::time_point last_scene_sent{};
  std::int64_t frames_built = 0;
  std::int64_t last_frame_cycles = -1;
  double last_frame_t = -1.0;
  SteadyClock::time_point last_frame_sent{};
};

}  // namespace diffctl
