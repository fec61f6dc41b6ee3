// Tests of the motor board emulator (io/board_emulator.h) against the wire
// protocol v1 (io/board_protocol.h), in simulated time only: the host side
// is a board::FrameDecoder on the transmitted bytes, so every check is of
// what a host would see on the wire.
#include "io/board_emulator.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "config/scenario.h"
#include "core/odometry.h"
#include "io/board_protocol.h"
#include "sim/encoders.h"

namespace diffctl {
namespace {

// The default robot (core/params.h): 1 kHz physics, 512 · 4 · 3.71 counts a
// wheel turn.
Scenario DefaultScenario() { return LoadScenarioText("", "board emulator test", "."); }

// The host's end of the wire: every frame the board sent, in order.
struct Host {
  board::FrameDecoder decoder;
  std::vector<board::Frame> frames;
  std::uint64_t bytes = 0;

  void Drain(BoardEmulator& emu) {
    std::array<std::uint8_t, 512> buf{};
    board::Frame f;
    for (std::size_t n; (n = emu.Transmit(buf)) > 0;) {
      bytes += n;
      for (std::size_t i = 0; i < n; ++i) {
        if (decoder.Push(buf[i], &f)) frames.push_back(f);
      }
    }
  }
  std::vector<board::State> States() const {
    std::vector<board::State> out;
    for (const board::Frame& f : frames) {
      board::State s;
      if (board::Parse(f, &s)) out.push_back(s);
    }
    return out;
  }
  std::vector<board::Info> Infos() const {
    std::vector<board::Info> out;
    for (const board::Frame& f : frames) {
      board::Info s;
      if (board::Parse(f, &s)) out.push_back(s);
    }
    return out;
  }
  board::State LastState() const {
    const std::vector<board::State> s = States();
    EXPECT_FALSE(s.empty());
    return s.empty() ? board::State{} : s.back();
  }
};

void Send(BoardEmulator& emu, const board::Wire& w) { emu.Receive(w.view()); }

board::Wire DutyWire(std::uint8_t seq, std::int16_t left, std::int16_t right) {
  return board::Encode(board::Duty{seq, left, right});
}

// `seconds` of board time in 1 ms calls, draining the wire after each.
void RunFor(BoardEmulator& emu, Host& host, double seconds) {
  const int n = static_cast<int>(std::lround(seconds * 1000.0));
  for (int i = 0; i < n; ++i) {
    emu.Advance(0.001);
    host.Drain(emu);
  }
}

// As RunFor, renewing DUTY (left, right) every 50 ms (well inside the watchdog).
void Drive(BoardEmulator& emu, Host& host, double seconds, std::int16_t left, std::int16_t right,
           std::uint8_t* seq) {
  const int n = static_cast<int>(std::lround(seconds * 1000.0));
  for (int i = 0; i < n; ++i) {
    if (i % 50 == 0) Send(emu, DutyWire((*seq)++, left, right));
    emu.Advance(0.001);
    host.Drain(emu);
  }
}

std::string Firmware(const board::Info& info) {
  return std::string(info.firmware.data(), strnlen(info.firmware.data(), info.firmware.size()));
}

TEST(BoardEmulatorTest, SilentBeforeHello) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  RunFor(emu, host, 0.5);
  // Commands before the HELLO are carried out, but not answered.
  Send(emu, board::Encode(board::Config{500, 1000, 0}));
  Send(emu, DutyWire(1, 1000, 1000));
  RunFor(emu, host, 0.1);
  EXPECT_EQ(host.bytes, 0u);
  EXPECT_FALSE(emu.hello_received());
  EXPECT_EQ(emu.counters().states_sent, 0u);
  EXPECT_EQ(emu.counters().infos_sent, 0u);
  EXPECT_EQ(emu.config().watchdog_ms, 500);
  EXPECT_EQ(emu.duty_units().left, 1000);
}

TEST(BoardEmulatorTest, HelloAnswersInfoThenStreamsStateEveryPeriod) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  RunFor(emu, host, 0.05);
  Send(emu, board::Encode(board::Hello{}));
  EXPECT_TRUE(emu.hello_received());
  host.Drain(emu);
  ASSERT_EQ(host.frames.size(), 1u);
  board::Info info;
  ASSERT_TRUE(board::Parse(host.frames[0], &info));
  EXPECT_EQ(info.protocol_version, board::kProtocolVersion);
  EXPECT_EQ(info.watchdog_ms, board::kDefaultWatchdogMs);
  EXPECT_EQ(info.stream_period_us, board::kDefaultStreamPeriodUs);
  EXPECT_EQ(info.flags, 0);
  EXPECT_EQ(Firmware(info), "emu");

  RunFor(emu, host, 0.1);
  const std::vector<board::State> states = host.States();
  EXPECT_NEAR(static_cast<double>(states.size()), 50.0, 1.0);
  for (std::size_t i = 1; i < states.size(); ++i) {
    EXPECT_EQ(static_cast<std::uint32_t>(states[i].t_us - states[i - 1].t_us), 2000u) << i;
  }
  // The first STATE one period after the HELLO (at 50 ms of board time).
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.front().t_us, 52'000u);
  EXPECT_EQ(states.front().battery_mv, 12000);
  EXPECT_EQ(host.decoder.errors(), 0u);
}

TEST(BoardEmulatorTest, AdvanceKeepsWholeStepsAndTheRemainder) {
  BoardEmulator emu(DefaultScenario());
  emu.Advance(0.0004);
  EXPECT_EQ(emu.time_s(), 0.0);
  emu.Advance(0.0006);
  EXPECT_DOUBLE_EQ(emu.time_s(), 0.001);
  for (int i = 0; i < 1000; ++i) emu.Advance(0.001);
  EXPECT_NEAR(emu.time_s(), 1.001, 1e-9);
  emu.Advance(0.25);
  EXPECT_NEAR(emu.time_s(), 1.251, 1e-9);
  EXPECT_THROW(emu.Advance(-0.001), std::invalid_argument);
  EXPECT_THROW(emu.Advance(NAN), std::invalid_argument);
}

TEST(BoardEmulatorTest, ConfigIsAppliedAtOnceAndAnsweredWithInfo) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.1, 2000, 2000, &seq);
  host.frames.clear();
  Send(emu, board::Encode(board::Config{1000, 5000, board::kFlagBrake}));
  // Motors stopped, config in force, INFO first.
  EXPECT_EQ(emu.duty_units().left, 0);
  EXPECT_EQ(emu.duty_units().right, 0);
  EXPECT_EQ(emu.config().watchdog_ms, 1000);
  EXPECT_EQ(emu.config().stream_period_us, 5000);
  host.Drain(emu);
  ASSERT_EQ(host.frames.size(), 1u);
  board::Info info;
  ASSERT_TRUE(board::Parse(host.frames[0], &info));
  EXPECT_EQ(info.watchdog_ms, 1000);
  EXPECT_EQ(info.stream_period_us, 5000);
  EXPECT_EQ(info.flags, board::kFlagBrake);
  // The new stream period.
  RunFor(emu, host, 0.1);
  const std::vector<board::State> states = host.States();
  EXPECT_NEAR(static_cast<double>(states.size()), 20.0, 1.0);
  for (std::size_t i = 1; i < states.size(); ++i) {
    EXPECT_EQ(static_cast<std::uint32_t>(states[i].t_us - states[i - 1].t_us), 5000u);
  }
}

TEST(BoardEmulatorTest, ConfigOutOfRangeIsClampedAndInfoSaysSo) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, board::Encode(board::Config{9000, 100, 0}));
  Send(emu, board::Encode(board::Config{0, 0, 0}));
  host.Drain(emu);
  const std::vector<board::Info> infos = host.Infos();
  ASSERT_EQ(infos.size(), 3u);  // HELLO's and the two CONFIGs'
  EXPECT_EQ(infos[1].watchdog_ms, board::kWatchdogMaxMs);
  EXPECT_EQ(infos[1].stream_period_us, board::kStreamPeriodMinUs);
  EXPECT_EQ(infos[2].watchdog_ms, board::kWatchdogMinMs);
  EXPECT_EQ(infos[2].stream_period_us, board::kStreamPeriodMinUs);
  EXPECT_EQ(emu.config().watchdog_ms, board::kWatchdogMinMs);
  // Above u16 there is nothing to clamp for the period; its top is 100 000.
  Send(emu, board::Encode(board::Config{5000, 65535, 0}));
  EXPECT_EQ(emu.config().stream_period_us, 65535);
}

TEST(BoardEmulatorTest, DutyDrivesTheWheelsForwardWithPositiveCounts) {
  const Scenario scenario = DefaultScenario();
  BoardEmulator emu(scenario);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  std::uint8_t seq = 10;
  Drive(emu, host, 1.0, 3000, 3000, &seq);
  const board::State last = host.LastState();
  EXPECT_GT(last.count_left, 1000);
  EXPECT_GT(last.count_right, 1000);
  EXPECT_EQ(last.last_seq, static_cast<std::uint8_t>(seq - 1));
  EXPECT_GT(emu.pose().x, 0.01);
  EXPECT_NEAR(emu.pose().y, 0.0, 1e-9);
  EXPECT_EQ(emu.duty_units().left, 3000);
  EXPECT_DOUBLE_EQ(emu.plant().duty_percent().left, 30.0);
  // The counts are floor(φ · CPR / 2π) of the true wheel angles.
  const double cpr = CountsPerWheelRev(scenario.params.encoder, scenario.params.motor.gear_ratio);
  const WheelPair<double> phi = emu.wheel_angle_rad();
  EXPECT_EQ(emu.counts().left, static_cast<std::int32_t>(std::floor(phi.left * cpr / kTwoPi)));
  EXPECT_EQ(emu.counts().right, static_cast<std::int32_t>(std::floor(phi.right * cpr / kTwoPi)));
  // Counts grow from STATE to STATE.
  const std::vector<board::State> states = host.States();
  for (std::size_t i = 1; i < states.size(); ++i) {
    EXPECT_GE(states[i].count_left, states[i - 1].count_left);
  }
}

TEST(BoardEmulatorTest, LastSeqFollowsTheAppliedDuty) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  for (int seq : {7, 8, 200, 255, 0}) {
    Send(emu, DutyWire(static_cast<std::uint8_t>(seq), 100, 100));
    RunFor(emu, host, 0.004);
    EXPECT_EQ(host.LastState().last_seq, seq);
  }
  // A DUTY that fails its CRC is not applied.
  board::Wire bad = DutyWire(99, 100, 100);
  bad.bytes[bad.size - 2] ^= 0x01;
  if (bad.bytes[bad.size - 2] == 0) bad.bytes[bad.size - 2] = 0x55;
  Send(emu, bad);
  RunFor(emu, host, 0.004);
  EXPECT_EQ(host.LastState().last_seq, 0);
}

struct FlagCase {
  const char* name;
  std::uint8_t flags;
  int left_count_sign, right_count_sign;  // of the STATE's counts
  int left_wheel_sign, right_wheel_sign;  // of the true wheel angles
};

// Test names and messages show the case by its name.
void PrintTo(const FlagCase& c, std::ostream* os) { *os << c.name; }

class BoardEmulatorFlagTest : public ::testing::TestWithParam<FlagCase> {};

TEST_P(BoardEmulatorFlagTest, InversionFlagsFlipTheSigns) {
  const FlagCase c = GetParam();
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, board::Encode(board::Config{200, 2000, c.flags}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.5, 3000, 3000, &seq);
  const board::State s = host.LastState();
  const auto sign = [](double v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); };
  EXPECT_EQ(sign(s.count_left), c.left_count_sign) << s.count_left;
  EXPECT_EQ(sign(s.count_right), c.right_count_sign) << s.count_right;
  EXPECT_EQ(sign(emu.wheel_angle_rad().left), c.left_wheel_sign);
  EXPECT_EQ(sign(emu.wheel_angle_rad().right), c.right_wheel_sign);
  EXPECT_GT(std::abs(s.count_left), 300);
  EXPECT_GT(std::abs(s.count_right), 300);
}

INSTANTIATE_TEST_SUITE_P(
    Flags, BoardEmulatorFlagTest,
    ::testing::Values(FlagCase{"None", 0, 1, 1, 1, 1},
                      FlagCase{"LeftMotor", board::kFlagInvertLeftMotor, -1, 1, -1, 1},
                      FlagCase{"RightMotor", board::kFlagInvertRightMotor, 1, -1, 1, -1},
                      FlagCase{"LeftEncoder", board::kFlagInvertLeftEncoder, -1, 1, 1, 1},
                      FlagCase{"RightEncoder", board::kFlagInvertRightEncoder, 1, -1, 1, 1},
                      // A motor wired backwards and its encoder too: forward again.
                      FlagCase{"LeftMotorAndEncoder",
                               board::kFlagInvertLeftMotor | board::kFlagInvertLeftEncoder, 1, 1,
                               -1, 1},
                      FlagCase{"All", 0x0F, 1, 1, -1, -1}),
    [](const ::testing::TestParamInfo<FlagCase>& info) { return std::string(info.param.name); });

TEST(BoardEmulatorTest, AClampedDutySetsBit4Once) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, DutyWire(1, 12000, -20000));
  EXPECT_EQ(emu.duty_units().left, 10000);
  EXPECT_EQ(emu.duty_units().right, -10000);
  EXPECT_EQ(emu.counters().duty_clamped, 1u);
  RunFor(emu, host, 0.004);
  std::vector<board::State> s = host.States();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NE(s[0].status & board::kStatusClamped, 0);
  EXPECT_EQ(s[1].status & board::kStatusClamped, 0);
  // In range: no bit.
  Send(emu, DutyWire(2, 10000, -10000));
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().status & board::kStatusClamped, 0);
}

TEST(BoardEmulatorTest, WatchdogStopsTheMotorsAfterWatchdogMsWithoutDuty) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  // No DUTY yet: nothing to stop, no trip.
  RunFor(emu, host, 0.5);
  EXPECT_EQ(emu.counters().watchdog_trips, 0u);
  Send(emu, DutyWire(1, 2000, 2000));
  RunFor(emu, host, 0.199);
  EXPECT_FALSE(emu.watchdog_in_force());
  EXPECT_EQ(emu.duty_units().left, 2000);
  EXPECT_EQ(host.LastState().status & board::kStatusWatchdog, 0);
  RunFor(emu, host, 0.001);  // 200 ms since the DUTY
  EXPECT_TRUE(emu.watchdog_in_force());
  EXPECT_EQ(emu.duty_units().left, 0);
  EXPECT_EQ(emu.duty_units().right, 0);
  EXPECT_EQ(emu.plant().duty_percent().left, 0.0);
  EXPECT_EQ(emu.counters().watchdog_trips, 1u);
  RunFor(emu, host, 0.002);
  EXPECT_NE(host.LastState().status & board::kStatusWatchdog, 0);
  // It stays in force (one trip) until the next DUTY, a STOP does not end it.
  Send(emu, board::Encode(board::Stop{}));
  RunFor(emu, host, 0.5);
  EXPECT_EQ(emu.counters().watchdog_trips, 1u);
  EXPECT_NE(host.LastState().status & board::kStatusWatchdog, 0);
  Send(emu, DutyWire(2, 1500, 1500));
  EXPECT_EQ(emu.duty_units().left, 1500);
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().status & board::kStatusWatchdog, 0);
  // A configured watchdog.
  Send(emu, board::Encode(board::Config{50, 2000, 0}));
  Send(emu, DutyWire(3, 1500, 1500));
  RunFor(emu, host, 0.049);
  EXPECT_FALSE(emu.watchdog_in_force());
  RunFor(emu, host, 0.001);
  EXPECT_TRUE(emu.watchdog_in_force());
  EXPECT_EQ(emu.counters().watchdog_trips, 2u);
}

TEST(BoardEmulatorTest, StopStopsAtOnce) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.3, 5000, -5000, &seq);
  EXPECT_NE(emu.plant().duty_percent().left, 0.0);
  Send(emu, board::Encode(board::Stop{}));
  EXPECT_EQ(emu.duty_units().left, 0);
  EXPECT_EQ(emu.duty_units().right, 0);
  EXPECT_EQ(emu.plant().duty_percent().left, 0.0);
  EXPECT_EQ(emu.plant().duty_percent().right, 0.0);
  EXPECT_FALSE(emu.watchdog_in_force());
}

TEST(BoardEmulatorTest, ReceiveErrorsAreCountedAndFlaggedOnce) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.01);
  EXPECT_EQ(host.LastState().rx_errors, 0);
  EXPECT_EQ(host.LastState().status & board::kStatusRxError, 0);
  // A STOP with a wrong CRC.
  std::array<std::uint8_t, 3> frame{static_cast<std::uint8_t>(board::FrameType::kStop), 0x12, 0x34};
  std::array<std::uint8_t, 8> wire{};
  const std::size_t n = board::CobsEncode(frame, wire);
  ASSERT_GT(n, 0u);
  wire[n] = 0x00;
  emu.Receive({wire.data(), n + 1});
  EXPECT_EQ(emu.counters().rx_errors, 1u);
  RunFor(emu, host, 0.004);
  std::vector<board::State> s = host.States();
  ASSERT_GE(s.size(), 2u);
  EXPECT_EQ(s[s.size() - 2].rx_errors, 1);
  EXPECT_NE(s[s.size() - 2].status & board::kStatusRxError, 0);
  EXPECT_EQ(s.back().rx_errors, 1);
  EXPECT_EQ(s.back().status & board::kStatusRxError, 0);
  // An unknown type, a short DUTY body, garbage between delimiters.
  const std::array<std::uint8_t, 2> body{1, 2};
  Send(emu, board::EncodeFrame(0x7F, {}));
  Send(emu, board::EncodeFrame(static_cast<std::uint8_t>(board::FrameType::kDuty), body));
  const std::array<std::uint8_t, 4> garbage{0x05, 0xAA, 0xBB, 0x00};
  emu.Receive(garbage);
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().rx_errors, 4);
  EXPECT_NE(host.LastState().status & board::kStatusRxError, 0);
  EXPECT_EQ(emu.counters().frames_received, 1u);  // the HELLO
  // An empty frame (resynchronisation) is not an error.
  const std::array<std::uint8_t, 2> zeros{0, 0};
  emu.Receive(zeros);
  EXPECT_EQ(emu.counters().rx_errors, 4u);
}

TEST(BoardEmulatorTest, RxErrorsWrapModulo256) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  for (int i = 0; i < 300; ++i) Send(emu, board::EncodeFrame(0x7F, {}));
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().rx_errors, 300 % 256);
}

TEST(BoardEmulatorTest, BoardClockWrapsCleanly) {
  BoardEmulatorOptions o;
  o.clock_start_us = 0xFFFF0000u;  // wraps after 65.536 ms
  BoardEmulator emu(DefaultScenario(), o);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.2);
  const std::vector<board::State> s = host.States();
  ASSERT_EQ(s.size(), 100u);
  EXPECT_EQ(s.front().t_us, 0xFFFF0000u + 2000u);
  int wraps = 0;
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_EQ(static_cast<std::uint32_t>(s[i].t_us - s[i - 1].t_us), 2000u) << i;
    if (s[i].t_us < s[i - 1].t_us) ++wraps;
  }
  EXPECT_EQ(wraps, 1);
  EXPECT_EQ(s.back().t_us, static_cast<std::uint32_t>(0xFFFF0000u + 200'000u));
}

TEST(BoardEmulatorTest, ResetMakesItSilentUntilHelloWithCountsFromZero) {
  const Scenario scenario = DefaultScenario();
  const Encoders encoders(scenario.params.encoder, scenario.params.motor.gear_ratio);
  BoardEmulator emu(scenario);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, board::Encode(board::Config{1000, 1000, board::kFlagBrake}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.5, 4000, 4000, &seq);
  const board::State before = host.LastState();
  ASSERT_GT(before.count_left, 500);
  emu.Advance(0.0005);  // a STATE may be queued, not sent: lost with the firmware
  emu.Reset();
  const WheelPair<std::int64_t> edges_at_reset = encoders.Count(emu.wheel_angle_rad());
  EXPECT_FALSE(emu.hello_received());
  EXPECT_EQ(emu.pending(), 0u);
  EXPECT_EQ(emu.counts().left, 0);
  EXPECT_EQ(emu.counts().right, 0);
  EXPECT_EQ(emu.duty_units().left, 0);
  EXPECT_EQ(emu.config().watchdog_ms, board::kDefaultWatchdogMs);
  EXPECT_EQ(emu.config().flags, 0);
  EXPECT_EQ(emu.counters().resets, 1u);
  host.frames.clear();
  RunFor(emu, host, 0.2);
  EXPECT_TRUE(host.frames.empty());
  // Answered again after a HELLO: the defaults, the clock and counts from 0.
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.01);
  const std::vector<board::Info> infos = host.Infos();
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_EQ(infos[0].watchdog_ms, board::kDefaultWatchdogMs);
  EXPECT_EQ(infos[0].stream_period_us, board::kDefaultStreamPeriodUs);
  const std::vector<board::State> s = host.States();
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].t_us, 202'000u);  // 200 ms silent + one period
  EXPECT_EQ(s[0].last_seq, 0);
  // The robot rolls on after the reset (momentum), its edges counted from 0.
  const WheelPair<std::int64_t> edges = encoders.Count(emu.wheel_angle_rad());
  EXPECT_EQ(s.back().count_left, edges.left - edges_at_reset.left);
  EXPECT_EQ(s.back().count_right, edges.right - edges_at_reset.right);
  EXPECT_GT(s.back().count_left, 0);
  EXPECT_NE(s[0].status & board::kStatusReset, 0);
}

TEST(BoardEmulatorTest, ResetBitFromPowerUpUntilTheFirstDutyAndInTheFirstState) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.006);
  std::vector<board::State> s = host.States();
  ASSERT_EQ(s.size(), 3u);
  for (const board::State& st : s) EXPECT_NE(st.status & board::kStatusReset, 0);
  Send(emu, DutyWire(1, 0, 0));
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().status & board::kStatusReset, 0);
  // A HELLO to a running board: no reset bit.
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.002);
  EXPECT_EQ(host.LastState().status & board::kStatusReset, 0);
  // After a reset, HELLO and DUTY at once: the first STATE still says so.
  emu.Reset();
  host.frames.clear();
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, DutyWire(2, 0, 0));
  RunFor(emu, host, 0.004);
  s = host.States();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NE(s[0].status & board::kStatusReset, 0);
  EXPECT_EQ(s[1].status & board::kStatusReset, 0);
}

TEST(BoardEmulatorTest, ResetAtAScheduledTime) {
  BoardEmulatorOptions o;
  o.reset_at_s = 0.3;
  BoardEmulator emu(DefaultScenario(), o);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.3);  // the STATE of the step that ends at 0.3 s is the last
  EXPECT_TRUE(emu.hello_received());
  const std::size_t states = host.States().size();
  RunFor(emu, host, 0.2);
  EXPECT_FALSE(emu.hello_received());
  EXPECT_EQ(host.States().size(), states);
  EXPECT_EQ(emu.counters().resets, 1u);
}

TEST(BoardEmulatorTest, PowerOffIsDeafAndDumbWithTheMotorsStopped) {
  BoardEmulator emu(DefaultScenario());
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.2, 3000, 3000, &seq);
  const double v_before = emu.plant().body_twist().v;
  emu.PowerOff();
  EXPECT_EQ(emu.plant().duty_percent().left, 0.0);
  host.frames.clear();
  Send(emu, board::Encode(board::Hello{}));
  Send(emu, DutyWire(9, 3000, 3000));
  RunFor(emu, host, 0.5);
  EXPECT_TRUE(host.frames.empty());
  EXPECT_EQ(emu.plant().duty_percent().left, 0.0);
  EXPECT_LT(emu.plant().body_twist().v, v_before);  // rolling out, unpowered
  emu.PowerOn();
  Send(emu, board::Encode(board::Hello{}));
  RunFor(emu, host, 0.002);
  ASSERT_EQ(host.States().size(), 1u);
  EXPECT_EQ(host.States()[0].t_us, 2000u);
  EXPECT_NE(host.States()[0].status & board::kStatusReset, 0);
}

// Host-side decode results of 10 s of STATEs with injected faults.
struct Injected {
  std::size_t valid_states = 0;
  std::uint64_t host_errors = 0;
  std::uint64_t states_sent = 0;
  std::uint64_t bytes_sent = 0;
  BoardCounters counters;
};

Injected InjectFaults(double drop, double corrupt, std::uint64_t seed) {
  BoardEmulatorOptions o;
  o.drop_probability = drop;
  o.corrupt_probability = corrupt;
  o.seed = seed;
  BoardEmulator emu(DefaultScenario(), o);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  for (int i = 0; i < 100; ++i) {
    emu.Advance(0.1);
    host.Drain(emu);
  }
  Injected r;
  r.valid_states = host.States().size();
  r.host_errors = host.decoder.errors();
  r.states_sent = emu.counters().states_sent;
  r.bytes_sent = host.bytes;
  r.counters = emu.counters();
  // No damaged STATE passes as a good one.
  for (const board::State& s : host.States()) EXPECT_EQ(s.t_us % 2000, 0u);
  return r;
}

TEST(BoardEmulatorTest, DroppedBytesGiveHostDecodeErrorsAtAboutTheRate) {
  const Injected r = InjectFaults(0.01, 0.0, 7);
  ASSERT_EQ(r.states_sent, 5000u);
  const double total = static_cast<double>(r.bytes_sent + r.counters.bytes_dropped);
  EXPECT_NEAR(static_cast<double>(r.counters.bytes_dropped) / total, 0.01, 0.002);
  // A STATE is 22 bytes on the wire: whole with 0.99^22 ≈ 0.80 (a lost
  // delimiter also spoils the next frame), else one host decode error.
  const double n = static_cast<double>(r.states_sent);
  EXPECT_NEAR(static_cast<double>(r.valid_states) / n, 0.80, 0.03);
  EXPECT_NEAR(static_cast<double>(r.host_errors) / n, 0.19, 0.03);
  // The same seed, the same faults; another, others.
  const Injected again = InjectFaults(0.01, 0.0, 7);
  EXPECT_EQ(again.valid_states, r.valid_states);
  EXPECT_EQ(again.host_errors, r.host_errors);
  EXPECT_NE(InjectFaults(0.01, 0.0, 8).counters.bytes_dropped, r.counters.bytes_dropped);
}

TEST(BoardEmulatorTest, CorruptedBytesGiveHostDecodeErrorsAtAboutTheRate) {
  const Injected r = InjectFaults(0.0, 0.01, 11);
  const double n = static_cast<double>(r.states_sent);
  EXPECT_NEAR(static_cast<double>(r.counters.bytes_corrupted) / (n * 22.0), 0.01, 0.002);
  EXPECT_EQ(r.counters.bytes_dropped, 0u);
  EXPECT_NEAR(static_cast<double>(r.valid_states) / n, 0.80, 0.03);
  // A flipped bit is one error, or two when it makes a 0x00 that splits the frame.
  EXPECT_GE(static_cast<double>(r.host_errors) / n, 0.17);
  EXPECT_LE(static_cast<double>(r.host_errors) / n, 0.26);
}

TEST(BoardEmulatorTest, FrozenEncoderHoldsItsCountWhileTheOtherMoves) {
  BoardEmulatorOptions o;
  o.freeze_encoder = FrozenEncoder::kLeft;
  o.freeze_at_s = 0.3;
  BoardEmulator emu(DefaultScenario(), o);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  std::uint8_t seq = 0;
  Drive(emu, host, 0.3, 3000, 3000, &seq);
  const WheelPair<std::int32_t> at_freeze = emu.counts();
  EXPECT_GT(at_freeze.left, 100);
  Drive(emu, host, 0.7, 3000, 3000, &seq);
  const board::State s = host.LastState();
  EXPECT_EQ(s.count_left, at_freeze.left);
  EXPECT_GT(s.count_right, at_freeze.right + 1000);
  EXPECT_GT(emu.wheel_angle_rad().left, 1.0);  // the wheel turned all the same
  // At run time, the right one too; thawed, it counts on from where it stopped.
  ASSERT_TRUE(emu.FreezeEncoder(1));
  EXPECT_FALSE(emu.FreezeEncoder(2));
  const std::int32_t right = emu.counts().right;
  Drive(emu, host, 0.2, 3000, 3000, &seq);
  EXPECT_EQ(emu.counts().right, right);
  emu.FreezeEncoder(1, false);
  Drive(emu, host, 0.2, 3000, 3000, &seq);
  EXPECT_GT(emu.counts().right, right);
  EXPECT_LT(emu.counts().right, right + 2000);
}

TEST(BoardEmulatorTest, BadOptionsAreRefusedByName) {
  const Scenario s = DefaultScenario();
  BoardEmulatorOptions o;
  o.drop_probability = 1.5;
  try {
    BoardEmulator emu(s, o);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("drop_probability"), std::string::npos) << e.what();
  }
  o = {};
  o.corrupt_probability = NAN;
  EXPECT_THROW(BoardEmulator(s, o), std::invalid_argument);
  o = {};
  o.firmware = "too-long-name";
  EXPECT_THROW(BoardEmulator(s, o), std::invalid_argument);
  o = {};
  o.tx_capacity = 10;
  EXPECT_THROW(BoardEmulator(s, o), std::invalid_argument);
}

TEST(BoardEmulatorTest, AFullQueueLosesWholeFrames) {
  BoardEmulatorOptions o;
  o.tx_capacity = 100;  // four STATEs of 22 bytes (and the INFO of 20)
  BoardEmulator emu(DefaultScenario(), o);
  Host host;
  Send(emu, board::Encode(board::Hello{}));
  emu.Advance(0.1);
  host.Drain(emu);
  EXPECT_EQ(host.decoder.errors(), 0u);
  EXPECT_EQ(host.Infos().size(), 1u);
  EXPECT_EQ(host.States().size() + emu.counters().frames_overflowed, 50u);
  EXPECT_GT(emu.counters().frames_overflowed, 0u);
}

TEST(BoardEmulatorTest, ScenarioEventsActOnTheRobot) {
  const Scenario s = LoadScenarioText(
      "events:\n  - {t: 0.2, event: kidnap, pose: [1.0, 0.5, 0.0]}\n", "kidnap.yaml", ".");
  BoardEmulator emu(s);
  emu.Advance(0.25);
  EXPECT_DOUBLE_EQ(emu.pose().x, 1.0);
  EXPECT_DOUBLE_EQ(emu.pose().y, 0.5);
}

}  // namespace
}  // namespace diffctl
