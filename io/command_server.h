// The command server (docs/protocol.md): newline-delimited
// JSON over TCP on --listen (default 127.0.0.1:7070), and, on --http
// (default 127.0.0.1:8080), the web page's static files and a WebSocket
// `/ws` that streams telemetry frames (docs/telemetry.md) and takes the same
// requests with the same codec, limits and token. Many clients, one reply a
// request. It runs on its own thread (the command task) with Boost.Asio and
// Beast, and
// hands validated commands to the control task through the node's lock-free
// port (runtime/node_port.h): the control task never waits for the network.
//
// Limits per connection (config section `server`): server.max_line_bytes (a
// longer one is answered with an error and discarded as it arrives, never
// buffered whole), a token-bucket rate limit, an idle timeout and a
// line timeout (a line started and not ended: a client sending one byte a
// second is cut off), and a cap on replies the client does not read. The
// rate limit takes its token before a line is parsed. At most
// server.max_connections at once, TCP, HTTP and WebSocket together.
//
// Security: listening on an address that is not loopback needs a token (the
// host is resolved once: the address checked is the address bound); with a
// token every connection's first line must be {"cmd": "auth", "token": ...}
// (compared in constant time); failures are logged, at most one line a
// second, and after 10 in a minute from one address, new connections from
// that address (TCP or WebSocket) are refused until the minute is over.
// Without a token the page and /ws answer only to a loopback Host with the
// bound port (a rebound DNS name is refused: docs/telemetry.md).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/params.h"
#include "runtime/node_port.h"

namespace diffctl {

struct ListenAddress {
  std::string host = "127.0.0.1";
  int port = 7070;  // 0: an ephemeral port (tests)
};

/// "HOST:PORT", "[V6]:PORT" or ":PORT"/"PORT" (host 127.0.0.1). Throws
/// std::invalid_argument naming what is wrong.
ListenAddress ParseListenAddress(const std::string& text);

/// Whether `host` (a literal address or "localhost") is a loopback address;
/// other names are resolved, and all their addresses must be loopback.
bool IsLoopbackHost(const std::string& host);

/// An empty string when the server may listen on `host` with `token`; else
/// why not (off loopback without a token).
std::string CheckListenSecurity(const std::string& host, const std::string& token);

struct ServerOptions {
  ListenAddress listen;
  bool tcp = true;             // serve the TCP protocol on `listen`
  bool http = false;           // serve the page and /ws on `http_listen`
  ListenAddress http_listen{"127.0.0.1", 8080};
  std::string web_root;        // the page's files (web/dist); missing: a page that says how to build it
  double telemetry_rate_hz = 30.0;
  std::string source = "run";  // hello.source: run or replay
  bool simulated = true;       // hello.simulated: the frames carry a true pose
  // A replay's hello.replay: {t_start, t_end, file}.
  double replay_t_start = 0.0, replay_t_end = 0.0;
  std::string replay_file;
  double replay_speed = 1.0;  // at the start
  std::string token;  // empty: no authentication (loopback only)
  ServerParams limits;
  int auth_failures_per_minute = 10;
  std::size_t max_pending_reply_bytes = 1 << 20;  // unread replies; beyond, the connection is closed
  /// Log lines (auth failures, refused connections); default: stderr.
  std::function<void(const std::string&)> log;
  /// Resolves a listen host to its addresses (literals: "127.0.0.1", "::1");
  /// empty when unknown. Default: the system's resolver. Start() calls it
  /// once per listen address, checks what it returned and binds the first.
  std::function<std::vector<std::string>(const std::string& host)> resolve;
};

/// Counters, live (relaxed atomics).
struct ServerCounters {
  std::atomic<std::int64_t> connections{0};          // accepted in all
  std::atomic<std::int64_t> open{0};                 // open now
  std::atomic<std::int64_t> refused{0};              // over max_connections or auth lock-out
  std::atomic<std::int64_t> requests{0};             // lines received (including rejected)
  std::atomic<std::int64_t> rejected{0};             // error replies to malformed or invalid requests
  std::atomic<std::int64_t> rate_limited{0};         // error replies for the rate limit
  std::atomic<std::int64_t> mailbox_full{0};         // commands refused: the port was full
  std::atomic<std::int64_t> too_long{0};             // lines over the limit
  std::atomic<std::int64_t> auth_failures{0};
  std::atomic<std::int64_t> timeouts{0};             // connections closed by the idle or line timeout
  std::atomic<std::int64_t> http_requests{0};
  std::atomic<std::int64_t> ws_open{0};              // WebSocket clients now
  std::atomic<std::int64_t> frames_sent{0};
  std::atomic<std::int64_t> frames_dropped{0};       // a client had not taken its previous frame
};

class CommandServer {
 public:
  /// `params` gives the limits the codec checks commands against. `port`
  /// (may be null: see SetPort) must stay valid until replaced or Stop().
  CommandServer(const ServerOptions& options, const Params& params, NodePort* port = nullptr);
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  /// Checks the address's security, binds and listens (throws
  /// std::runtime_error naming the address and the reason), then serves on
  /// a thread of its own.
  void Start();
  /// Closes every connection and joins the thread. Idempotent.
  void Stop();
  /// The node to drive (null: requests get "the controller is not
  /// running"). Returns once the server's thread uses the new one.
  void SetPort(NodePort* port);
  /// The bound ports (after Start); 0 when not served.
  int port() const;
  int http_port() const;
  const ServerCounters& counters() const;

 public:
  struct Impl;  // io/server_impl.h (the sessions use it)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace diffctl
