// Replays: the codec's replay requests, the ReplayPort's playback (seek,
// pause, speed, clamping, the log's row at the playback time) and the server
// in replay mode (motion commands refused, playback requests taken, the
// hello that tells the page it is a replay, the history a late viewer gets).
// Waits are on conditions with deadlines (test::WaitFor).
#include "io/replay.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "io/command_client.h"
#include "io/command_server.h"
#include "io/protocol.h"
#include "tests/io/served_node.h"
#include "tests/io/web_client.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;

// A 10 s log at 0.1 s: x_est = t, mode idle then path.
std::string WriteLog() {
  const auto path = std::filesystem::temp_directory_path() / ("diffctl_replay_" + std::to_string(::getpid()) + ".csv");
  std::ofstream out(path);
  out << "t,x,y,h,x_est,y_est,h_est,mode,theta_1\n";
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.1 * k;
    out << t << "," << t << ",0,0," << t << ",0,0," << (k < 50 ? "idle" : "path") << ",0.6\n";
  }
  return path.string();
}

TEST(ReplayTest, CodecParsesPlaybackRequests) {
  const Params p;
  ParseResult r = ParseRequest(R"({"cmd":"replay_seek","t":12.5})", p);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.request.kind, RequestKind::kReplaySeek);
  EXPECT_EQ(r.request.value, 12.5);
  r = ParseRequest(R"({"cmd":"replay_speed","speed":0})", p);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.request.kind, RequestKind::kReplaySpeed);
  EXPECT_EQ(ParseRequest(R"({"cmd":"replay_speed","speed":101})", p).error,
            "replay_speed: speed = 101 is outside [0, 100] (0 pauses)");
  EXPECT_THAT(ParseRequest(R"({"cmd":"replay_speed","speed":-1})", p).error, HasSubstr("outside [0, 100]"));
  EXPECT_THAT(ParseRequest(R"({"cmd":"replay_seek"})", p).error, HasSubstr("missing required field 't'"));
}

TEST(ReplayTest, PortPlaysTheLogAtItsSpeed) {
  const std::string path = WriteLog();
  const LogTable log = ReadLog(path);
  ReplayPort port(log, Params{}, /*speed=*/0.0);  // paused at the start
  EXPECT_EQ(port.t_start(), 0.0);
  EXPECT_NEAR(port.t_end(), 10.0, 1e-9);
  EXPECT_TRUE(port.has_truth());
  EXPECT_EQ(port.ReadStatus().t_s, 0.0);
  EXPECT_EQ(port.ReadStatus().mode, MotionMode::kIdle);
  EXPECT_TRUE(port.ReplaySeek(7.25));
  const LiveStatus& s = port.ReadStatus();
  EXPECT_NEAR(s.t_s, 7.2, 1e-9);  // the row at or before 7.25
  EXPECT_NEAR(s.estimate.x, 7.2, 1e-9);
  EXPECT_EQ(s.mode, MotionMode::kPath);
  EXPECT_EQ(s.theta[0], 0.6);
  EXPECT_GT(s.cycles, 0);
  EXPECT_TRUE(port.ReplaySeek(99.0));  // clamped to the end
  EXPECT_NEAR(port.Now(), 10.0, 1e-9);
  EXPECT_TRUE(port.ReplaySeek(-5.0));
  EXPECT_EQ(port.Now(), 0.0);
  EXPECT_FALSE(port.ReplaySpeed(200.0));
  EXPECT_TRUE(port.ReplaySpeed(50.0));  // 50×: 10 s of log in 0.2 s
  EXPECT_TRUE(test::WaitFor([&] { return port.Now() > 1.0; }, 10.0));
  EXPECT_TRUE(test::WaitFor([&] { return port.Now() == port.t_end(); }, 10.0));  // and stops there
  EXPECT_TRUE(port.ReplaySpeed(0.0));
  const double paused = port.Now();
  EXPECT_TRUE(port.ReplaySeek(3.0));
  EXPECT_EQ(port.Now(), 3.0);  // paused: stays
  EXPECT_LE(paused, port.t_end());
  EXPECT_FALSE(port.Submit(Command{}, {}, 1));
  std::filesystem::remove(path);
}

TEST(ReplayTest, ServerInReplayModeRefusesMotionAndTakesPlayback) {
  const std::string path = WriteLog();
  const LogTable log = ReadLog(path);
  ReplayPort port(log, Params{}, 0.0);
  ServerOptions o;
  o.listen = {"127.0.0.1", 0};
  o.source = "replay";
  o.replay_file = path;
  CommandServer server(o, Params{}, &port);
  server.Start();
  CommandClient c("127.0.0.1", server.port(), 5.0);
  EXPECT_THAT(c.Request(R"({"cmd":"set_point","x":0.1,"y":0})"),
              HasSubstr("this is a replay of " + path + ": it takes replay_seek, replay_speed and status"));
  EXPECT_THAT(c.Request(R"({"cmd":"replay_seek","t":5.05,"id":1})"), HasSubstr(R"("ok":true)"));
  const nlohmann::json st = nlohmann::json::parse(c.Request(R"({"cmd":"status"})"));
  EXPECT_NEAR(st["t"].get<double>(), 5.0, 1e-9);
  EXPECT_EQ(st["mode"], "path");
  server.Stop();
  std::filesystem::remove(path);
}

TEST(ReplayTest, LiveServerRefusesPlaybackRequests) {
  ServerOptions o;
  o.listen = {"127.0.0.1", 0};
  const std::string path = WriteLog();
  const LogTable log = ReadLog(path);
  ReplayPort port(log, Params{}, 0.0);
  CommandServer server(o, Params{}, &port);  // source "run"
  server.Start();
  CommandClient c("127.0.0.1", server.port(), 5.0);
  EXPECT_THAT(c.Request(R"({"cmd":"replay_seek","t":1})"),
              HasSubstr("replay_seek: only a replay (diffctl replay LOG.csv) plays back"));
  server.Stop();
  std::filesystem::remove(path);
}

// The page learns from hello that it shows a replay (and hides its motion
// controls); a late viewer gets the trail played so far, and a seek back
// starts it again.
TEST(ReplayTest, ALateViewerOfAReplayGetsItsHistoryAndASeekBackRestartsIt) {
  const std::string path = WriteLog();
  const LogTable log = ReadLog(path);
  ReplayPort port(log, Params{}, /*speed=*/10.0);  // the 10 s log in 1 s
  ServerOptions o;
  o.tcp = false;
  o.http = true;
  o.http_listen = {"127.0.0.1", 0};
  o.source = "replay";
  o.replay_file = path;
  o.replay_t_start = port.t_start();
  o.replay_t_end = port.t_end();
  o.log = [](const std::string&) {};
  CommandServer server(o, Params{}, &port);
  server.Start();
  // The history of a viewer who connects now.
  auto history = [&] {
    test::Ws ws(server.http_port());
    const nlohmann::json hello = ws.Read();
    EXPECT_EQ(hello["source"], "replay");
    EXPECT_NEAR(hello["replay"]["t_end"].get<double>(), 10.0, 1e-9);
    return ws.Read();
  };
  auto t_last = [](const nlohmann::json& m, double none) {  // null while nothing was recorded
    return m.contains("t_last") && m["t_last"].is_number() ? m["t_last"].get<double>() : none;
  };
  nlohmann::json h;
  ASSERT_TRUE(test::WaitFor([&] { return t_last(h = history(), 0.0) >= port.t_end() - 1e-9; }, 20.0,
                            std::chrono::milliseconds(50)))
      << h.dump().substr(0, 300);
  ASSERT_EQ(h["type"], "history");
  // Sampled at the frame rate as it played: x_est = t, so the trail runs along x.
  ASSERT_GE(h["trail"].size(), 5u);
  EXPECT_NEAR(h["trail"].back()[0].get<double>(), 10.0, 1e-3);
  for (std::size_t i = 1; i < h["trail"].size(); ++i) {
    EXPECT_GT(h["trail"][i][0].get<double>(), h["trail"][i - 1][0].get<double>()) << i;
  }
  EXPECT_EQ(h["truth"].size(), h["trail"].size());  // the log has the true pose
  // Paused and sought back to 2 s: the history is that of the new position.
  test::Ws ws(server.http_port());
  ws.Send(R"({"cmd":"replay_speed","speed":0})");
  EXPECT_EQ(ws.Reply()["ok"], true);
  ws.Send(R"({"cmd":"replay_seek","t":2})");
  EXPECT_EQ(ws.Reply()["ok"], true);
  ASSERT_TRUE(test::WaitFor([&] { return t_last(h = history(), 99.0) < 2.5; }, 20.0,
                            std::chrono::milliseconds(50)))
      << h.dump().substr(0, 300);
  EXPECT_GE(h["t_first"].get<double>(), 1.9);
  EXPECT_EQ(h["trail"].size(), 1u);
  server.Stop();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace diffctl
