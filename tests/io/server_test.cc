// The TCP command server on loopback, with an ephemeral port, against the
// real-time node on the simulated robot: many clients at once, every reply
// checked; clients that disconnect mid-line, dribble bytes, send over-long
// lines, flood; the watchdog; the token. Waits are for conditions with
// deadlines (the robot is real time), never sleeps for ordering; timing
// assertions are counts with tolerances (a shared VM).
#include "io/command_server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
  /// Polls status until `pred` holds or `seconds` pass.
  nlohmann::json WaitFor(const std::function<bool(const nlohmann::json&)>& pred, double seconds) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    nlohmann::json s = Status();
    while (!pred(s) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      s = Status();
    }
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
      [&](const nlohmann::json& j) { return j["commands"]["accepted"] == expected; }, 5.0);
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
  const nlohmann::json s = robot.WaitFor(
      [&](const nlohmann::json&) { return robot.counters().open.load() <= 1; }, 5.0);
  EXPECT_EQ(s["commands"]["accepted"], 0);
  EXPECT_EQ(s["mode"], "idle");
}

TEST(ServerTest, ClientSendingOneByteASecondIsCutOffAndDoesNotDelayOthers) {
  ServerOptions o;
  o.limits.line_timeout_s = 2.5;
  Robot robot(o);
  CommandClient slow = robot.Connect();
  CommandClient fast = robot.Connect();
  const std::string line = R"({"cmd":"status"})";
  int served = 0;
  std::string slow_reply;
  for (std::size_t k = 0; k < line.size(); ++k) {
    try {
      slow.SendRaw(std::string(1, line[k]));
    } catch (const std::exception&) {
      break;  // closed by the server
    }
    // Between the slow client's bytes a normal client is served in full.
    for (int i = 0; i < 5; ++i) {
      if (nlohmann::json::parse(fast.Request(R"({"cmd":"status"})"))["ok"] == true) ++served;
    }
    if (k == 2) break;  // bytes at 0, 1 and 2 s; the line timeout is 2.5 s
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  EXPECT_EQ(served, 15);
  // (No more bytes: one sent after the server has closed would be answered
  // with a reset, which discards the unread reply.)
  slow_reply = slow.ReadLine();  // the server's word, at line_timeout
  EXPECT_THAT(slow_reply, HasSubstr("line not ended within 2.5 s"));
  EXPECT_TRUE(slow.ClosedByPeer(2.0));
  EXPECT_EQ(robot.counters().timeouts.load(), 1);
}

TEST(ServerTest, OverLongLineGetsOneErrorAndTheNextLineIsServed) {
  Robot robot;
  CommandClient c = robot.Connect();
  c.SendRaw(std::string(5000, 'x') + "\n" + R"({"cmd":"status","id":2})" + "\n");
  EXPECT_THAT(c.ReadLine(), HasSubstr("line is longer than 4096 bytes"));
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

TEST(ServerTest, RepeatedAuthFailuresLockOutNewConnections) {
  ServerOptions o;
  o.token = "t";
  o.auth_failures_per_minute = 3;
  Robot robot(o);
  for (int i = 0; i < 3; ++i) {
    CommandClient c = robot.Connect();
    c.Request(R"({"cmd":"auth","token":"no"})");
  }
  CommandClient c = robot.Connect();
  EXPECT_THAT(c.ReadLine(), HasSubstr("too many failed authentications"));
  EXPECT_TRUE(c.ClosedByPeer(2.0));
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

TEST(ServerTest, RateLimitAnswersWithErrors) {
  ServerOptions o;
  o.limits.rate_limit_hz = 5;
  o.limits.rate_burst = 10;
  Robot robot(o);
  CommandClient c = robot.Connect();
  int limited = 0;
  for (int i = 0; i < 40; ++i) {
    const std::string r = c.Request(R"({"cmd":"status"})");
    if (r.find("rate limit: at most 5 requests a second") != std::string::npos) ++limited;
  }
  // 10 in the burst, about 5 a second after: at least 25 of 40 refused (the
  // 40 take well under 3 s).
  EXPECT_GE(limited, 25);
  EXPECT_LE(limited, 30);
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
