// Tests of the motor board's wire protocol v1 (io/board_protocol.h,
// docs/board.md): the CRC against published check values and a second,
// independent implementation; COBS against the standard vectors and random
// round trips; every message byte for byte on the wire or through a round
// trip with extreme values; Parse's type and length rules; the frame decoder's
// resynchronisation and error counting; the duty conversion.
#include "io/board_protocol.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <random>
#include <span>
#include <string_view>
#include <vector>

namespace diffctl::board {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes Of(std::string_view s) { return Bytes(s.begin(), s.end()); }
Bytes Of(std::span<const std::uint8_t> s) { return Bytes(s.begin(), s.end()); }

// CRC-16/CCITT-FALSE one byte at a time by the shift-and-xor identity of the
// polynomial 0x1021 (no table, no bit loop): independent of Crc16's bit loop.
std::uint16_t ReferenceCrc(const Bytes& data) {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t b : data) {
    std::uint16_t x = static_cast<std::uint16_t>((crc >> 8) ^ b);
    x = static_cast<std::uint16_t>(x ^ (x >> 4));
    crc = static_cast<std::uint16_t>((crc << 8) ^ (x << 12) ^ (x << 5) ^ x);
  }
  return crc;
}

// COBS-encodes `in` into a vector (the encoder's worst-case size).
Bytes Cobs(const Bytes& in) {
  Bytes out(in.size() + in.size() / 254 + 1);
  const std::size_t n = CobsEncode(in, out);
  EXPECT_NE(n, 0u);
  out.resize(n);
  return out;
}

// Decodes `in` into a buffer of `room` bytes; false when CobsDecode returns −1.
bool Uncobs(const Bytes& in, Bytes* out, std::size_t room) {
  out->assign(room, 0xEE);
  const int n = CobsDecode(in, *out);
  if (n < 0) return false;
  out->resize(static_cast<std::size_t>(n));
  return true;
}

// Feeds `bytes` one at a time; the frames completed, in order.
std::vector<Frame> Feed(FrameDecoder& d, std::span<const std::uint8_t> bytes) {
  std::vector<Frame> frames;
  Frame f;
  for (const std::uint8_t b : bytes) {
    if (d.Push(b, &f)) frames.push_back(f);
  }
  return frames;
}

// The one frame that `wire` decodes to (a fresh decoder, no errors).
Frame Decode(const Wire& wire) {
  FrameDecoder d;
  const std::vector<Frame> frames = Feed(d, wire.view());
  EXPECT_EQ(frames.size(), 1u);
  EXPECT_EQ(d.errors(), 0u);
  return frames.empty() ? Frame{} : frames.front();
}

Bytes Concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// ---- CRC -----------------------------------------------------------------------------

TEST(BoardCrcTest, PublishedCheckValues) {
  EXPECT_EQ(Crc16(Of("123456789")), 0x29B1);
  EXPECT_EQ(Crc16(Of("")), 0xFFFF);
  EXPECT_EQ(Crc16(Of("A")), 0xB915);
}

TEST(BoardCrcTest, AgreesWithAnIndependentImplementation) {
  EXPECT_EQ(ReferenceCrc(Of("123456789")), 0x29B1);  // the reference itself is right
  std::mt19937 rng(20240601);
  for (int round = 0; round < 500; ++round) {
    Bytes data(rng() % 300);
    for (std::uint8_t& b : data) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(Crc16(data), ReferenceCrc(data)) << "length " << data.size();
  }
  Bytes all;
  for (int b = 0; b < 256; ++b) all.push_back(static_cast<std::uint8_t>(b));
  EXPECT_EQ(Crc16(all), ReferenceCrc(all));
}

// ---- COBS ----------------------------------------------------------------------------

// 1, 2, ..., n (no zero), starting at `first`.
Bytes Run(std::uint8_t first, std::size_t n) {
  Bytes out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(first + i));
  return out;
}

struct CobsVector {
  Bytes decoded, encoded;
};

std::vector<CobsVector> StandardVectors() {
  return {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
      // 01..FE (254 bytes) -> FF 01..FE: a full block that ends the data has no code after it.
      {Run(0x01, 254), Concat({{0xFF}, Run(0x01, 254)})},
      // 00 01..FE (255 bytes) -> 01 FF 01..FE.
      {Concat({{0x00}, Run(0x01, 254)}), Concat({{0x01, 0xFF}, Run(0x01, 254)})},
      // 01..FF (255 bytes) -> FF 01..FE 02 FF.
      {Run(0x01, 255), Concat({{0xFF}, Run(0x01, 254), {0x02, 0xFF}})},
      // 02..FF 00 (255 bytes) -> FF 02..FF 01 01.
      {Concat({Run(0x02, 254), {0x00}}), Concat({{0xFF}, Run(0x02, 254), {0x01, 0x01}})},
      // 03..FF 00 01 (255 bytes) -> FE 03..FF 02 01.
      {Concat({Run(0x03, 253), {0x00, 0x01}}), Concat({{0xFE}, Run(0x03, 253), {0x02, 0x01}})},
  };
}

TEST(BoardCobsTest, StandardVectorsEncode) {
  for (const CobsVector& v : StandardVectors()) {
    EXPECT_EQ(Cobs(v.decoded), v.encoded) << "input of " << v.decoded.size() << " bytes";
  }
}

TEST(BoardCobsTest, StandardVectorsDecode) {
  for (const CobsVector& v : StandardVectors()) {
    Bytes out;
    ASSERT_TRUE(Uncobs(v.encoded, &out, v.decoded.size())) << v.encoded.size() << " bytes";
    EXPECT_EQ(out, v.decoded);
  }
}

TEST(BoardCobsTest, EncodeReportsAnOutputTooSmall) {
  const Bytes in = {0x11, 0x22, 0x00, 0x33};
  Bytes out(4);  // needs 5
  EXPECT_EQ(CobsEncode(in, out), 0u);
  Bytes empty_out;
  EXPECT_EQ(CobsEncode(Bytes{}, empty_out), 0u);  // even nothing needs its code byte
}

TEST(BoardCobsTest, DecodeRejects) {
  Bytes out;
  EXPECT_FALSE(Uncobs({0x05, 0x11, 0x22}, &out, 16)) << "code points past the end";
  EXPECT_FALSE(Uncobs({0x02}, &out, 16)) << "code points past the end";
  EXPECT_FALSE(Uncobs({0x02, 0x11, 0x03, 0x22}, &out, 16)) << "second code past the end";
  EXPECT_FALSE(Uncobs({0x03, 0x11, 0x00}, &out, 16)) << "0x00 inside a run";
  EXPECT_FALSE(Uncobs({0x00}, &out, 16)) << "0x00 as a code";
  EXPECT_FALSE(Uncobs({0x02, 0x11, 0x00, 0x01}, &out, 16)) << "0x00 as a later code";
  // Output too small: the data, or the 0x00 a code stands for.
  EXPECT_FALSE(Uncobs({0x05, 0x11, 0x22, 0x33, 0x44}, &out, 3));
  EXPECT_FALSE(Uncobs({0x03, 0x11, 0x22, 0x02, 0x33}, &out, 2));  // the 0x00 after 11 22
  EXPECT_FALSE(Uncobs({0x03, 0x11, 0x22, 0x02, 0x33}, &out, 3));  // the 33
  EXPECT_TRUE(Uncobs({0x03, 0x11, 0x22, 0x02, 0x33}, &out, 4));
  EXPECT_EQ(out, (Bytes{0x11, 0x22, 0x00, 0x33}));
  // A lone code byte is the empty block.
  EXPECT_TRUE(Uncobs({0x01}, &out, 0));
  EXPECT_TRUE(out.empty());
}

TEST(BoardCobsTest, RandomRoundTrips) {
  std::mt19937 rng(7);
  for (int round = 0; round < 2000; ++round) {
    const std::size_t n = round < 1000 ? rng() % 70 : rng() % 1200;
    const unsigned zero_in = 1 + rng() % 300;  // from mostly zeros to hardly any
    Bytes in(n);
    for (std::uint8_t& b : in) {
      b = rng() % zero_in == 0 ? 0 : static_cast<std::uint8_t>(1 + rng() % 255);
    }
    const Bytes enc = Cobs(in);
    ASSERT_LE(enc.size(), n + n / 254 + 1);
    ASSERT_GE(enc.size(), n + 1);
    if (n < 254) {
      ASSERT_EQ(enc.size(), n + 1) << "one byte of overhead below 254";
    }
    for (const std::uint8_t b : enc) ASSERT_NE(b, 0) << "a 0x00 in the encoding";
    Bytes dec;
    ASSERT_TRUE(Uncobs(enc, &dec, n)) << n;
    ASSERT_EQ(dec, in) << "round " << round;
  }
}

TEST(BoardCobsTest, BlockBoundaries) {
  // n non-zero bytes take ceil(n / 254) blocks, one code byte each (one block when n is 0);
  // a 0x00 after them adds one more block.
  for (std::size_t n = 0; n <= 800; ++n) {
    Bytes in(n);
    for (std::size_t i = 0; i < n; ++i) in[i] = static_cast<std::uint8_t>(1 + i % 255);
    const std::size_t blocks = n == 0 ? 1 : (n + 253) / 254;
    const Bytes enc = Cobs(in);
    ASSERT_EQ(enc.size(), n + blocks) << n;
    Bytes dec;
    ASSERT_TRUE(Uncobs(enc, &dec, n)) << n;
    ASSERT_EQ(dec, in) << n;
    in.push_back(0x00);
    const Bytes enc0 = Cobs(in);
    ASSERT_EQ(enc0.size(), n + 1 + n / 254 + 1) << n << " and a 0x00";
    ASSERT_EQ(enc0.back(), 0x01) << n << " and a 0x00";
    ASSERT_TRUE(Uncobs(enc0, &dec, n + 1)) << n;
    ASSERT_EQ(dec, in) << n << " and a 0x00";
  }
}

// ---- Messages: exact wire bytes ------------------------------------------------------

TEST(BoardMessageTest, DutyWireBytes) {
  // seq 0x2A, left −10000 = 0xD8F0 → F0 D8, right 256 = 0x0100 → 00 01.
  // Frame: 03 2A F0 D8 00 01, then CRC-16/CCITT-FALSE over those six = 0xCDB3 → B3 CD.
  const Bytes frame = {0x03, 0x2A, 0xF0, 0xD8, 0x00, 0x01, 0xB3, 0xCD};
  EXPECT_EQ(Crc16(std::span(frame).first(6)), 0xCDB3);
  EXPECT_EQ(ReferenceCrc(Bytes(frame.begin(), frame.begin() + 6)), 0xCDB3);
  // COBS: 05 | 03 2A F0 D8 (0x00) 04 | 01 B3 CD, then the delimiter.
  const Bytes wire = {0x05, 0x03, 0x2A, 0xF0, 0xD8, 0x04, 0x01, 0xB3, 0xCD, 0x00};
  const Wire w = Encode(Duty{.seq = 0x2A, .left = -10000, .right = 256});
  EXPECT_EQ(Of(w.view()), wire);
  EXPECT_EQ(w.size, 10u);
}

TEST(BoardMessageTest, StateWireBytes) {
  // t_us 0x12345678 → 78 56 34 12; count_left −2 → FE FF FF FF; count_right 0x00010000 →
  // 00 00 01 00; last_seq 2A; battery_mv 12000 = 0x2EE0 → E0 2E; status 09; rx_errors 00.
  // CRC over type and body = 0x74CE → CE 74.
  const Bytes frame = {0x82, 0x78, 0x56, 0x34, 0x12, 0xFE, 0xFF, 0xFF, 0xFF, 0x00,
                       0x00, 0x01, 0x00, 0x2A, 0xE0, 0x2E, 0x09, 0x00, 0xCE, 0x74};
  EXPECT_EQ(ReferenceCrc(Bytes(frame.begin(), frame.end() - 2)), 0x74CE);
  // COBS: 0A 82 78 56 34 12 FE FF FF FF | 01 | 02 01 | 05 2A E0 2E 09 | 03 CE 74, then 00.
  const Bytes wire = {0x0A, 0x82, 0x78, 0x56, 0x34, 0x12, 0xFE, 0xFF, 0xFF, 0xFF, 0x01,
                      0x02, 0x01, 0x05, 0x2A, 0xE0, 0x2E, 0x09, 0x03, 0xCE, 0x74, 0x00};
  const Wire w = Encode(State{.t_us = 0x12345678,
                              .count_left = -2,
                              .count_right = 0x10000,
                              .last_seq = 0x2A,
                              .battery_mv = 12000,
                              .status = kStatusWatchdog | kStatusReset,
                              .rx_errors = 0});
  EXPECT_EQ(Of(w.view()), wire);
  EXPECT_EQ(w.size, 22u);
}

TEST(BoardMessageTest, OtherWireBytes) {
  // HELLO {01}: frame 01 01 1F 3E.
  EXPECT_EQ(Of(Encode(Hello{}).view()), (Bytes{0x05, 0x01, 0x01, 0x1F, 0x3E, 0x00}));
  // STOP {}: frame 04 74 A1.
  EXPECT_EQ(Of(Encode(Stop{}).view()), (Bytes{0x04, 0x04, 0x74, 0xA1, 0x00}));
  // CONFIG {200 → C8 00, 2000 → D0 07, flags 0x11}: frame 02 C8 00 D0 07 11 D6 4A.
  EXPECT_EQ(Of(Encode(Config{.watchdog_ms = 200, .stream_period_us = 2000, .flags = 0x11}).view()),
            (Bytes{0x03, 0x02, 0xC8, 0x06, 0xD0, 0x07, 0x11, 0xD6, 0x4A, 0x00}));
  // INFO {1, 200, 2000, 0, "fw-1.0\0\0"}: frame 81 01 C8 00 D0 07 00 66 77 2D 31 2E 30 00 00
  // B2CD → CD B2.
  Info info;
  std::memcpy(info.firmware.data(), "fw-1.0", 6);
  EXPECT_EQ(Of(Encode(info).view()),
            (Bytes{0x04, 0x81, 0x01, 0xC8, 0x03, 0xD0, 0x07, 0x07, 0x66, 0x77, 0x2D, 0x31, 0x2E,
                   0x30, 0x01, 0x03, 0xCD, 0xB2, 0x00}));
}

TEST(BoardMessageTest, WireSizesDoNotDependOnValues) {
  // COBS adds exactly one byte below 254, whatever the zeros: DUTY 1 + 5 + 2 + 1 + 1 bytes,
  // STATE 1 + 17 + 2 + 1 + 1.
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Duty d{.seq = static_cast<std::uint8_t>(rng()),
                 .left = static_cast<std::int16_t>(rng() % 3 == 0 ? 0 : rng()),
                 .right = static_cast<std::int16_t>(rng() % 3 == 0 ? 0 : rng())};
    ASSERT_EQ(Encode(d).size, 10u);
    const State s{.t_us = rng() % 2 ? 0u : static_cast<std::uint32_t>(rng()),
                  .count_left = static_cast<std::int32_t>(rng()),
                  .count_right = 0,
                  .last_seq = static_cast<std::uint8_t>(rng()),
                  .battery_mv = static_cast<std::uint16_t>(rng()),
                  .status = 0,
                  .rx_errors = static_cast<std::uint8_t>(rng())};
    ASSERT_EQ(Encode(s).size, 22u);
  }
  EXPECT_EQ(Encode(Hello{}).size, 6u);
  EXPECT_EQ(Encode(Config{}).size, 10u);
  EXPECT_EQ(Encode(Stop{}).size, 5u);
  EXPECT_EQ(Encode(Info{}).size, 19u);
}

TEST(BoardMessageTest, WireHasOneZeroAtTheEnd) {
  for (const Wire& w : {Encode(Hello{}), Encode(Config{}), Encode(Duty{}), Encode(Stop{}),
                        Encode(Info{}), Encode(State{})}) {
    ASSERT_GE(w.size, 2u);
    EXPECT_EQ(w.bytes[w.size - 1], 0x00);
    for (std::size_t i = 0; i + 1 < w.size; ++i) EXPECT_NE(w.bytes[i], 0x00) << i;
  }
}

// ---- Messages: round trips -----------------------------------------------------------

TEST(BoardMessageTest, HelloRoundTrip) {
  for (const std::uint8_t v : {std::uint8_t{0}, std::uint8_t{1}, std::uint8_t{0xFF}}) {
    const Frame f = Decode(Encode(Hello{.protocol_version = v}));
    EXPECT_EQ(f.type, 0x01);
    EXPECT_EQ(f.body_size, kHelloBody);
    Hello out{.protocol_version = 0x77};
    ASSERT_TRUE(Parse(f, &out));
    EXPECT_EQ(out.protocol_version, v);
  }
}

TEST(BoardMessageTest, ConfigRoundTrip) {
  for (const Config& c :
       {Config{.watchdog_ms = 0, .stream_period_us = 0, .flags = 0},
        Config{.watchdog_ms = 0xFFFF, .stream_period_us = 0xFFFF, .flags = 0xFF},
        Config{.watchdog_ms = 10, .stream_period_us = 100, .flags = kFlagBrake}}) {
    const Frame f = Decode(Encode(c));
    EXPECT_EQ(f.type, 0x02);
    EXPECT_EQ(f.body_size, kConfigBody);
    Config out{.watchdog_ms = 1, .stream_period_us = 1, .flags = 1};
    ASSERT_TRUE(Parse(f, &out));
    EXPECT_EQ(out.watchdog_ms, c.watchdog_ms);
    EXPECT_EQ(out.stream_period_us, c.stream_period_us);
    EXPECT_EQ(out.flags, c.flags);
  }
}

TEST(BoardMessageTest, DutyRoundTripExtremes) {
  constexpr std::int16_t kMin = std::numeric_limits<std::int16_t>::min();
  constexpr std::int16_t kMax = std::numeric_limits<std::int16_t>::max();
  for (const Duty& d :
       {Duty{.seq = 0, .left = kMin, .right = kMax}, Duty{.seq = 0xFF, .left = kMax, .right = kMin},
        Duty{.seq = 1, .left = -1, .right = 0},
        Duty{.seq = 0x80, .left = -10000, .right = 10000}}) {
    const Frame f = Decode(Encode(d));
    EXPECT_EQ(f.type, 0x03);
    EXPECT_EQ(f.body_size, kDutyBody);
    Duty out{.seq = 9, .left = 9, .right = 9};
    ASSERT_TRUE(Parse(f, &out));
    EXPECT_EQ(out.seq, d.seq);
    EXPECT_EQ(out.left, d.left);
    EXPECT_EQ(out.right, d.right);
  }
  // INT16_MIN on the wire is 00 80, INT16_MAX FF 7F (little-endian two's complement).
  const Frame f = Decode(Encode(Duty{.seq = 5, .left = kMin, .right = kMax}));
  EXPECT_EQ(Of(f.body_view()), (Bytes{0x05, 0x00, 0x80, 0xFF, 0x7F}));
}

TEST(BoardMessageTest, StopRoundTrip) {
  const Frame f = Decode(Encode(Stop{}));
  EXPECT_EQ(f.type, 0x04);
  EXPECT_EQ(f.body_size, 0u);
  Stop out;
  EXPECT_TRUE(Parse(f, &out));
}

TEST(BoardMessageTest, InfoRoundTrip) {
  Info full{.protocol_version = 0xFF, .watchdog_ms = 0xFFFF, .stream_period_us = 0, .flags = 0x1F};
  std::memcpy(full.firmware.data(), "ABCDEFGH", 8);  // all eight bytes, no NUL
  Info padded{.protocol_version = 1, .watchdog_ms = 5000, .stream_period_us = 50'000};
  std::memcpy(padded.firmware.data(), "v1", 2);
  for (const Info& i : {full, padded, Info{}}) {
    const Frame f = Decode(Encode(i));
    EXPECT_EQ(f.type, 0x81);
    EXPECT_EQ(f.body_size, kInfoBody);
    Info out;
    out.firmware.fill('x');
    ASSERT_TRUE(Parse(f, &out));
    EXPECT_EQ(out.protocol_version, i.protocol_version);
    EXPECT_EQ(out.watchdog_ms, i.watchdog_ms);
    EXPECT_EQ(out.stream_period_us, i.stream_period_us);
    EXPECT_EQ(out.flags, i.flags);
    EXPECT_EQ(out.firmware, i.firmware);
  }
}

TEST(BoardMessageTest, StateRoundTripExtremes) {
  constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
  constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
  const std::vector<State> cases = {
      {.t_us = 0xFFFFFFFFu,
       .count_left = kMin,
       .count_right = kMax,
       .last_seq = 0xFF,
       .battery_mv = 0xFFFF,
       .status = 0xFF,
       .rx_errors = 0xFF},
      {.t_us = 0,
       .count_left = -1,
       .count_right = kMin,
       .last_seq = 0,
       .battery_mv = 0,
       .status = 0,
       .rx_errors = 0},
      // The clock just past its wrap, counts negative.
      {.t_us = 0xFFFFFFFFu + 6u,
       .count_left = -123456789,
       .count_right = -2,
       .last_seq = 7,
       .battery_mv = 11100,
       .status = kStatusOverCurrent | kStatusClamped,
       .rx_errors = 3},
  };
  for (const State& s : cases) {
    const Frame f = Decode(Encode(s));
    EXPECT_EQ(f.type, 0x82);
    EXPECT_EQ(f.body_size, kStateBody);
    State out{.t_us = 1,
              .count_left = 1,
              .count_right = 1,
              .last_seq = 1,
              .battery_mv = 1,
              .status = 1,
              .rx_errors = 1};
    ASSERT_TRUE(Parse(f, &out));
    EXPECT_EQ(out.t_us, s.t_us);
    EXPECT_EQ(out.count_left, s.count_left);
    EXPECT_EQ(out.count_right, s.count_right);
    EXPECT_EQ(out.last_seq, s.last_seq);
    EXPECT_EQ(out.battery_mv, s.battery_mv);
    EXPECT_EQ(out.status, s.status);
    EXPECT_EQ(out.rx_errors, s.rx_errors);
  }
  EXPECT_EQ(cases[2].t_us, 5u);
  // INT32_MIN on the wire is 00 00 00 80.
  const Frame f = Decode(Encode(cases[1]));
  EXPECT_EQ(Of(f.body_view().subspan(8, 4)), (Bytes{0x00, 0x00, 0x00, 0x80}));
}

// ---- Parse: types and lengths --------------------------------------------------------

// How many of the six Parse overloads accept `f`.
int Accepted(const Frame& f) {
  Hello h;
  Config c;
  Duty d;
  Stop s;
  Info i;
  State st;
  return Parse(f, &h) + Parse(f, &c) + Parse(f, &d) + Parse(f, &s) + Parse(f, &i) + Parse(f, &st);
}

TEST(BoardParseTest, RefusesTheWrongType) {
  const Frame duty = Decode(Encode(Duty{.seq = 1, .left = 2, .right = 3}));
  Hello h;
  Config c;
  Stop s;
  Info i;
  State st;
  EXPECT_FALSE(Parse(duty, &h));
  EXPECT_FALSE(Parse(duty, &c));
  EXPECT_FALSE(Parse(duty, &s));
  EXPECT_FALSE(Parse(duty, &i));
  EXPECT_FALSE(Parse(duty, &st));
  // Every message is taken by its own Parse only.
  for (const Wire& w : {Encode(Hello{}), Encode(Config{}), Encode(Duty{}), Encode(Stop{}),
                        Encode(Info{}), Encode(State{})}) {
    EXPECT_EQ(Accepted(Decode(w)), 1);
  }
  // A body long enough for anything but of an unknown type is taken by none.
  const Bytes body(40, 0x11);
  for (const std::uint8_t type : {0x00, 0x05, 0x80, 0x83, 0xFF}) {
    EXPECT_EQ(Accepted(Decode(EncodeFrame(type, body))), 0) << int{type};
  }
}

TEST(BoardParseTest, RefusesAShortBody) {
  Hello h;
  Config c;
  Duty d;
  Info i;
  State st;
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x01, Bytes{})), &h));
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x02, Bytes(kConfigBody - 1, 1))), &c));
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x03, Bytes(kDutyBody - 1, 1))), &d));
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x81, Bytes(kInfoBody - 1, 1))), &i));
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x82, Bytes(kStateBody - 1, 1))), &st));
  EXPECT_FALSE(Parse(Decode(EncodeFrame(0x82, Bytes{})), &st));
  // Exactly the size is enough.
  EXPECT_TRUE(Parse(Decode(EncodeFrame(0x03, Bytes(kDutyBody, 1))), &d));
  EXPECT_TRUE(Parse(Decode(EncodeFrame(0x82, Bytes(kStateBody, 1))), &st));
}

TEST(BoardParseTest, IgnoresSurplusBytes) {
  // DUTY {seq 9, left −2 → FE FF, right 0x1234 → 34 12} and three later bytes.
  Duty d;
  const Frame fd = Decode(EncodeFrame(0x03, Bytes{0x09, 0xFE, 0xFF, 0x34, 0x12, 0xAA, 0x00, 0xBB}));
  EXPECT_EQ(fd.body_size, 8u);
  ASSERT_TRUE(Parse(fd, &d));
  EXPECT_EQ(d.seq, 9);
  EXPECT_EQ(d.left, -2);
  EXPECT_EQ(d.right, 0x1234);

  // STATE's 17 bytes and the largest surplus a frame holds (61 − 17).
  Bytes body = {0x01, 0x00, 0x00, 0x80,  // t_us 0x80000001
                0xFF, 0xFF, 0xFF, 0xFF,  // count_left −1
                0x00, 0x00, 0x00, 0x80,  // count_right INT32_MIN
                0x10, 0x34, 0x12, 0x04, 0x02};
  body.resize(kMaxFrameBytes - 3, 0x5A);
  const Frame fs = Decode(EncodeFrame(0x82, body));
  EXPECT_EQ(fs.body_size, kMaxFrameBytes - 3);
  State s;
  ASSERT_TRUE(Parse(fs, &s));
  EXPECT_EQ(s.t_us, 0x80000001u);
  EXPECT_EQ(s.count_left, -1);
  EXPECT_EQ(s.count_right, std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(s.last_seq, 0x10);
  EXPECT_EQ(s.battery_mv, 0x1234);
  EXPECT_EQ(s.status, kStatusRxError);
  EXPECT_EQ(s.rx_errors, 2);

  Hello h;
  Stop st;
  EXPECT_TRUE(Parse(Decode(EncodeFrame(0x01, Bytes{0x02, 0x03})), &h));
  EXPECT_EQ(h.protocol_version, 2);
  EXPECT_TRUE(Parse(Decode(EncodeFrame(0x04, Bytes{0x00, 0x01})), &st));
}

TEST(BoardParseTest, EncodeFrameMatchesEncode) {
  // A message's Encode is EncodeFrame of its type and body.
  const Wire duty = Encode(Duty{.seq = 0x2A, .left = -10000, .right = 256});
  const Wire frame = EncodeFrame(0x03, Bytes{0x2A, 0xF0, 0xD8, 0x00, 0x01});
  EXPECT_EQ(Of(duty.view()), Of(frame.view()));
}

// ---- FrameDecoder --------------------------------------------------------------------

TEST(BoardFrameDecoderTest, ByteByByteAndConcatenated) {
  std::mt19937 rng(11);
  Bytes stream;
  std::vector<Duty> sent;
  std::vector<State> states;
  for (int i = 0; i < 300; ++i) {
    if (i % 3 == 2) {
      const State s{.t_us = static_cast<std::uint32_t>(rng()),
                    .count_left = static_cast<std::int32_t>(rng()),
                    .count_right = static_cast<std::int32_t>(rng() % 4),
                    .last_seq = static_cast<std::uint8_t>(i)};
      states.push_back(s);
      const Bytes w = Of(Encode(s).view());
      stream.insert(stream.end(), w.begin(), w.end());
    } else {
      const Duty d{.seq = static_cast<std::uint8_t>(i),
                   .left = static_cast<std::int16_t>(rng()),
                   .right = static_cast<std::int16_t>(rng() % 2 ? 0 : rng())};
      sent.push_back(d);
      const Bytes w = Of(Encode(d).view());
      stream.insert(stream.end(), w.begin(), w.end());
    }
  }
  FrameDecoder dec;
  const std::vector<Frame> frames = Feed(dec, stream);
  EXPECT_EQ(dec.errors(), 0u);
  ASSERT_EQ(frames.size(), 300u);
  std::size_t di = 0, si = 0;
  for (const Frame& f : frames) {
    if (f.type == 0x03) {
      Duty d;
      ASSERT_TRUE(Parse(f, &d));
      ASSERT_LT(di, sent.size());
      EXPECT_EQ(d.seq, sent[di].seq);
      EXPECT_EQ(d.left, sent[di].left);
      EXPECT_EQ(d.right, sent[di].right);
      ++di;
    } else {
      State s;
      ASSERT_TRUE(Parse(f, &s));
      ASSERT_LT(si, states.size());
      EXPECT_EQ(s.t_us, states[si].t_us);
      EXPECT_EQ(s.count_left, states[si].count_left);
      EXPECT_EQ(s.count_right, states[si].count_right);
      EXPECT_EQ(s.last_seq, states[si].last_seq);
      ++si;
    }
  }
  EXPECT_EQ(di, sent.size());
  EXPECT_EQ(si, states.size());
}

TEST(BoardFrameDecoderTest, FrameCompletesOnlyAtItsDelimiter) {
  const Wire w = Encode(State{.t_us = 1, .count_left = -1});
  FrameDecoder dec;
  Frame f;
  for (std::size_t i = 0; i + 1 < w.size; ++i) {
    ASSERT_FALSE(dec.Push(w.bytes[i], &f)) << "completed early at byte " << i;
  }
  ASSERT_TRUE(dec.Push(w.bytes[w.size - 1], &f));
  EXPECT_EQ(f.type, 0x82);
  EXPECT_EQ(dec.errors(), 0u);
}

TEST(BoardFrameDecoderTest, GarbageRunsCountedOneEach) {
  const Bytes frame = Of(Encode(Duty{.seq = 3, .left = 100, .right = -100}).view());
  FrameDecoder dec;
  // Two garbage runs, each ended by a 0x00, then a frame.
  std::vector<Frame> frames = Feed(dec, Concat({Of("hello"), {0x00}, Of("noise!"), {0x00}, frame}));
  EXPECT_EQ(dec.errors(), 2u);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].type, 0x03);
  // Garbage between two frames, with repeated delimiters around it.
  frames = Feed(dec, Concat({frame, {0x00, 0x00}, Of("\x7f\x7f\x7f"), {0x00, 0x00, 0x00}, frame}));
  EXPECT_EQ(dec.errors(), 3u);
  EXPECT_EQ(frames.size(), 2u);
}

TEST(BoardFrameDecoderTest, GarbageWithoutDelimiterSpoilsTheNextFrame) {
  // Garbage glued to a frame's start is one bad frame; a sender's leading 0x00 avoids it.
  const Bytes frame = Of(Encode(Stop{}).view());
  FrameDecoder dec;
  EXPECT_TRUE(Feed(dec, Concat({Of("xy"), frame})).empty());
  EXPECT_EQ(dec.errors(), 1u);
  EXPECT_EQ(Feed(dec, Concat({Of("xy"), {0x00}, frame})).size(), 1u);
  EXPECT_EQ(dec.errors(), 2u);
}

TEST(BoardFrameDecoderTest, EmptyFramesAreNotErrors) {
  FrameDecoder dec;
  EXPECT_TRUE(Feed(dec, Bytes{0x00, 0x00, 0x00, 0x00}).empty());
  EXPECT_EQ(dec.errors(), 0u);
  const Bytes frame = Of(Encode(Hello{}).view());
  EXPECT_EQ(Feed(dec, Concat({{0x00}, frame, {0x00}, frame})).size(), 2u);
  EXPECT_EQ(dec.errors(), 0u);
}

TEST(BoardFrameDecoderTest, BadCrcCountedAndNextFrameDecodes) {
  // DUTY's frame (BoardMessageTest.DutyWireBytes) with its CRC's low byte off by one.
  const Bytes bad = {0x05, 0x03, 0x2A, 0xF0, 0xD8, 0x04, 0x01, 0xB4, 0xCD, 0x00};
  const Bytes good = {0x05, 0x03, 0x2A, 0xF0, 0xD8, 0x04, 0x01, 0xB3, 0xCD, 0x00};
  FrameDecoder dec;
  const std::vector<Frame> frames = Feed(dec, Concat({bad, good}));
  EXPECT_EQ(dec.errors(), 1u);
  ASSERT_EQ(frames.size(), 1u);
  Duty d;
  ASSERT_TRUE(Parse(frames[0], &d));
  EXPECT_EQ(d.seq, 0x2A);
  EXPECT_EQ(d.left, -10000);
  EXPECT_EQ(d.right, 256);

  // Every single-bit flip of a body byte is caught (a data byte stays non-zero).
  const Bytes wire = Of(Encode(Info{}).view());
  for (std::size_t i = 0; i + 1 < wire.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes w = wire;
      w[i] = static_cast<std::uint8_t>(w[i] ^ (1u << bit));
      if (w[i] == 0) continue;
      FrameDecoder d2;
      EXPECT_TRUE(Feed(d2, w).empty()) << "byte " << i << " bit " << bit;
      EXPECT_EQ(d2.errors(), 1u);
    }
  }
}

TEST(BoardFrameDecoderTest, BadCobsAndShortFramesCounted) {
  FrameDecoder dec;
  // A code pointing past the end.
  EXPECT_TRUE(Feed(dec, Bytes{0x09, 0x03, 0x2A, 0x00}).empty());
  EXPECT_EQ(dec.errors(), 1u);
  // Fewer than 3 decoded bytes: no room for type and CRC.
  EXPECT_TRUE(Feed(dec, Bytes{0x03, 0xAA, 0xBB, 0x00}).empty());
  EXPECT_TRUE(Feed(dec, Bytes{0x01, 0x00}).empty());  // the empty COBS block
  EXPECT_EQ(dec.errors(), 3u);
  // Two bytes that happen to be a "CRC" of nothing: still too short for a type.
  Bytes tiny = Cobs({0xFF, 0xFF});
  tiny.push_back(0x00);
  EXPECT_TRUE(Feed(dec, tiny).empty());
  EXPECT_EQ(dec.errors(), 4u);
}

TEST(BoardFrameDecoderTest, LargestFrameAndOneByteMore) {
  FrameDecoder dec;
  // type + 61 body bytes + crc = 64: taken.
  Bytes body(kMaxFrameBytes - 3);
  for (std::size_t i = 0; i < body.size(); ++i) body[i] = static_cast<std::uint8_t>(i * 7);
  const Wire w = EncodeFrame(0x42, body);
  EXPECT_EQ(w.size, kMaxFrameBytes + 2);
  std::vector<Frame> frames = Feed(dec, w.view());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].type, 0x42);
  EXPECT_EQ(Of(frames[0].body_view()), body);
  // A 65-byte frame with a correct CRC: dropped and counted.
  Bytes frame = Concat({{0x42}, body, {0x01}});
  const std::uint16_t crc = Crc16(frame);
  frame.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  frame.push_back(static_cast<std::uint8_t>(crc >> 8));
  ASSERT_EQ(frame.size(), kMaxFrameBytes + 1);
  Bytes wire = Cobs(frame);
  wire.push_back(0x00);
  EXPECT_TRUE(Feed(dec, wire).empty());
  EXPECT_EQ(dec.errors(), 1u);
  // Then a frame decodes again.
  EXPECT_EQ(Feed(dec, Encode(Stop{}).view()).size(), 1u);
  EXPECT_EQ(dec.errors(), 1u);
}

TEST(BoardFrameDecoderTest, OverlongRunCountedOnceAndRecovers) {
  for (const std::size_t n :
       {kMaxWireBytes, kMaxWireBytes + 1, std::size_t{500}, std::size_t{5000}}) {
    FrameDecoder dec;
    Frame f;
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_FALSE(dec.Push(0x11, &f));
    }
    EXPECT_EQ(dec.errors(), 0u) << "counted at its delimiter, not before";
    EXPECT_FALSE(dec.Push(0x00, &f));
    EXPECT_EQ(dec.errors(), 1u) << n;
    const std::vector<Frame> frames = Feed(dec, Encode(Duty{.seq = 77}).view());
    ASSERT_EQ(frames.size(), 1u) << n;
    Duty d;
    ASSERT_TRUE(Parse(frames[0], &d));
    EXPECT_EQ(d.seq, 77);
    EXPECT_EQ(dec.errors(), 1u);
  }
}

TEST(BoardFrameDecoderTest, RejectCounts) {
  FrameDecoder dec;
  const std::vector<Frame> frames = Feed(dec, EncodeFrame(0x55, Bytes{1, 2, 3}).view());
  ASSERT_EQ(frames.size(), 1u);  // a valid frame of a type no one knows
  EXPECT_EQ(Accepted(frames[0]), 0);
  EXPECT_EQ(dec.errors(), 0u);
  dec.Reject();
  EXPECT_EQ(dec.errors(), 1u);
  Feed(dec, Bytes{0x42, 0x00});  // and a bad frame on top
  EXPECT_EQ(dec.errors(), 2u);
  dec.Reject();
  EXPECT_EQ(dec.errors(), 3u);
}

TEST(BoardFrameDecoderTest, ResetDropsAPartialFrame) {
  const Wire w = Encode(State{.t_us = 42});
  FrameDecoder dec;
  // Half a frame, then a reconnect.
  Feed(dec, w.view().first(w.size / 2));
  dec.Reset();
  std::vector<Frame> frames = Feed(dec, w.view());
  ASSERT_EQ(frames.size(), 1u);
  State s;
  ASSERT_TRUE(Parse(frames[0], &s));
  EXPECT_EQ(s.t_us, 42u);
  EXPECT_EQ(dec.errors(), 0u);
  // Without the Reset the half and the whole are one bad frame.
  FrameDecoder glued;
  Feed(glued, w.view().first(w.size / 2));
  EXPECT_TRUE(Feed(glued, w.view()).empty());
  EXPECT_EQ(glued.errors(), 1u);
  // Reset also forgets an overflow, and keeps the count.
  Frame f;
  for (int i = 0; i < 200; ++i) dec.Push(0x33, &f);
  dec.Reset();
  EXPECT_EQ(Feed(dec, w.view()).size(), 1u);
  EXPECT_EQ(dec.errors(), 0u);
  dec.Reject();
  dec.Reset();
  EXPECT_EQ(dec.errors(), 1u);
}

// ---- DutyUnits -----------------------------------------------------------------------

TEST(BoardDutyUnitsTest, ScalesRoundsAndClamps) {
  EXPECT_EQ(DutyUnits(0.0), 0);
  EXPECT_EQ(DutyUnits(100.0), 10000);
  EXPECT_EQ(DutyUnits(-100.0), -10000);
  EXPECT_EQ(DutyUnits(50.0), 5000);
  EXPECT_EQ(DutyUnits(-12.34), -1234);
  // Rounding to the nearest unit, halves away from zero (0.125 % = 12.5 units).
  EXPECT_EQ(DutyUnits(0.125), 13);
  EXPECT_EQ(DutyUnits(-0.125), -13);
  EXPECT_EQ(DutyUnits(50.004), 5000);
  EXPECT_EQ(DutyUnits(50.006), 5001);
  EXPECT_EQ(DutyUnits(-0.004), 0);
  // Clamped to full.
  EXPECT_EQ(DutyUnits(100.004), 10000);
  EXPECT_EQ(DutyUnits(150.0), 10000);
  EXPECT_EQ(DutyUnits(-150.0), -10000);
  EXPECT_EQ(DutyUnits(1e300), 10000);
  EXPECT_EQ(DutyUnits(-1e300), -10000);
  // NaN drives nothing.
  EXPECT_EQ(DutyUnits(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(DutyUnits(-std::numeric_limits<double>::quiet_NaN()), 0);
}

}  // namespace
}  // namespace diffctl::board
