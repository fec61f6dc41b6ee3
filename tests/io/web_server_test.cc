// The page's server on loopback (ephemeral port) against the real-time node:
// static files, the WebSocket's hello / history / scene / frames, commands
// with the protocol's codec and limits, a slow client that never reads
// (dropped frames, nobody waits), oversized, binary and malformed messages,
// the Host and Origin checks (DNS rebinding), the connection limit and the
// auth lock-out across HTTP, WebSocket and TCP. Reads have socket timeouts,
// so a broken server fails a test instead of hanging it; waits are on
// conditions with deadlines.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "config/scenario.h"
#include "io/protocol.h"
#include "io/command_client.h"
#include "io/command_server.h"
#include "runtime/realtime_node.h"
#include "tests/io/served_node.h"
#include "tests/io/web_client.h"

namespace diffctl {
namespace {

namespace http = boost::beast::http;
using ::testing::HasSubstr;
using test::HttpRequest;
using test::Ws;
using test::WsHandshakeStatus;
const std::string kRoot = DIFFCTL_SOURCE_DIR;

// The node with the page's server (and, when `tweak` turns it on, TCP
// commands) on 127.0.0.1:0.
class Page {
 public:
  explicit Page(double telemetry_rate = 30.0, const std::string& extra_yaml = "",
                const std::function<void(ServerOptions&)>& tweak = {}) {
    root_ = std::filesystem::temp_directory_path() / ("diffctl_web_" + std::to_string(::getpid()));
    std::filesystem::create_directories(root_);
    std::ofstream(root_ / "index.html") << "<!doctype html><title>diffctl test page</title>";
    std::ofstream(root_ / "app.js") << "console.log('x');";
    ServerOptions o;
    o.tcp = false;
    o.http = true;
    o.listen = {"127.0.0.1", 0};
    o.http_listen = {"127.0.0.1", 0};
    o.web_root = root_.string();
    o.telemetry_rate_hz = telemetry_rate;
    o.log = [](const std::string&) {};
    if (tweak) tweak(o);
    node_ = std::make_unique<test::ServedNode>(
        LoadScenarioText("config: profiles/rac.yaml\n" + extra_yaml, "web.yaml", kRoot), o);
  }
  ~Page() {
    node_.reset();
    std::filesystem::remove_all(root_);
  }
  const NodeSummary& Stop() { return node_->Stop(); }
  int port() const { return node_->server().http_port(); }
  int tcp_port() const { return node_->server().port(); }
  std::string host() const { return "127.0.0.1:" + std::to_string(port()); }
  const ServerCounters& counters() const { return node_->server().counters(); }

 private:
  std::filesystem::path root_;
  std::unique_ptr<test::ServedNode> node_;
};

// A GET as the page's own browser sends it (Host 127.0.0.1:PORT).
http::response<http::string_body> Get(int port, const std::string& target, http::verb verb = http::verb::get) {
  return HttpRequest(port, target, {{"Host", "127.0.0.1:" + std::to_string(port)}}, verb);
}

TEST(WebServerTest, ServesThePageAndRefusesBadPaths) {
  Page page;
  const auto index = Get(page.port(), "/");
  EXPECT_EQ(index.result(), http::status::ok);
  EXPECT_THAT(index.body(), HasSubstr("diffctl test page"));
  EXPECT_THAT(std::string(index[http::field::content_type]), HasSubstr("text/html"));
  const auto js = Get(page.port(), "/app.js?v=1");
  EXPECT_EQ(js.result(), http::status::ok);
  EXPECT_THAT(std::string(js[http::field::content_type]), HasSubstr("javascript"));
  EXPECT_EQ(Get(page.port(), "/missing.css").result(), http::status::not_found);
  EXPECT_EQ(Get(page.port(), "/../secret").result(), http::status::bad_request);
  EXPECT_EQ(Get(page.port(), "/a/..%2f/b").result(), http::status::bad_request);
  EXPECT_EQ(Get(page.port(), "/", http::verb::head).result(), http::status::ok);
  EXPECT_EQ(Get(page.port(), "/", http::verb::post).result(), http::status::method_not_allowed);
}

TEST(WebServerTest, HelloSceneAndFramesAtTheRate) {
  Page page;
  Ws ws(page.port());
  const nlohmann::json hello = ws.Read();
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["source"], "run");
  EXPECT_EQ(hello["field"]["x_max"], 2.5);
  EXPECT_EQ(hello["robot"]["track_width"], 0.07);
  EXPECT_EQ(hello["requires_token"], false);
  // 1 s of messages: a frame for each control cycle (52 ms: 19 a second,
  // under the 30 Hz telemetry rate), in order, none repeating a cycle.
  const auto t0 = std::chrono::steady_clock::now();
  int frames = 0;
  std::int64_t last_seq = 0;
  double last_t = -1.0;
  bool timing_seen = false;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1)) {
    const nlohmann::json m = ws.Read();
    if (m["type"] != "frame") continue;
    ++frames;
    EXPECT_GT(m["seq"].get<std::int64_t>(), last_seq);
    last_seq = m["seq"];
    EXPECT_GT(m["t"].get<double>(), last_t);
    last_t = m["t"];
    EXPECT_EQ(m["pose"].size(), 3u);
    EXPECT_EQ(m["cov"].size(), 6u);
    EXPECT_EQ(m["truth"].size(), 3u) << m.dump().substr(0, 400);
    EXPECT_EQ(m["vel"]["meas"].size(), 2u);
    EXPECT_EQ(m["theta"].size(), 4u);
    EXPECT_EQ(m["mode"], "idle");
    timing_seen |= m.contains("timing") && m["timing"].contains("control");
  }
  EXPECT_GE(frames, 14);
  EXPECT_LE(frames, 21);
  EXPECT_TRUE(timing_seen);
}

TEST(WebServerTest, CommandsOverTheWebSocketMoveTheRobot) {
  Page page;
  Ws ws(page.port());
  const nlohmann::json r = (ws.Send(R"({"cmd":"set_point","x":0.4,"y":0.0,"id":"p1"})"), ws.Reply());
  EXPECT_EQ(r["ok"], true);
  EXPECT_EQ(r["id"], "p1");
  // The scene names the target; frames show the robot going there.
  bool scene_has_target = false;
  double x = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(4) && x < 0.05) {
    const nlohmann::json m = ws.Read();
    if (m["type"] == "scene" && !m["targets"].empty()) {
      scene_has_target = m["targets"][0][0] == 0.4;
    }
    if (m["type"] == "frame") x = m["truth"][0];
  }
  EXPECT_TRUE(scene_has_target);
  EXPECT_GE(x, 0.05);
  ws.Send(R"({"cmd":"halt"})");
  EXPECT_EQ(ws.Reply()["ok"], true);
  std::string mode;
  for (int i = 0; i < 60 && mode != "halted"; ++i) {
    const nlohmann::json m = ws.Read();
    if (m["type"] == "frame") mode = m["mode"];
  }
  EXPECT_EQ(mode, "halted");
}

TEST(WebServerTest, BadMessagesGetErrorsAndTheConnectionStays) {
  Page page;
  Ws ws(page.port());
  ws.Send(std::string(kDefaultMaxLineBytes + 10, ' '));
  EXPECT_THAT(ws.Reply().value("error", ""),
              HasSubstr("message is 1048586 bytes; at most 1048576 allowed (server.max_line_bytes)"));
  ws.Send("{not json");
  EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("not valid JSON"));
  ws.Send(R"({"cmd":"status"})", /*binary=*/true);
  EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("binary messages are not requests"));
  ws.Send(R"({"cmd":"set_point","x":9,"y":0})");
  EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("outside the field"));
  ws.Send(R"({"cmd":"status","id":3})");
  const nlohmann::json st = ws.Reply();
  EXPECT_EQ(st["ok"], true);
  EXPECT_EQ(st["id"], 3);
  EXPECT_GE(page.counters().rejected.load(), 4);
}

TEST(WebServerTest, ASlowClientIsDroppedFramesAndDelaysNoOne) {
  // Fast frames (a 2 ms control period, 500 frames a second), so that the
  // slow client's buffers fill in time.
  Page page(/*telemetry_rate=*/1000.0, "controller: {period: 0.002}\nsupervisor: {period: 0.1}\n");
  // A client with a tiny receive window that opens the WebSocket and never reads.
  Ws slow(page.port(), {.receive_buffer = 2048});
  Ws fast(page.port());
  // The fast one still gets its frames for 3 s.
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t frames = 0, fast_dropped = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    const nlohmann::json m = fast.Read();
    if (m["type"] != "frame") continue;
    ++frames;
    fast_dropped = m["dropped"];
  }
  const std::int64_t dropped = page.counters().frames_dropped.load();
  const NodeSummary& sum = page.Stop();
  EXPECT_GE(frames, 500);                  // about 1500 at 500 Hz; the VM loses some
  EXPECT_GT(dropped, fast_dropped + 100);  // the slow client's, dropped rather than queued
  EXPECT_LE(sum.control.overruns, 15);     // 1500 periods of 2 ms on a VM (docs/realtime.md)
}

TEST(WebServerTest, WebSocketFromAnotherOriginIsRefused) {
  Page page;
  EXPECT_THROW(Ws(page.port(), {.origin = "http://evil.example"}), boost::system::system_error);
  EXPECT_EQ(WsHandshakeStatus(page.port(), page.host(), "http://evil.example"), 403);
  // A loopback Host does not make a foreign Origin acceptable.
  EXPECT_EQ(WsHandshakeStatus(page.port(), page.host(), "http://localhost:" + std::to_string(page.port())), 403);
  Ws same(page.port(), {.origin = "http://" + page.host()});
  EXPECT_EQ(same.Read()["type"], "hello");
}

// DNS rebinding: evil.example's page, its name since pointed at 127.0.0.1,
// sends Host evil.example:PORT and a matching Origin. Without a token only a
// loopback Host with the bound port is served, for /ws and the files alike.
TEST(WebServerTest, RefusesARebindingHostAndOriginWithoutAToken) {
  Page page;
  const int port = page.port();
  const std::string p = std::to_string(port);
  const std::string evil = "evil.example:" + p;
  EXPECT_EQ(WsHandshakeStatus(port, evil, "http://" + evil), 403);
  EXPECT_EQ(WsHandshakeStatus(port, evil, ""), 403);
  const auto refused = HttpRequest(port, "/", {{"Host", evil}});
  EXPECT_EQ(refused.result(), http::status::forbidden);
  EXPECT_THAT(refused.body(), HasSubstr("Host 'evil.example:" + p + "' refused"));
  EXPECT_THAT(refused.body(), HasSubstr("http://127.0.0.1:" + p + "/"));
  EXPECT_EQ(HttpRequest(port, "/app.js", {{"Host", evil}}).result(), http::status::forbidden);
  for (const std::string& host : {"127.0.0.1:" + std::to_string(port + 1), std::string("127.0.0.1"),
                                  "localhost.evil.example:" + p, "127.0.0.1.evil.example:" + p,
                                  "127.0.0.1:" + p + "x", "[::1]" + p, std::string("")}) {
    EXPECT_EQ(HttpRequest(port, "/", {{"Host", host}}).result(), http::status::forbidden) << host;
  }
  EXPECT_EQ(HttpRequest(port, "/", {}).result(), http::status::forbidden);  // no Host at all
  EXPECT_EQ(page.counters().ws_open.load(), 0);
  // The page's own requests still work: a loopback literal or localhost, the bound port.
  for (const std::string& host : {"127.0.0.1:" + p, "localhost:" + p, "LocalHost:" + p, "[::1]:" + p}) {
    EXPECT_EQ(HttpRequest(port, "/", {{"Host", host}}).result(), http::status::ok) << host;
  }
  EXPECT_EQ(WsHandshakeStatus(port, "localhost:" + p, "http://localhost:" + p), 101);
  Ws own(port, {.origin = "http://" + page.host()});
  EXPECT_EQ(own.Read()["type"], "hello");
  own.Send(R"({"cmd":"status","id":1})");
  EXPECT_EQ(own.Reply()["ok"], true);
}

// With a token the page is served under any name (another machine reaches
// it by its name or address), and the token decides who drives.
TEST(WebServerTest, WithATokenAnyHostGetsThePageAndTheTokenRulesTheWebSocket) {
  Page page(30.0, "", [](ServerOptions& o) { o.token = "s3cret"; });
  const std::string evil = "evil.example:" + std::to_string(page.port());
  EXPECT_EQ(HttpRequest(page.port(), "/", {{"Host", evil}}).result(), http::status::ok);
  {
    Ws ws(page.port(), {.origin = "http://" + evil, .host = evil});
    const nlohmann::json hello = ws.Read();
    EXPECT_EQ(hello["requires_token"], true);
    ws.Send(R"({"cmd":"status"})");
    EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("authentication required"));
    EXPECT_TRUE(ws.ClosedByServer());
  }
  Ws ws(page.port(), {.origin = "http://" + evil, .host = evil});
  EXPECT_EQ(ws.Read()["type"], "hello");
  ws.Send(R"({"cmd":"auth","token":"s3cret","id":1})");
  const nlohmann::json ok = ws.Read();  // nothing else comes before the reply
  EXPECT_EQ(ok["ok"], true);
  EXPECT_EQ(ok["id"], 1);
  EXPECT_EQ(ws.Read()["type"], "history");  // only now: what was withheld until the token
}

// server.max_connections counts the page's HTTP connections too.
TEST(WebServerTest, MaxConnectionsCountsHttpSessions) {
  Page page(30.0, "", [](ServerOptions& o) {
    o.tcp = true;
    o.limits.max_connections = 2;
  });
  auto a = std::make_unique<test::HttpConnection>(page.port());
  test::HttpConnection b(page.port());
  EXPECT_EQ(a->Get("/").result(), http::status::ok);  // answered: the server holds both now
  EXPECT_EQ(b.Get("/app.js").result(), http::status::ok);
  const auto third = Get(page.port(), "/");
  EXPECT_EQ(third.result(), http::status::service_unavailable);
  EXPECT_THAT(third.body(), HasSubstr("too many connections: at most 2 (server.max_connections)"));
  EXPECT_EQ(WsHandshakeStatus(page.port(), page.host(), ""), 503);
  CommandClient tcp("127.0.0.1", page.tcp_port(), 5.0);
  EXPECT_THAT(tcp.ReadLine(), HasSubstr("too many connections: at most 2"));
  EXPECT_TRUE(tcp.ClosedByPeer(5.0));
  EXPECT_GE(page.counters().refused.load(), 3);
  // A place freed is a place taken again.
  a.reset();
  ASSERT_TRUE(test::WaitFor([&] { return page.counters().open.load() == 1; }, 10.0))
      << page.counters().open.load() << " open";
  EXPECT_EQ(Get(page.port(), "/").result(), http::status::ok);
  EXPECT_EQ(b.Get("/").result(), http::status::ok);
}

// Failed authentications over /ws count as over TCP, and lock out their
// address only: the operator on another address keeps driving.
TEST(WebServerTest, AuthLockOutCoversTheWebSocketAndIsPerAddress) {
  Page page(30.0, "", [](ServerOptions& o) {
    o.tcp = true;
    o.token = "t";
    o.auth_failures_per_minute = 3;
  });
  for (int i = 0; i < 3; ++i) {
    Ws ws(page.port());
    EXPECT_EQ(ws.Read()["type"], "hello");
    ws.Send(R"({"cmd":"auth","token":"guess"})");
    EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("authentication failed"));
    EXPECT_TRUE(ws.ClosedByServer());
  }
  EXPECT_EQ(page.counters().auth_failures.load(), 3);
  // 127.0.0.1 is locked out, on TCP and on /ws, even with the right token.
  test::LineClient tcp(page.tcp_port(), "127.0.0.1");
  EXPECT_THAT(tcp.ReadLine(), HasSubstr("too many failed authentications from this address"));
  {
    Ws ws(page.port());
    EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("too many failed authentications"));
    EXPECT_TRUE(ws.ClosedByServer());
  }
  // 127.0.0.2 is another address: not locked out.
  Ws other(page.port(), {.source = "127.0.0.2"});
  EXPECT_EQ(other.Read()["type"], "hello");
  other.Send(R"({"cmd":"auth","token":"t"})");
  EXPECT_EQ(other.Reply()["ok"], true);
  test::LineClient other_tcp(page.tcp_port(), "127.0.0.2");
  EXPECT_EQ(nlohmann::json::parse(other_tcp.Request(R"({"cmd":"auth","token":"t"})"))["ok"], true);
  EXPECT_EQ(nlohmann::json::parse(other_tcp.Request(R"({"cmd":"status"})"))["ok"], true);
}

// A viewer who opens the page late gets the trails so far in one message,
// recorded while nobody watched, before any frame.
TEST(WebServerTest, ALateViewerGetsTheHistoryFirst) {
  Page page(30.0, "", [](ServerOptions& o) { o.tcp = true; });
  CommandClient c("127.0.0.1", page.tcp_port(), 5.0);
  EXPECT_THAT(c.Request(R"({"cmd":"set_point","x":0.3,"y":0})"), HasSubstr(R"("ok":true)"));
  double x = 0.0;
  ASSERT_TRUE(test::WaitFor(
      [&] {
        const nlohmann::json st = nlohmann::json::parse(c.Request(R"({"cmd":"status"})"));
        if (st.contains("truth")) x = st["truth"][0];  // (absent before the first cycle)
        return x > 0.06;
      },
      20.0))
      << "x = " << x;
  EXPECT_EQ(page.counters().ws_open.load(), 0);  // nobody watched
  Ws late(page.port());
  EXPECT_EQ(late.Read()["type"], "hello");
  const nlohmann::json h = late.Read();
  ASSERT_EQ(h["type"], "history");
  // 6 cm at a dot per 2 mm moved: about 30 dots of each trail.
  EXPECT_GE(h["trail"].size(), 10u);
  EXPECT_GE(h["truth"].size(), 10u);
  EXPECT_GE(h["ref"].size(), 10u);
  EXPECT_NEAR(h["truth"][0][0].get<double>(), 0.0, 0.01);  // from the start of the run
  EXPECT_GE(h["truth"].back()[0].get<double>(), 0.05);
  EXPECT_LE(h["t_first"].get<double>(), h["t_last"].get<double>());
  for (std::size_t i = 1; i < h["truth"].size(); ++i) {  // a dot per 2 mm moved, no repeats
    const double dx = h["truth"][i][0].get<double>() - h["truth"][i - 1][0].get<double>();
    const double dy = h["truth"][i][1].get<double>() - h["truth"][i - 1][1].get<double>();
    EXPECT_GE(std::max(std::abs(dx), std::abs(dy)), 0.002 - 1e-4) << i;
  }
  // Then what is running (kept up to date with nobody watching), then frames.
  const nlohmann::json scene = late.Read();
  ASSERT_EQ(scene["type"], "scene");
  ASSERT_EQ(scene["targets"].size(), 1u);
  EXPECT_EQ(scene["targets"][0][0], 0.3);
  EXPECT_GE(late.Next("frame")["t"].get<double>(), h["t_last"].get<double>());
}

}  // namespace
}  // namespace diffctl
