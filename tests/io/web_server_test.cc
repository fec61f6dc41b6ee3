// The page's server on loopback (ephemeral port) against the real-time node:
// static files, the WebSocket's hello / scene / frames, commands with the
// protocol's codec and limits, a slow client that never reads (dropped
// frames, nobody waits), oversized, binary and malformed messages, and the
// origin check. Reads have socket timeouts, so a broken server fails a test
// instead of hanging it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/time.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <utility>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "config/scenario.h"
#include "io/command_server.h"
#include "runtime/realtime_node.h"
#include "tests/io/served_node.h"

namespace diffctl {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using ::testing::HasSubstr;
const std::string kRoot = DIFFCTL_SOURCE_DIR;

void SetReadTimeout(tcp::socket& s, double seconds) {
  timeval tv{};
  tv.tv_sec = static_cast<int>(seconds);
  tv.tv_usec = static_cast<int>((seconds - tv.tv_sec) * 1e6);
  setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

// The node with the page's server (no TCP commands) on 127.0.0.1:0.
class Page {
 public:
  explicit Page(double telemetry_rate = 30.0, const std::string& extra_yaml = "") {
    root_ = std::filesystem::temp_directory_path() / ("diffctl_web_" + std::to_string(::getpid()));
    std::filesystem::create_directories(root_);
    std::ofstream(root_ / "index.html") << "<!doctype html><title>diffctl test page</title>";
    std::ofstream(root_ / "app.js") << "console.log('x');";
    ServerOptions o;
    o.tcp = false;
    o.http = true;
    o.http_listen = {"127.0.0.1", 0};
    o.web_root = root_.string();
    o.telemetry_rate_hz = telemetry_rate;
    o.log = [](const std::string&) {};
    node_ = std::make_unique<test::ServedNode>(
        LoadScenarioText("config: profiles/rac.yaml\n" + extra_yaml, "web.yaml", kRoot), o);
  }
  ~Page() {
    node_.reset();
    std::filesystem::remove_all(root_);
  }
  const NodeSummary& Stop() { return node_->Stop(); }
  int port() const { return node_->server().http_port(); }
  const ServerCounters& counters() const { return node_->server().counters(); }

 private:
  std::filesystem::path root_;
  std::unique_ptr<test::ServedNode> node_;
};

// A blocking WebSocket client with a read timeout.
class Ws {
 public:
  explicit Ws(int port, const std::string& origin = "", int receive_buffer = 0) : ws_(io_) {
    tcp::socket& s = ws_.next_layer();
    s.open(tcp::v4());
    if (receive_buffer > 0) s.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    SetReadTimeout(ws_.next_layer(), 5.0);
    const std::string host = "127.0.0.1:" + std::to_string(port);
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    ws_.handshake(host, "/ws");
  }
  nlohmann::json Read() {
    beast::flat_buffer b;
    ws_.read(b);
    return nlohmann::json::parse(beast::buffers_to_string(b.data()));
  }
  /// The next message that is not a frame or scene (a reply).
  nlohmann::json Reply() {
    for (;;) {
      nlohmann::json m = Read();
      if (!m.contains("type")) return m;
    }
  }
  void Send(const std::string& text, bool binary = false) {
    ws_.binary(binary);
    ws_.write(asio::buffer(text));
  }

 private:
  asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
};

http::response<http::string_body> Get(int port, const std::string& target,
                                      http::verb verb = http::verb::get) {
  asio::io_context io;
  tcp::socket s(io);
  tcp::resolver resolver(io);
  asio::connect(s, resolver.resolve("127.0.0.1", std::to_string(port)));
  SetReadTimeout(s, 5.0);
  http::request<http::empty_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(s, req);
  beast::flat_buffer b;
  http::response_parser<http::string_body> parser;
  if (verb == http::verb::head) parser.skip(true);
  http::read(s, b, parser);
  return parser.release();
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
  ws.Send(std::string(5000, ' '));
  EXPECT_THAT(ws.Reply().value("error", ""), HasSubstr("message is 5000 bytes; at most 4096"));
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
  Ws slow(page.port(), "", 2048);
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
  EXPECT_THROW(Ws(page.port(), "http://evil.example"), boost::system::system_error);
  Ws same(page.port(), "http://127.0.0.1:" + std::to_string(page.port()));
  EXPECT_EQ(same.Read()["type"], "hello");
}

}  // namespace
}  // namespace diffctl
