// Replays (docs/telemetry.md): the codec's replay requests, the ReplayPort's playback
// (seek, pause, speed, clamping, the log's row at the playback time) and the
// server in replay mode (motion commands refused, playback requests taken).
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
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  EXPECT_GT(port.Now(), 1.0);  // at least 1 s of log played (3 s expected)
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

}  // namespace
}  // namespace diffctl
