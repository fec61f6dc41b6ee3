// The network pose source (io/net_pose_source.h): what each datagram does,
// deterministically through Handle() with chosen arrival times, and once
// through a real socket on 127.0.0.1 (never a multicast group).
#include "io/net_pose_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "io/ssl_vision.h"
#include "io/udp_pose.h"

namespace diffctl {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

NetPoseSourceOptions Options(PoseSourceType type) {
  NetPoseSourceOptions o;
  o.source.type = type;
  o.source.listen = "127.0.0.1:0";
  o.field = FieldParams{};  // ±2.5 m × ±2 m
  return o;
}

std::vector<std::uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::vector<PoseFix> Drain(NetPoseSource* src) {
  std::vector<PoseFix> out;
  PoseFix f;
  while (src->Poll(0.0, &f)) out.push_back(f);
  return out;
}

PoseSourceHealth Health(NetPoseSource* src, std::int64_t now_ns) {
  src->PublishHealth(now_ns);
  PoseSourceHealth h;
  EXPECT_TRUE(src->ReadHealth(&h));
  return h;
}

// The sender's clock runs 1000.8 s ahead of ours; datagrams take 2 ms at
// best and up to 60 ms more. The offset is the smallest arrival − t_sent, so
// the capture times map to ours within the best delay, whatever the spikes.
TEST(NetPoseSourceTest, UdpCaptureTimesMapToOurClockDespiteDelaySpikes) {
  NetPoseSource src(Options(PoseSourceType::kUdp));
  const double ahead_s = 1000.8;
  std::mt19937 rng(7);
  std::exponential_distribution<double> extra(1.0 / 0.004);  // mean 4 ms
  std::int64_t worst_error_ns = 0;
  for (int k = 0; k < 200; ++k) {
    const std::int64_t capture_ns = 5 * kS + k * 10 * kMs;  // ours
    double delay_s = 0.002 + extra(rng);
    if (k % 17 == 3) delay_s += 0.060;  // a spike
    const double t_sender = static_cast<double>(capture_ns) * 1e-9 + ahead_s;
    const std::string line = EncodeUdpPose(t_sender, {0.1, 0.2, 0.3}, NAN, NAN, -1, t_sender);
    const auto arrival = capture_ns + static_cast<std::int64_t>(std::llround(delay_s * 1e9));
    ASSERT_EQ(src.Handle(Bytes(line), false, arrival), DatagramOutcome::kFix) << k;
    const std::vector<PoseFix> fixes = Drain(&src);
    ASSERT_EQ(fixes.size(), 1u);
    if (k >= 20) {  // once a quick datagram has been seen
      const auto mapped = static_cast<std::int64_t>(std::llround(fixes[0].t_s * 1e9));
      worst_error_ns = std::max(worst_error_ns, std::abs(mapped - capture_ns));
    }
  }
  // The mapping is late by the quickest delay seen (2 ms and a little), never by a spike.
  EXPECT_LT(worst_error_ns, 3 * kMs);
  EXPECT_GE(worst_error_ns, 2 * kMs - 1000);
  const PoseSourceHealth h = Health(&src, 8 * kS);
  EXPECT_TRUE(h.offset_valid);
  EXPECT_NEAR(h.clock_offset_s, -ahead_s + 0.002, 0.001);
  EXPECT_EQ(h.fixes, 200);
  EXPECT_EQ(h.datagrams, 200);
  EXPECT_GT(h.latency_p99_ms, h.latency_p50_ms);
}

TEST(NetPoseSourceTest, UdpSigmasAndIdsAreHonoured) {
  NetPoseSourceOptions o = Options(PoseSourceType::kUdp);
  o.source.robot_id = 3;
  NetPoseSource src(o);
  EXPECT_EQ(src.Handle(Bytes(EncodeUdpPose(1.0, {0, 0, 0}, 0.002, 0.01, 3, NAN)), false, kS),
            DatagramOutcome::kFix);
  EXPECT_EQ(src.Handle(Bytes(EncodeUdpPose(1.0, {0, 0, 0}, NAN, NAN, 4, NAN)), false, kS),
            DatagramOutcome::kRejected);
  EXPECT_EQ(src.Handle(Bytes(EncodeUdpPose(1.0, {0, 0, 0}, NAN, NAN, -1, NAN)), false, kS),
            DatagramOutcome::kFix);  // no "id": taken
  const std::vector<PoseFix> fixes = Drain(&src);
  ASSERT_EQ(fixes.size(), 2u);
  EXPECT_DOUBLE_EQ(fixes[0].sigma_xy_m, 0.002);
  EXPECT_DOUBLE_EQ(fixes[0].sigma_h_rad, 0.01);
  EXPECT_TRUE(std::isnan(fixes[1].sigma_xy_m));
  EXPECT_EQ(Health(&src, 2 * kS).wrong_robot, 1);
}

// Every kind of bad datagram is counted under its own reason and gives no fix.
TEST(NetPoseSourceTest, BadDatagramsAreCountedByReason) {
  NetPoseSource src(Options(PoseSourceType::kUdp));
  std::int64_t t = kS;
  auto handle = [&](const std::string& s) { return src.Handle(Bytes(s), false, t += kMs); };
  EXPECT_EQ(handle("not json"), DatagramOutcome::kRejected);
  EXPECT_EQ(handle("{\"t\": 1, \"x\": 0, \"y\": 0}"), DatagramOutcome::kRejected);  // no h
  EXPECT_EQ(handle("{\"t\": 1, \"x\": 1e400, \"y\": 0, \"h\": 0}"), DatagramOutcome::kRejected);
  EXPECT_EQ(handle(EncodeUdpPose(1.0, {9.0, 0.0, 0.0}, NAN, NAN, -1, NAN)),
            DatagramOutcome::kOutOfField);
  const std::vector<std::uint8_t> big(100, '{');
  EXPECT_EQ(src.Handle(big, /*truncated=*/true, t += kMs), DatagramOutcome::kRejected);
  EXPECT_TRUE(Drain(&src).empty());
  const PoseSourceHealth h = Health(&src, 2 * kS);
  EXPECT_EQ(h.malformed, 2);
  EXPECT_EQ(h.non_finite, 1);
  EXPECT_EQ(h.out_of_field, 1);
  EXPECT_EQ(h.oversized, 1);
  EXPECT_EQ(h.fixes, 0);
  EXPECT_EQ(h.datagrams, 5);
}

// 1000 valid datagrams in one second against max_rate 400: the bucket passes
// the rate and its burst (a tenth of a second), the rest are a flood.
TEST(NetPoseSourceTest, AFloodIsCutToTheMaximumRate) {
  NetPoseSourceOptions o = Options(PoseSourceType::kUdp);
  o.source.max_rate_hz = 400;
  NetPoseSource src(o);
  int fixes = 0, flood = 0;
  for (int k = 0; k < 1000; ++k) {
    const std::string line = EncodeUdpPose(1.0 + k * 1e-3, {0.1, 0.1, 0.0}, NAN, NAN, -1, NAN);
    const DatagramOutcome r = src.Handle(Bytes(line), false, kS + k * kMs);
    fixes += r == DatagramOutcome::kFix || r == DatagramOutcome::kQueueFull;
    flood += r == DatagramOutcome::kFlood;
    PoseFix f;
    while (src.Poll(0.0, &f)) {
    }
  }
  EXPECT_NEAR(fixes, 400 + 40, 5);
  EXPECT_EQ(fixes + flood, 1000);
  EXPECT_EQ(Health(&src, 3 * kS).flood, flood);
}

// SSL-Vision: our team and id only, the selected cameras only, geometry counted.
TEST(NetPoseSourceTest, SslVisionSelectsOurRobotAndCameras) {
  NetPoseSourceOptions o = Options(PoseSourceType::kSslVision);
  o.source.team = SslTeam::kBlue;
  o.source.robot_id = 5;
  o.source.cameras = {1, 2};
  NetPoseSource src(o);
  const std::vector<SslRobotOut> ours{{5, 0.5, -0.25, 1.0, 0.9}};
  const std::vector<SslRobotOut> other{{4, 0.1, 0.1, 0.0, 0.9}};
  std::int64_t t = kS;
  EXPECT_EQ(src.Handle(EncodeSslDetection(1, 10, 100.0, 100.01, ours, {}), false, t += 10 * kMs),
            DatagramOutcome::kRejected);  // yellow 5 is not us: we are blue 5
  EXPECT_EQ(src.Handle(EncodeSslDetection(1, 11, 100.02, 100.03, {}, ours), false, t += 10 * kMs),
            DatagramOutcome::kFix);
  EXPECT_EQ(src.Handle(EncodeSslDetection(3, 11, 100.02, 100.03, {}, ours), false, t += 10 * kMs),
            DatagramOutcome::kRejected);  // camera 3 not used
  EXPECT_EQ(src.Handle(EncodeSslDetection(2, 12, 100.04, 100.05, {}, other), false, t += 10 * kMs),
            DatagramOutcome::kRejected);  // blue 4 is not us
  const std::vector<PoseFix> fixes = Drain(&src);
  ASSERT_EQ(fixes.size(), 1u);
  EXPECT_NEAR(fixes[0].pose.x, 0.5, 1e-6);
  EXPECT_NEAR(fixes[0].pose.y, -0.25, 1e-6);
  EXPECT_NEAR(fixes[0].pose.h, 1.0, 1e-6);
  const PoseSourceHealth h = Health(&src, 2 * kS);
  EXPECT_EQ(h.camera, 1);
  EXPECT_EQ(h.wrong_robot, 2);
  EXPECT_EQ(h.fixes, 1);
}

// Through a real socket on loopback: a datagram sent to the bound port
// becomes a fix, and the health says so.
TEST(NetPoseSourceTest, ReceivesOnLoopback) {
  NetPoseSource src(Options(PoseSourceType::kUdp));
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t now = static_cast<std::int64_t>(ts.tv_sec) * kS + ts.tv_nsec;
  src.Activate(now);
  ASSERT_NE(src.endpoint().port, 0);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(src.endpoint().port);
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  const std::string line = EncodeUdpPose(42.0, {0.3, 0.4, 0.5}, NAN, NAN, -1, NAN);
  PoseFix f;
  bool got = false;
  // Resent until it is seen (UDP on loopback does not lose, but the receiver
  // may still be starting): bounded by 5 s, no sleep decides the outcome.
  for (int k = 0; k < 500 && !got; ++k) {
    sendto(fd, line.data(), line.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    for (int w = 0; w < 10 && !got; ++w) {
      got = src.Poll(0.0, &f);
      if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  close(fd);
  src.Deactivate();
  ASSERT_TRUE(got);
  EXPECT_NEAR(f.pose.x, 0.3, 1e-12);
  EXPECT_NEAR(f.pose.h, 0.5, 1e-12);
  PoseSourceHealth h;
  ASSERT_TRUE(src.ReadHealth(&h));
  EXPECT_GE(h.fixes, 1);
  EXPECT_STREQ(h.type.data(), "udp");
}

TEST(NetPoseSourceTest, RefusesABadListenAddress) {
  NetPoseSourceOptions o = Options(PoseSourceType::kUdp);
  o.source.listen = "localhost:10010";
  EXPECT_THROW(NetPoseSource src(o), std::invalid_argument);
  o.source.listen = "127.0.0.1:70000";
  EXPECT_THROW(NetPoseSource src(o), std::invalid_argument);
}

}  // namespace
}  // namespace diffctl
