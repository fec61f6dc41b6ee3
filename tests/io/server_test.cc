// The TCP command server on loopback, with an ephemeral port, against the
// real-time node on the simulated robot: many clients at once, every reply
// checked; clients that disconnect mid-line, dribble bytes, send over-long
// lines, flood; the watchdog; the token and its per-address lock-out; the
// rate limit; the listen address resolved once. Waits are for conditions
// with deadlines (test::WaitFor; the robot is real time), never sleeps for
// ordering; timing assertions are bounds that hold however loaded the
// machine is (a shared VM, TSan).
#include "io/protocol.h"
#include "io/command_server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "config/scenario.h"
#include "io/command_client.h"
#include "runtime/realtime_node.h"
#include "tests/io/served_node.h"
#include "tests/io/web_client.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;
const std::string kRoot = DIFFCTL_SOURCE_DIR;

// The node and a server on 127.0.0.1:0, for the lifetime of the fixture.
class Robot {
 public:
  explicit Robot(ServerOptions options = {}, const std::string& extra_yaml = "") {
    options.listen = {"127.0.0.1", 0};
    options.log = [this](const std::string&) { log_lines_.fetch_add(1); };
    node_ = std::make_unique<test::ServedNode>(
        LoadScenarioText("config: profiles/rac.yaml\n" + extra_yaml, "server.yaml", kRoot), options);
  }
  const NodeSummary& Stop() { return node_->Stop(); }
  int port() const { return node_->server().port(); }
  const ServerCounters& counters() const { return node_->server().counters(); }
  CommandClient Connect(const std::string& token = "") const {
    return CommandClient("127.0.0.1", port(), 5.0, token);
  }
  nlohmann::json Status() const {
    CommandClient c = Connect(token_);
    return nlohmann::json::parse(c.Request(R"({"cmd":"status"})"));
  }
  /// Polls status until `pred` holds or `seconds` pass; the last status.
  nlohmann::json WaitFor(const std::function<bool(const nlohmann::json&)>& pred, double seconds) const {
    nlohmann::json s;
    test::WaitFor([&] { return pred(s = Status()); }, seconds, std::chrono::milliseconds(10));
    return s;
  }
  void set_token(const std::string& t) { token_ = t; }
  int log_lines() const { return log_lines_.load(); }

 private:
  std::atomic<int> log_lines_{0};
  std::unique_ptr<test::ServedNode> node_;
  std::string token_;
};

ServerOptions Unlimited() {
  ServerOptions o;
  o.limits.rate_limit_hz = 1e6;
  o.limits.rate_burst = 1e6;
  o.limits.max_connections = 64;
  return o;
}

TEST(ServerTest, TwentyClientsFiveHundredRequestsEachEveryReplyRight) {
  Robot robot(Unlimited());
  constexpr int kClients = 20, kRequests = 500;
  std::atomic<int> wrong{0}, motion_ok{0}, busy{0};
  std::vector<std::string> first_wrong(kClients);
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      try {
        CommandClient client = robot.Connect();
        for (int i = 0; i < kRequests; ++i) {
          const int id = c * 1000 + i;
          std::string req;
          const int kind = i % 5;
          if (kind == 0) {
            req = fmt::format(R"({{"cmd":"set_point","x":{},"y":0.1,"id":{}}})", 0.001 * (i % 100), id);
          } else if (kind == 1) {
            req = fmt::format(R"({{"cmd":"set_point","x":99,"y":0,"id":{}}})", id);  // off the field
          } else if (kind == 2) {
            req = fmt::format(R"({{"cmd":"bogus","id":{}}})", id);
          } else {
            req = fmt::format(R"({{"cmd":"status","id":{}}})", id);
          }
          const nlohmann::json r = nlohmann::json::parse(client.Request(req));
          bool right = r.value("id", -1) == id;
          if (kind == 0) {
            right = right && (r["ok"] == true ||
                              r.value("error", "").find("mailbox is full") != std::string::npos);
            if (r["ok"] == true) {
              motion_ok.fetch_add(1);
            } else {
              busy.fetch_add(1);
            }
          } else if (kind == 1) {
            right = right && r["ok"] == false && r.value("error", "").find("outside the field") != std::string::npos;
          } else if (kind == 2) {
            right = right && r["ok"] == false && r.value("error", "").find("unknown command") != std::string::npos;
          } else {
            right = right && r["ok"] == true && r.contains("pose") && r.contains("timing");
          }
          if (!right) {
            if (wrong.fetch_add(1) == 0) first_wrong[c] = req + " -> " + r.dump();
          }
        }
      } catch (const std::exception& e) {
        wrong.fetch_add(1);
        first_wrong[c] = e.what();
      }
    });
  }
  for (auto& t : clients) t.join();
  for (const std::string& w : first_wrong) EXPECT_TRUE(w.empty()) << w;
  EXPECT_EQ(wrong.load(), 0);
  // Every command the server said ok to was applied by the controller, once:
  // wait for the control task to drain the mailbox.
  const int expected = motion_ok.load();
  const nlohmann::json s = robot.WaitFor(
      [&](const nlohmann::json& j) { return j["commands"]["accepted"] == expected; }, 20.0);
  EXPECT_EQ(s["commands"]["accepted"], expected) << "busy replies: " << busy.load();
  EXPECT_EQ(s["commands"]["rejected_by_controller"], 0);
  EXPECT_GE(robot.counters().requests.load(), kClients * kRequests);
  const NodeSummary& sum = robot.Stop();
  // No overrun caused by the load; one is tolerated for a stall of the VM
  // itself (about one a 10 minutes on this machine, docs/realtime.md).
  EXPECT_LE(sum.control.overruns, 1);
}

TEST(ServerTest, ClientThatDisconnectsMidLineQueuesNothing) {
  Robot robot;
  {
    CommandClient c = robot.Connect();
    c.SendRaw(R"({"cmd":"set_point","x":0.5,)");
  }  // closed mid-line
  ASSERT_TRUE(test::WaitFor([&] { return robot.counters().open.load() == 0; }, 10.0));
  EXPECT_EQ(robot.counters().requests.load(), 0);  // the partial line was never a request
  // A command after it: once the controller has applied it, anything queued
  // before it would have been applied too (the mailbox is in order).
  CommandClient c = robot.Connect();
  EXPECT_EQ(nlohmann::json::parse(c.Request(R"({"cmd":"set_point","x":0.2,"y":0.1})"))["ok"], true);
  const nlohmann::json s = robot.WaitFor(
      [](const nlohmann::json& j) { return j["target"].is_object() && j["target"]["x"] == 0.2; }, 10.0);
  EXPECT_EQ(s["target"]["x"], 0.2);
  EXPECT_EQ(s["commands"]["accepted"], 1);
}

TEST(ServerTest, ClientDribblingBytesIsCutOffAtTheLineTimeoutAndDoesNotDelayOthers) {
  ServerOptions o;
  o.limits.line_timeout_s = 2.5;
  Robot robot(o);
  CommandClient slow = robot.Connect();
  CommandClient fast = robot.Connect();
  const std::string line = R"({"cmd":"status"})";
  int served = 0;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point first_byte = Clock::now();
  Clock::time_point last_byte = first_byte;
  for (std::size_t k = 0; k < 4; ++k) {
    // Bytes 0.5 s apart (the stimulus, not an ordering: the line timeout is
    // 2.5 s from the first byte, whatever comes after it).
    if (k > 0) std::this_thread::sleep_until(first_byte + k * std::chrono::milliseconds(500));
    slow.SendRaw(std::string(1, line[k]));
    last_byte = Clock::now();
    // Between the slow client's bytes a normal client is served in full.
    for (int i = 0; i < 5; ++i) {
      if (nlohmann::json::parse(fast.Request(R"({"cmd":"status"})"))["ok"] == true) ++served;
    }
  }
  EXPECT_EQ(served, 20);
  // (No more bytes: one sent after the server has closed would be answered
  // with a reset, which discards the unread reply.)
  const std::string slow_reply = slow.ReadLine();  // the server's word, at line_timeout (5 s read timeout)
  const Clock::time_point cut = Clock::now();
  EXPECT_THAT(slow_reply, HasSubstr("line not ended within 2.5 s"));
  EXPECT_TRUE(slow.ClosedByPeer(5.0));
  EXPECT_EQ(robot.counters().timeouts.load(), 1);
  // Not before the timeout, and counted from the first byte, not the last
  // (that would be at least 2.5 s after last_byte).
  EXPECT_GE(std::chrono::duration<double>(cut - first_byte).count(), 2.5);
  EXPECT_LT(std::chrono::duration<double>(cut - last_byte).count(), 2.5);
}

TEST(ServerTest, OverLongLineGetsOneErrorAndTheNextLineIsServed) {
  Robot robot;
  CommandClient c = robot.Connect();
  c.SendRaw(std::string(kDefaultMaxLineBytes + 1000, 'x') + "\n" + R"({"cmd":"status","id":2})" + "\n");
  EXPECT_THAT(c.ReadLine(), HasSubstr("line is longer than 1048576 bytes"));
  const nlohmann::json r = nlohmann::json::parse(c.ReadLine());
  EXPECT_EQ(r["ok"], true);
  EXPECT_EQ(r["id"], 2);
  EXPECT_EQ(robot.counters().too_long.load(), 1);
}

TEST(ServerTest, WatchdogStopsAnUnrenewedVelocityCommand) {
  Robot robot;
  CommandClient c = robot.Connect();
  EXPECT_EQ(nlohmann::json::parse(c.Request(R"({"cmd":"set_velocity","v":0.1,"angle":0})"))["ok"], true);
  const nlohmann::json moving = robot.WaitFor([](const nlohmann::json& j) { return j["mode"] == "velocity"; }, 2.0);
  EXPECT_EQ(moving["mode"], "velocity");
  // No renewal: halted within command_timeout (0.5 s) plus a control period.
  const nlohmann::json s = robot.WaitFor([](const nlohmann::json& j) { return j["mode"] == "halted"; }, 3.0);
  EXPECT_EQ(s["mode"], "halted");
  EXPECT_THAT(s.value("reason", ""), HasSubstr("watchdog"));
  EXPECT_EQ(s["commands"]["watchdog_stops"], 1);
}

TEST(ServerTest, HaltStopsTheRobot) {
  Robot robot;
  CommandClient c = robot.Connect();
  EXPECT_EQ(nlohmann::json::parse(c.Request(R"({"cmd":"set_point","x":1,"y":0})"))["ok"], true);
  robot.WaitFor([](const nlohmann::json& j) { return j["mode"] == "point"; }, 2.0);
  EXPECT_EQ(nlohmann::json::parse(c.Request(R"({"cmd":"halt","id":"h"})"))["id"], "h");
  const nlohmann::json s = robot.WaitFor([](const nlohmann::json& j) { return j["mode"] == "halted"; }, 2.0);
  EXPECT_EQ(s["mode"], "halted");
  EXPECT_EQ(s["reason"], "halt command");
}

TEST(ServerTest, TokenIsRequiredWhenSet) {
  ServerOptions o;
  o.token = "s3cret";
  Robot robot(o);
  robot.set_token("s3cret");
  {
    CommandClient c = robot.Connect();  // no auth line
    EXPECT_THAT(c.Request(R"({"cmd":"status"})"), HasSubstr("authentication required"));
    EXPECT_TRUE(c.ClosedByPeer(2.0));
  }
  {
    CommandClient c = robot.Connect();
    EXPECT_THAT(c.Request(R"({"cmd":"auth","token":"s3cres"})"), HasSubstr("authentication failed"));
    EXPECT_TRUE(c.ClosedByPeer(2.0));
  }
  EXPECT_THROW(robot.Connect("wrong"), std::runtime_error);
  CommandClient c = robot.Connect("s3cret");
  EXPECT_EQ(nlohmann::json::parse(c.Request(R"({"cmd":"status"})"))["ok"], true);
  EXPECT_EQ(robot.counters().auth_failures.load(), 3);
  EXPECT_GE(robot.log_lines(), 1);  // failures are logged (at most one line a second)
}

TEST(ServerTest, RepeatedAuthFailuresLockOutTheirAddressOnly) {
  ServerOptions o;
  o.token = "t";
  o.auth_failures_per_minute = 3;
  Robot robot(o);
  for (int i = 0; i < 3; ++i) {
    CommandClient c = robot.Connect();
    EXPECT_THAT(c.Request(R"({"cmd":"auth","token":"no"})"), HasSubstr("authentication failed"));
  }
  CommandClient c = robot.Connect();
  EXPECT_THAT(c.ReadLine(), HasSubstr("too many failed authentications from this address"));
  EXPECT_TRUE(c.ClosedByPeer(5.0));
  EXPECT_THROW(robot.Connect("t"), std::runtime_error);  // the right token too, from there
  // The operator on another address is not locked out by them.
  test::LineClient other(robot.port(), "127.0.0.2");
  EXPECT_EQ(nlohmann::json::parse(other.Request(R"({"cmd":"auth","token":"t"})"))["ok"], true);
  EXPECT_EQ(nlohmann::json::parse(other.Request(R"({"cmd":"status"})"))["ok"], true);
  EXPECT_EQ(robot.counters().auth_failures.load(), 3);
}

TEST(ServerTest, OffLoopbackNeedsAToken) {
  // Checked before anything is bound: no test ever listens off loopback.
  EXPECT_THAT(CheckListenSecurity("0.0.0.0", ""), HasSubstr("not a loopback address"));
  EXPECT_THAT(CheckListenSecurity("192.0.2.7", ""), HasSubstr("needs --token"));
  EXPECT_THAT(CheckListenSecurity("::", ""), HasSubstr("needs --token"));
  EXPECT_EQ(CheckListenSecurity("0.0.0.0", "tok"), "");
  EXPECT_EQ(CheckListenSecurity("127.0.0.1", ""), "");
  EXPECT_EQ(CheckListenSecurity("127.5.6.7", ""), "");
  EXPECT_EQ(CheckListenSecurity("::1", ""), "");
  EXPECT_EQ(CheckListenSecurity("localhost", ""), "");
  ServerOptions o;
  o.listen = {"0.0.0.0", 0};
  CommandServer server(o, Params{});
  try {
    server.Start();
    FAIL() << "started off loopback without a token";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("needs --token"));
  }
}

// A name is resolved once: the address that passed the loopback check is the
// one bound. (A name whose second answer is 0.0.0.0 would otherwise listen
// everywhere without a token.)
TEST(ServerTest, ResolvesTheListenHostOnceAndBindsWhatItChecked) {
  ServerOptions o;
  o.listen = {"robot.test", 0};
  o.http = true;
  o.http_listen = {"page.test", 0};
  o.log = [](const std::string&) {};
  std::vector<std::string> asked;
  o.resolve = [&asked](const std::string& host) -> std::vector<std::string> {
    asked.push_back(host);
    const bool first = std::count(asked.begin(), asked.end(), host) == 1;
    return {first ? "127.0.0.1" : "0.0.0.0"};
  };
  CommandServer server(o, Params{});
  server.Start();
  EXPECT_EQ(asked, (std::vector<std::string>{"robot.test", "page.test"}));
  CommandClient c("127.0.0.1", server.port(), 5.0);  // bound on loopback
  EXPECT_THAT(c.Request(R"({"cmd":"status"})"), HasSubstr("the controller is not running"));
  EXPECT_EQ(test::HttpRequest(server.http_port(), "/",
                              {{"Host", "127.0.0.1:" + std::to_string(server.http_port())}})
                .result(),
            boost::beast::http::status::ok);
  server.Stop();

  // Every address of the name must be loopback; an unknown name is said so.
  ServerOptions mixed = o;
  mixed.http = false;
  mixed.resolve = [](const std::string&) { return std::vector<std::string>{"127.0.0.1", "192.0.2.7"}; };
  auto start_error = [](CommandServer& server) -> std::string {
    try {
      server.Start();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(started)";
  };
  CommandServer m(mixed, Params{});
  EXPECT_THAT(start_error(m), HasSubstr("listening on robot.test (not a loopback address) needs --token"));
  ServerOptions unknown = mixed;
  unknown.resolve = [](const std::string&) { return std::vector<std::string>{}; };
  CommandServer u(unknown, Params{});
  EXPECT_THAT(start_error(u), HasSubstr("cannot listen on robot.test:0: unknown host"));
}

TEST(ServerTest, TooManyConnectionsAreToldSo) {
  ServerOptions o;
  o.limits.max_connections = 2;
  Robot robot(o);
  CommandClient a = robot.Connect(), b = robot.Connect();
  EXPECT_EQ(nlohmann::json::parse(a.Request(R"({"cmd":"status"})"))["ok"], true);
  CommandClient c = robot.Connect();
  EXPECT_THAT(c.ReadLine(), HasSubstr("too many connections: at most 2"));
  EXPECT_TRUE(c.ClosedByPeer(2.0));
  EXPECT_EQ(nlohmann::json::parse(b.Request(R"({"cmd":"status"})"))["ok"], true);
}

// The token is taken before the line is parsed: a refused line costs no
// parse, so its reply cannot echo the id, and it is not counted as rejected.
TEST(ServerTest, RateLimitRefusesBeforeParsing) {
  ServerOptions o;
  o.limits.rate_limit_hz = 1e-3;  // no refill within the test: the burst alone
  o.limits.rate_burst = 10;
  Robot robot(o);
  CommandClient c = robot.Connect();
  std::string lines;
  for (int i = 0; i < 40; ++i) lines += fmt::format(R"({{"cmd":"bogus","id":{}}})", i) + "\n";
  c.SendRaw(lines);
  for (int i = 0; i < 40; ++i) {
    const nlohmann::json r = nlohmann::json::parse(c.ReadLine());
    EXPECT_EQ(r["ok"], false);
    if (i < 10) {
      EXPECT_THAT(r.value("error", ""), HasSubstr("unknown command 'bogus'")) << i;
      EXPECT_EQ(r.value("id", -1), i);
    } else {
      EXPECT_THAT(r.value("error", ""), HasSubstr("rate limit: at most 0.001 requests a second")) << i;
      EXPECT_FALSE(r.contains("id")) << i;  // never parsed
    }
  }
  EXPECT_EQ(robot.counters().rate_limited.load(), 30);
  EXPECT_EQ(robot.counters().rejected.load(), 10);
}

TEST(ServerTest, RateLimitRefillsAtItsRate) {
  ServerOptions o;
  o.limits.rate_limit_hz = 2;
  o.limits.rate_burst = 3;
  Robot robot(o);
  CommandClient c = robot.Connect();
  const auto t0 = std::chrono::steady_clock::now();
  int passed = 0;
  for (int i = 0; i < 12; ++i) {
    if (nlohmann::json::parse(c.Request(R"({"cmd":"status"})"))["ok"] == true) ++passed;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The burst, plus at most 2 a second of the time the 12 took (however long that was).
  EXPECT_GE(passed, 3);
  EXPECT_LE(passed, 3 + static_cast<int>(elapsed * 2.0) + 1) << elapsed << " s";
  EXPECT_GE(robot.counters().rate_limited.load(), 12 - passed);
  // Refused now; served again once the bucket has refilled.
  EXPECT_TRUE(test::WaitFor(
      [&] { return nlohmann::json::parse(c.Request(R"({"cmd":"status"})"))["ok"] == true; }, 10.0,
      std::chrono::milliseconds(100)));
}

TEST(ServerTest, ParsesListenAddresses) {
  EXPECT_EQ(ParseListenAddress("127.0.0.1:7070").port, 7070);
  EXPECT_EQ(ParseListenAddress("[::1]:80").host, "::1");
  EXPECT_EQ(ParseListenAddress(":9000").host, "127.0.0.1");
  EXPECT_EQ(ParseListenAddress("9000").port, 9000);
  EXPECT_THROW(ParseListenAddress("host:"), std::invalid_argument);
  EXPECT_THROW(ParseListenAddress("host:99999"), std::invalid_argument);
  EXPECT_THROW(ParseListenAddress("host:12a"), std::invalid_argument);
  EXPECT_THROW(ParseListenAddress("[::1]80"), std::invalid_argument);
}

}  // namespace
}  // namespace diffctl

namespace diffctl {
namespace {

// A planner's long path fits one line (server.max_line_bytes): 20 000 points
// of 6 decimals, fitted and profiled on the server's thread, then driven.
TEST(ServerTest, LongFollowPathLineIsAcceptedAndDriven) {
  Robot robot;
  CommandClient c = robot.Connect();
  std::string line = R"({"cmd":"follow_path","v":0.3,"id":1,"points":[)";
  char point[64];
  for (int i = 0; i < 20000; ++i) {  // a 2 m line of 0.1 mm steps with a 1 µm wiggle
    std::snprintf(point, sizeof point, "%s[%.6f,%.6f]", i > 0 ? "," : "", 0.2 + 1e-4 * i,
                  1e-6 * (i % 3));
    line += point;
  }
  line += "]}";
  ASSERT_GT(line.size(), 90u * 4096u);  // ninety of the classic 4096-byte lines
  const nlohmann::json r = nlohmann::json::parse(c.Request(line));
  EXPECT_EQ(r["ok"], true) << r.dump();
  EXPECT_EQ(r["id"], 1);
  const nlohmann::json s =
      robot.WaitFor([](const nlohmann::json& st) { return st.value("mode", "") == "path"; }, 10.0);
  EXPECT_EQ(s.value("mode", ""), "path");
}

// A path whose curvature caps the speed far below v is driven, and the reply says so.
TEST(ServerTest, SlowPathIsAcceptedWithAWarning) {
  Robot robot;
  CommandClient c = robot.Connect();
  std::string line = R"({"cmd":"follow_path","v":0.5,"points":[)";
  char point[64];
  for (int i = 0; i < 40; ++i) {  // a zigzag of 5 cm teeth
    std::snprintf(point, sizeof point, "%s[%.3f,%.3f]", i > 0 ? "," : "", 0.05 * i,
                  0.05 * (i % 2));
    line += point;
  }
  line += "]}";
  const nlohmann::json r = nlohmann::json::parse(c.Request(line));
  EXPECT_EQ(r["ok"], true) << r.dump();
  EXPECT_THAT(r.value("warning", ""), HasSubstr("curvature caps the speed")) << r.dump();
}

}  // namespace
}  // namespace diffctl
