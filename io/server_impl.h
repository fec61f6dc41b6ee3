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
#include <unordered_map>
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
  std::string peer;     // "address:port", for the log
  std::string address;  // the peer's address alone: the auth lock-out is per address
};

/// A trail of the page kept on the server for late viewers: at most
/// `capacity` points, a point per 2 mm moved (as the page keeps its trails),
/// the oldest overwritten. Allocates once, at construction.
class TrailRing {
 public:
  static constexpr double kMinStep = 0.002;  // [m] as the page's TRAIL_MIN_STEP
  explicit TrailRing(std::size_t capacity) : xy_(2 * capacity) {}
  void Push(double x, double y);
  void Clear() { head_ = size_ = 0; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return xy_.size() / 2; }
  /// Calls fn(x, y) oldest first.
  template <class Fn>
  void ForEach(Fn&& fn) const {
    const std::size_t cap = capacity();
    for (std::size_t i = 0; i < size_; ++i) {
      const std::size_t k = (head_ + cap - size_ + i) % cap;
      fn(xy_[2 * k], xy_[2 * k + 1]);
    }
  }

 private:
  std::vector<double> xy_;
  std::size_t head_ = 0, size_ = 0;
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
class HttpSession;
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
  // Auth failures are counted per peer address: one client's failures do not
  // lock out another address.
  bool AuthLockedOut(const std::string& address, SteadyClock::time_point now);
  void OnAuthFailure(const ClientState& client);
  std::string LockOutMessage() const;
  // Every session counts against server.max_connections: TCP, HTTP and WebSocket.
  std::size_t OpenSessions() const {
    return tcp_sessions.size() + http_sessions.size() + web_sessions.size();
  }
  bool Refusing(std::size_t open_now) const;  // over max_connections
  std::string TooManyMessage() const;
  void CloseAll();                            // every session
  void CloseWebSessions();                    // (web_server.cc)

  // Telemetry (web_server.cc): frames at options.telemetry_rate_hz.
  void StartTelemetry();
  void TelemetryTick();
  std::string HelloMessage() const;
  std::string SceneMessage(const LiveStatus& s) const;
  // History for late viewers (web_server.cc): the trails so far, sent once on connect.
  void RecordHistory(const LiveStatus& s);
  void ClearHistory();
  std::string HistoryMessage() const;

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
  std::unordered_set<std::shared_ptr<HttpSession>> http_sessions;  // until upgraded to a WebSession
  std::unordered_set<std::shared_ptr<WebSession>> web_sessions;
  // Auth failures of the last minute, by peer address (at most kMaxAuthAddresses kept).
  std::unordered_map<std::string, std::deque<SteadyClock::time_point>> auth_failures_by_address;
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
  // The history of this run, recorded at the frame rate whether or not a page watches.
  static constexpr std::size_t kHistoryPoints = 10000;  // per trail, as the page's trails
  TrailRing history_estimate{kHistoryPoints}, history_truth{kHistoryPoints}, history_ref{kHistoryPoints};
  bool history_any = false;                           // a snapshot recorded since the last clear
  double history_t_first = 0.0, history_t_last = 0.0;  // [s] of the first and the last
};

}  // namespace diffctl
