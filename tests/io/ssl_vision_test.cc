// Tests of the SSL-Vision decoder and encoder (io/ssl_vision.h, docs/pose-sources.md).
// The datagrams are written from the protobuf encoding rules, not with the generated
// classes: a golden frame byte by byte, the rest with a small writer of this file that
// is itself checked against the golden bytes. So the tests hold the wire format to the
// league's .proto field numbers and types, not merely to a round trip through our own
// copy of them. Then the selection rules (team, id, camera, confidence, the more
// confident of two detections), geometry packets, missing required fields, every prefix
// of a packet, random bytes, the size bound, non-finite numbers, a missing orientation
// and the wrapping of orientations.
#include "io/ssl_vision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <vector>

namespace diffctl {
namespace {

using Bytes = std::vector<std::uint8_t>;

// The golden datagram: a wrapper packet whose detection frame from camera 3 holds one
// yellow robot. A key is the varint (field << 3 | wire type): wire type 0 a varint,
// 1 a 64-bit little-endian double, 2 a length-delimited nested message, 5 a 32-bit
// little-endian float.
const Bytes kGolden = {
    0x0A, 0x39,                    // SSL_WrapperPacket.detection (1, type 2): 57 bytes
    0x08, 0xAC, 0x02,              //   frame_number (1, type 0) = 300 (0x2C | 0x80, 300 >> 7)
    0x11, 0x00, 0x00, 0x10, 0x40,  //   t_capture (2, type 1) = 1700000000.25 s
    0xFC, 0x54, 0xD9, 0x41,        //     (0x41D954FC40100000)
    0x19, 0x00, 0x00, 0x11, 0x40,  //   t_sent (3, type 1) = 1700000000.265625 s
    0xFC, 0x54, 0xD9, 0x41,        //     (0x41D954FC40110000)
    0x20, 0x03,                    //   camera_id (4, type 0) = 3
    0x32, 0x20,                    //   robots_yellow (6, type 2): 32 bytes
    0x0D, 0x00, 0x00, 0x60, 0x3F,  //     confidence (1, type 5) = 0.875f (0x3F600000)
    0x10, 0x05,                    //     robot_id (2, type 0) = 5
    0x1D, 0x00, 0x50, 0x9A, 0x44,  //     x (3, type 5) = 1234.5f mm (0x449A5000)
    0x25, 0x00, 0x90, 0x29, 0xC4,  //     y (4, type 5) = -678.25f mm (0xC4299000)
    0x2D, 0x00, 0x00, 0xA0, 0x3F,  //     orientation (5, type 5) = 1.25f rad (0x3FA00000)
    0x35, 0x00, 0x00, 0x00, 0x00,  //     pixel_x (6, type 5) = 0
    0x3D, 0x00, 0x00, 0x00, 0x00,  //     pixel_y (7, type 5) = 0
};
constexpr double kGoldenCapture = 1700000000.25, kGoldenSent = 1700000000.265625;

// A protobuf message written field by field, by the encoding rules.
class Pb {
 public:
  Pb& Varint(int field, std::uint64_t v) {
    Key(field, 0);
    PutVarint(v);
    return *this;
  }
  Pb& Float(int field, float v) {
    Key(field, 5);
    PutLittleEndian(std::bit_cast<std::uint32_t>(v), 4);
    return *this;
  }
  Pb& Double(int field, double v) {
    Key(field, 1);
    PutLittleEndian(std::bit_cast<std::uint64_t>(v), 8);
    return *this;
  }
  Pb& Message(int field, const Pb& m) { return Raw(field, m.bytes); }
  Pb& Raw(int field, const Bytes& b) {
    Key(field, 2);
    PutVarint(b.size());
    bytes.insert(bytes.end(), b.begin(), b.end());
    return *this;
  }
  Bytes bytes;

 private:
  void Key(int field, int wire_type) {
    PutVarint(static_cast<std::uint64_t>(field) << 3 | static_cast<std::uint64_t>(wire_type));
  }
  void PutVarint(std::uint64_t v) {
    while (v >= 0x80) {
      bytes.push_back(static_cast<std::uint8_t>(v | 0x80));
      v >>= 7;
    }
    bytes.push_back(static_cast<std::uint8_t>(v));
  }
  void PutLittleEndian(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
};

// SSL_DetectionRobot; nullopt leaves an optional field out.
struct Robot {
  float confidence = 0.9f;
  std::optional<std::uint32_t> id = 0;
  float x = 0.0f, y = 0.0f;  // [mm]
  std::optional<float> orientation = 0.0f;
  bool pixels = true;  // the required pixel_x, pixel_y
};

// SSL_DetectionFrame.
struct Frame {
  std::uint32_t frame_number = 1;
  double t_capture = 10.0, t_sent = 10.004;
  bool has_t_sent = true;  // a required field
  std::uint32_t camera_id = 0;
  std::vector<Robot> yellow, blue;
};

Pb RobotMessage(const Robot& r) {
  Pb m;
  m.Float(1, r.confidence);
  if (r.id) m.Varint(2, *r.id);
  m.Float(3, r.x).Float(4, r.y);
  if (r.orientation) m.Float(5, *r.orientation);
  if (r.pixels) m.Float(6, 0.0f).Float(7, 0.0f);
  return m;
}

Pb FrameMessage(const Frame& f) {
  Pb m;
  m.Varint(1, f.frame_number).Double(2, f.t_capture);
  if (f.has_t_sent) m.Double(3, f.t_sent);
  m.Varint(4, f.camera_id);
  for (const Robot& r : f.yellow) m.Message(6, RobotMessage(r));
  for (const Robot& r : f.blue) m.Message(7, RobotMessage(r));
  return m;
}

// SSL_GeometryData with its required field sizes (a Division B field) and no markings.
Pb GeometryMessage() {
  Pb size;
  size.Varint(1, 9000).Varint(2, 6000).Varint(3, 1000).Varint(4, 180).Varint(5, 300);
  Pb geometry;
  geometry.Message(1, size);
  return geometry;
}

Bytes Wrapper(const std::optional<Frame>& frame, bool geometry = false) {
  Pb w;
  if (frame) w.Message(1, FrameMessage(*frame));
  if (geometry) w.Message(2, GeometryMessage());
  return w.bytes;
}

// A frame from camera 0 with one robot, yellow id 0 unless changed.
Frame OneRobot(Robot r = {}) {
  Frame f;
  f.yellow.push_back(r);
  return f;
}

SslDecoded Decode(const Bytes& b, const SslSelect& s = {}) { return DecodeSslVision(b, s); }

SslSelect Select(bool yellow, std::uint32_t id, double min_confidence = 0.0,
                 std::uint64_t cameras = ~0ull) {
  SslSelect s;
  s.yellow = yellow;
  s.robot_id = id;
  s.min_confidence = min_confidence;
  s.cameras = cameras;
  return s;
}

// ---- The wire format -----------------------------------------------------------------

TEST(SslVisionTest, GoldenFrameDecodesToItsValues) {
  const SslDecoded d = Decode(kGolden, Select(true, 5));
  ASSERT_EQ(d.reject, PoseReject::kNone) << PoseRejectName(d.reject);
  EXPECT_FALSE(d.geometry);
  EXPECT_EQ(d.camera_id, 3u);
  EXPECT_EQ(d.frame_number, 300u);
  EXPECT_EQ(d.t_capture_s, kGoldenCapture);
  EXPECT_EQ(d.t_sent_s, kGoldenSent);
  // mm to m: the correctly rounded quotient.
  EXPECT_EQ(d.pose.x, 1234.5 / 1000.0);
  EXPECT_EQ(d.pose.y, -678.25 / 1000.0);
  EXPECT_DOUBLE_EQ(d.pose.x, 1.2345);
  EXPECT_DOUBLE_EQ(d.pose.y, -0.67825);
  EXPECT_EQ(d.pose.h, 1.25);
  EXPECT_EQ(d.confidence, 0.875);
  EXPECT_EQ(d.candidates, 1);
}

TEST(SslVisionTest, TheTestsWriterMatchesTheGoldenBytes) {
  Frame f;
  f.frame_number = 300;
  f.t_capture = kGoldenCapture;
  f.t_sent = kGoldenSent;
  f.camera_id = 3;
  f.yellow.push_back({0.875f, 5, 1234.5f, -678.25f, 1.25f, true});
  EXPECT_EQ(Wrapper(f), kGolden);
}

TEST(SslVisionTest, EncoderWritesTheGoldenBytes) {
  const SslRobotOut robot{5, 1.2345, -0.67825, 1.25, 0.875};
  const Bytes b = EncodeSslDetection(3, 300, kGoldenCapture, kGoldenSent, {&robot, 1}, {});
  EXPECT_EQ(b, kGolden);
}

TEST(SslVisionTest, EncoderRoundTripsBothTeams) {
  const std::vector<SslRobotOut> yellow = {{0, 0.5, 0.25, -1.0, 0.9}, {2, -1.5, 2.0, 3.0, 0.7}};
  const std::vector<SslRobotOut> blue = {{2, 4.0, -3.0, 0.125, 1.0}};
  const Bytes b = EncodeSslDetection(1, 77, 5.5, 5.75, yellow, blue);
  const SslDecoded y2 = Decode(b, Select(true, 2));
  ASSERT_EQ(y2.reject, PoseReject::kNone) << PoseRejectName(y2.reject);
  EXPECT_EQ(y2.camera_id, 1u);
  EXPECT_EQ(y2.frame_number, 77u);
  EXPECT_EQ(y2.t_capture_s, 5.5);
  EXPECT_EQ(y2.t_sent_s, 5.75);
  EXPECT_DOUBLE_EQ(y2.pose.x, -1.5);
  EXPECT_DOUBLE_EQ(y2.pose.y, 2.0);
  EXPECT_NEAR(y2.pose.h, 3.0, 1e-6);  // sent as a float
  EXPECT_NEAR(y2.confidence, 0.7, 1e-7);
  const SslDecoded b2 = Decode(b, Select(false, 2));
  ASSERT_EQ(b2.reject, PoseReject::kNone);
  EXPECT_DOUBLE_EQ(b2.pose.x, 4.0);
  EXPECT_DOUBLE_EQ(b2.pose.y, -3.0);
  EXPECT_EQ(b2.pose.h, 0.125);
  EXPECT_EQ(Decode(b, Select(false, 0)).reject, PoseReject::kWrongRobot);
}

TEST(SslVisionTest, RejectNames) {
  EXPECT_STREQ(PoseRejectName(PoseReject::kNone), "none");
  EXPECT_STREQ(PoseRejectName(PoseReject::kMalformed), "malformed");
  EXPECT_STREQ(PoseRejectName(PoseReject::kOversized), "oversized");
  EXPECT_STREQ(PoseRejectName(PoseReject::kNoDetection), "no_detection");
  EXPECT_STREQ(PoseRejectName(PoseReject::kCamera), "camera");
  EXPECT_STREQ(PoseRejectName(PoseReject::kWrongRobot), "wrong_robot");
  EXPECT_STREQ(PoseRejectName(PoseReject::kLowConfidence), "low_confidence");
  EXPECT_STREQ(PoseRejectName(PoseReject::kNonFinite), "non_finite");
  EXPECT_STREQ(PoseRejectName(PoseReject::kNoOrientation), "no_orientation");
  EXPECT_STREQ(PoseRejectName(static_cast<PoseReject>(200)), "?");
}

// ---- Selection -----------------------------------------------------------------------

TEST(SslVisionTest, WrongTeam) {
  const Bytes b = Wrapper(OneRobot({.id = 4}));
  const SslDecoded d = Decode(b, Select(false, 4));
  EXPECT_EQ(d.reject, PoseReject::kWrongRobot);
  EXPECT_EQ(d.candidates, 0);
  EXPECT_EQ(Decode(b, Select(true, 4)).reject, PoseReject::kNone);
}

TEST(SslVisionTest, WrongId) {
  const Bytes b = Wrapper(OneRobot({.id = 4}));
  EXPECT_EQ(Decode(b, Select(true, 3)).reject, PoseReject::kWrongRobot);
  // A detection whose id the sender did not know is nobody's.
  const SslDecoded d = Decode(Wrapper(OneRobot({.id = std::nullopt})), Select(true, 0));
  EXPECT_EQ(d.reject, PoseReject::kWrongRobot);
  EXPECT_EQ(d.candidates, 0);
}

TEST(SslVisionTest, TheMoreConfidentOfTwoDetectionsWins) {
  const Robot weak{.confidence = 0.6f, .id = 1, .x = 100.0f, .y = 200.0f, .orientation = 0.5f};
  const Robot strong{.confidence = 0.8f, .id = 1, .x = 300.0f, .y = 400.0f, .orientation = -0.5f};
  const Robot other{.confidence = 0.99f, .id = 2, .x = 900.0f, .y = 900.0f, .orientation = 2.0f};
  for (const bool strong_first : {false, true}) {
    Frame f;
    f.yellow = strong_first ? std::vector<Robot>{strong, other, weak}
                            : std::vector<Robot>{weak, other, strong};
    const SslDecoded d = Decode(Wrapper(f), Select(true, 1));
    ASSERT_EQ(d.reject, PoseReject::kNone) << strong_first;
    EXPECT_EQ(d.candidates, 2);
    EXPECT_EQ(d.confidence, 0.8f);
    EXPECT_DOUBLE_EQ(d.pose.x, 0.3);
    EXPECT_DOUBLE_EQ(d.pose.y, 0.4);
    EXPECT_EQ(d.pose.h, -0.5);
  }
  // Of equals, the first.
  Frame f;
  f.yellow = {{.confidence = 0.8f, .id = 1, .x = 1000.0f}, strong};
  const SslDecoded d = Decode(Wrapper(f), Select(true, 1));
  ASSERT_EQ(d.reject, PoseReject::kNone);
  EXPECT_DOUBLE_EQ(d.pose.x, 1.0);
}

TEST(SslVisionTest, BelowMinConfidence) {
  Frame f;
  f.yellow = {{.confidence = 0.3f, .id = 0}, {.confidence = 0.4f, .id = 0}};
  const SslDecoded low = Decode(Wrapper(f), Select(true, 0, 0.5));
  EXPECT_EQ(low.reject, PoseReject::kLowConfidence);
  EXPECT_EQ(low.candidates, 2);
  // One above the bound: it wins, however many are below.
  f.yellow.push_back({.confidence = 0.55f, .id = 0, .x = 20.0f});
  const SslDecoded one = Decode(Wrapper(f), Select(true, 0, 0.5));
  ASSERT_EQ(one.reject, PoseReject::kNone);
  EXPECT_EQ(one.candidates, 3);
  EXPECT_DOUBLE_EQ(one.pose.x, 0.02);
  // Exactly at the bound passes; a NaN confidence never does.
  EXPECT_EQ(Decode(Wrapper(OneRobot({.confidence = 0.5f})), Select(true, 0, 0.5)).reject,
            PoseReject::kNone);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(Decode(Wrapper(OneRobot({.confidence = nan})), Select(true, 0, 0.0)).reject,
            PoseReject::kLowConfidence);
}

TEST(SslVisionTest, CameraNotSelected) {
  Frame f = OneRobot();
  f.camera_id = 3;
  const SslDecoded d = Decode(Wrapper(f), Select(true, 0, 0.0, 0b0111));
  EXPECT_EQ(d.reject, PoseReject::kCamera);
  EXPECT_EQ(d.camera_id, 3u);
  EXPECT_EQ(d.candidates, 0);  // not looked at
  EXPECT_EQ(Decode(Wrapper(f), Select(true, 0, 0.0, 0)).reject, PoseReject::kCamera);
}

TEST(SslVisionTest, CameraSelected) {
  Frame f = OneRobot();
  f.camera_id = 3;
  EXPECT_EQ(Decode(Wrapper(f), Select(true, 0, 0.0, 1ull << 3)).reject, PoseReject::kNone);
  f.camera_id = 63;
  EXPECT_EQ(Decode(Wrapper(f), Select(true, 0, 0.0, 1ull << 63)).reject, PoseReject::kNone);
  // Ids past the mask: used with every camera, not with any other mask.
  f.camera_id = 64;
  EXPECT_EQ(Decode(Wrapper(f), Select(true, 0, 0.0, ~0ull)).reject, PoseReject::kNone);
  EXPECT_EQ(Decode(Wrapper(f), Select(true, 0, 0.0, ~0ull >> 1)).reject, PoseReject::kCamera);
  f.camera_id = 4000000000u;
  EXPECT_EQ(Decode(Wrapper(f)).reject, PoseReject::kNone);
}

// ---- Packets -------------------------------------------------------------------------

TEST(SslVisionTest, GeometryOnlyPacket) {
  const SslDecoded d = Decode(Wrapper(std::nullopt, /*geometry=*/true));
  EXPECT_EQ(d.reject, PoseReject::kNoDetection);
  EXPECT_TRUE(d.geometry);
}

TEST(SslVisionTest, PacketWithBothDetectionAndGeometry) {
  const SslDecoded d = Decode(Wrapper(OneRobot({.x = 500.0f}), /*geometry=*/true));
  ASSERT_EQ(d.reject, PoseReject::kNone);
  EXPECT_TRUE(d.geometry);
  EXPECT_DOUBLE_EQ(d.pose.x, 0.5);
}

TEST(SslVisionTest, EmptyDatagramIsAWrapperWithNothing) {
  const SslDecoded d = Decode(Bytes{});
  EXPECT_EQ(d.reject, PoseReject::kNoDetection);
  EXPECT_FALSE(d.geometry);
}

TEST(SslVisionTest, MissingRequiredFieldIsMalformed) {
  Frame f = OneRobot();
  f.has_t_sent = false;
  EXPECT_EQ(Decode(Wrapper(f)).reject, PoseReject::kMalformed);
  // In a robot (pixel_x, pixel_y), also another team's.
  Frame g = OneRobot();
  g.blue.push_back({.id = 7, .pixels = false});
  EXPECT_EQ(Decode(Wrapper(g)).reject, PoseReject::kMalformed);
  // In the geometry: a field size without boundary_width.
  Pb size;
  size.Varint(1, 9000).Varint(2, 6000).Varint(3, 1000).Varint(4, 180);
  Pb geometry;
  geometry.Message(1, size);
  Pb w;
  w.Message(2, geometry);
  EXPECT_EQ(Decode(w.bytes).reject, PoseReject::kMalformed);
}

TEST(SslVisionTest, TrailingGarbageIsMalformed) {
  for (const Bytes& tail : {Bytes{0x07}, Bytes{0xFF}, Bytes{0x00}, Bytes{0x0A, 0x05, 0x01}}) {
    Bytes b = kGolden;
    b.insert(b.end(), tail.begin(), tail.end());
    EXPECT_EQ(Decode(b, Select(true, 5)).reject, PoseReject::kMalformed) << int{tail[0]};
  }
}

TEST(SslVisionTest, UnknownFieldsAreSkipped) {
  // A later league file may add fields: a well-formed one that we do not know is kept
  // out of the way, as protobuf's compatibility rules have it.
  Bytes b = kGolden;
  const Pb unknown = Pb().Varint(15, 12345).Double(16, 1.0).Raw(17, {1, 2, 3});
  b.insert(b.end(), unknown.bytes.begin(), unknown.bytes.end());
  EXPECT_EQ(Decode(b, Select(true, 5)).reject, PoseReject::kNone);
}

TEST(SslVisionTest, EveryPrefixOfAPacketIsRejectedUnlessItIsAPacket) {
  for (std::size_t n = 0; n < kGolden.size(); ++n) {
    const Bytes prefix(kGolden.begin(), kGolden.begin() + static_cast<std::ptrdiff_t>(n));
    // The empty prefix is a valid, empty wrapper; every other one cuts a message short.
    EXPECT_EQ(Decode(prefix, Select(true, 5)).reject,
              n == 0 ? PoseReject::kNoDetection : PoseReject::kMalformed)
        << "prefix of " << n << " bytes";
  }
  // Detection, then geometry: the prefix that ends with the detection is a packet itself.
  const Frame f = OneRobot({.id = 2, .x = 10.0f});
  const Bytes full = Wrapper(f, /*geometry=*/true);
  const std::size_t detection_only = Wrapper(f).size();
  ASSERT_EQ(Decode(full, Select(true, 2)).reject, PoseReject::kNone);
  for (std::size_t n = 0; n < full.size(); ++n) {
    const Bytes prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    const SslDecoded d = Decode(prefix, Select(true, 2));
    const PoseReject want = n == 0                ? PoseReject::kNoDetection
                            : n == detection_only ? PoseReject::kNone
                                                  : PoseReject::kMalformed;
    EXPECT_EQ(d.reject, want) << "prefix of " << n << " of " << full.size() << " bytes";
    if (d.reject == PoseReject::kNone) {
      EXPECT_FALSE(d.geometry);
    }
  }
}

TEST(SslVisionTest, RandomBytesNeverCrash) {
  std::mt19937 rng(20251222);
  int fixes = 0;
  for (int round = 0; round < 20000; ++round) {
    Bytes b(rng() % 200);
    for (std::uint8_t& x : b) x = static_cast<std::uint8_t>(rng());
    const SslDecoded d = Decode(b);
    ASSERT_LE(static_cast<int>(d.reject), static_cast<int>(PoseReject::kNoOrientation));
    if (d.reject == PoseReject::kNone) {
      ++fixes;
      EXPECT_TRUE(IsFinite(d.pose));
    }
  }
  EXPECT_EQ(fixes, 0);  // a fix needs a detection frame with all its required fields
  // Mutations of a valid packet: one byte changed each time.
  for (std::size_t i = 0; i < kGolden.size(); ++i) {
    for (int v = 0; v < 256; v += 7) {
      Bytes b = kGolden;
      b[i] = static_cast<std::uint8_t>(v);
      const SslDecoded d = Decode(b, Select(true, 5));
      if (d.reject == PoseReject::kNone) {
        EXPECT_TRUE(IsFinite(d.pose));
        EXPECT_GE(d.pose.h, -kPi);
        EXPECT_LT(d.pose.h, kPi);
      }
    }
  }
}

TEST(SslVisionTest, OversizedDatagram) {
  EXPECT_EQ(Decode(Bytes(kMaxDatagramBytes + 1, 0)).reject, PoseReject::kOversized);
  EXPECT_EQ(Decode(Bytes(1 << 20, 0)).reject, PoseReject::kOversized);
  // kMaxDatagramBytes itself is fine: the golden frame padded with an unknown field.
  Bytes b = kGolden;
  // The key of field 19, type 2 (0x9A 0x01), a 3-byte varint length, the padding.
  const std::size_t padding = kMaxDatagramBytes - b.size() - 2 - 3;
  b.push_back(0x9A);
  b.push_back(0x01);
  b.push_back(static_cast<std::uint8_t>(padding | 0x80));
  b.push_back(static_cast<std::uint8_t>((padding >> 7) | 0x80));
  b.push_back(static_cast<std::uint8_t>(padding >> 14));
  b.resize(kMaxDatagramBytes, 0x55);
  ASSERT_EQ(b.size(), kMaxDatagramBytes);
  EXPECT_EQ(Decode(b, Select(true, 5)).reject, PoseReject::kNone);
}

// ---- Numbers -------------------------------------------------------------------------

TEST(SslVisionTest, NaNXIsNonFinite) {
  // The float NaN's bytes written into the golden frame's x.
  Bytes b = kGolden;
  // After the wrapper's key and length, frame_number, t_capture, t_sent, camera_id, the
  // robot's key and length, confidence, robot_id: x's key.
  const std::size_t x_at = 2 + 3 + 9 + 9 + 2 + 2 + 5 + 2;
  ASSERT_EQ(b[x_at], 0x1D);
  const std::uint8_t nan[4] = {0x00, 0x00, 0xC0, 0x7F};  // 0x7FC00000, the quiet NaN
  std::copy(nan, nan + 4, b.begin() + static_cast<std::ptrdiff_t>(x_at + 1));
  const SslDecoded d = Decode(b, Select(true, 5));
  EXPECT_EQ(d.reject, PoseReject::kNonFinite);
  EXPECT_EQ(d.confidence, 0.875);
  EXPECT_EQ(d.candidates, 1);
}

TEST(SslVisionTest, OtherNonFiniteNumbers) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(Decode(Wrapper(OneRobot({.y = -inf}))).reject, PoseReject::kNonFinite);
  EXPECT_EQ(Decode(Wrapper(OneRobot({.orientation = nan}))).reject, PoseReject::kNonFinite);
  EXPECT_EQ(Decode(Wrapper(OneRobot({.orientation = inf}))).reject, PoseReject::kNonFinite);
  Frame f = OneRobot();
  f.t_capture = std::nan("");
  EXPECT_EQ(Decode(Wrapper(f)).reject, PoseReject::kNonFinite);
  f = OneRobot();
  f.t_sent = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Decode(Wrapper(f)).reject, PoseReject::kNonFinite);
  // Only the winner's numbers count: a NaN in another robot's detection does not.
  Frame g = OneRobot({.id = 1, .x = 5.0f});
  g.yellow.push_back({.id = 2, .x = nan});
  EXPECT_EQ(Decode(Wrapper(g), Select(true, 1)).reject, PoseReject::kNone);
}

TEST(SslVisionTest, NoOrientation) {
  const SslDecoded d = Decode(Wrapper(OneRobot({.orientation = std::nullopt})));
  EXPECT_EQ(d.reject, PoseReject::kNoOrientation);
  EXPECT_EQ(d.candidates, 1);
}

TEST(SslVisionTest, OrientationIsWrapped) {
  for (const float o : {4.0f, -4.0f, 7.0f, -10.0f, 3.14159274f, -3.14159274f, 100.0f}) {
    const SslDecoded d = Decode(Wrapper(OneRobot({.orientation = o})));
    ASSERT_EQ(d.reject, PoseReject::kNone) << o;
    EXPECT_GE(d.pose.h, -kPi) << o;
    EXPECT_LT(d.pose.h, kPi) << o;
    EXPECT_NEAR(std::remainder(d.pose.h - static_cast<double>(o), kTwoPi), 0.0, 1e-12) << o;
  }
  EXPECT_NEAR(Decode(Wrapper(OneRobot({.orientation = 4.0f}))).pose.h, 4.0 - kTwoPi, 1e-12);
  // Past about 1e16 rad WrapAngle's floor loses whole turns (1.26e17 gave -16, found by
  // fuzz/ssl_vision_fuzz.cc); the heading stays in range all the same.
  for (const float o : {1.2610079e17f, -1.2610079e17f, 3.0e38f, -3.0e38f, 1e20f}) {
    const SslDecoded d = Decode(Wrapper(OneRobot({.orientation = o})));
    ASSERT_EQ(d.reject, PoseReject::kNone) << o;
    EXPECT_GE(d.pose.h, -kPi) << o;
    EXPECT_LT(d.pose.h, kPi) << o;
  }
  EXPECT_EQ(Decode(Wrapper(OneRobot({.orientation = -3.0f}))).pose.h, -3.0);
}

}  // namespace
}  // namespace diffctl
