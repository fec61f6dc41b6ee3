// Tests of the plain UDP JSON pose stream (io/udp_pose.h, docs/pose-sources.md): every
// field, the optional ones absent, ids, keys diffctl does not know, the malformed cases
// with their error lines, numbers too large for a double, the size bound, the encoder's
// exact text and its round trip, and random or mutated bytes.
#include "io/udp_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace diffctl {
namespace {

UdpPoseDecoded Decode(std::string_view text, std::int64_t want_id = -1) {
  return DecodeUdpPose({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, want_id);
}

// A reject with its one-line reason.
void ExpectReject(std::string_view text, PoseReject want, std::string_view error_has = "") {
  const UdpPoseDecoded d = Decode(text);
  EXPECT_EQ(d.reject, want) << text << " -> " << PoseRejectName(d.reject) << ": " << d.error;
  EXPECT_FALSE(d.error.empty()) << text;
  EXPECT_EQ(d.error.find('\n'), std::string::npos) << d.error;
  EXPECT_NE(d.error.find(error_has), std::string::npos) << text << " -> " << d.error;
}

constexpr std::string_view kAll =
    R"({"t": 12.25, "x": 1.5, "y": -0.25, "h": 0.5, "sigma_xy": 0.002, "sigma_h": 0.01, )"
    R"("id": 3, "t_sent": 12.27})";

TEST(UdpPoseTest, EveryField) {
  const UdpPoseDecoded d = Decode(kAll);
  ASSERT_EQ(d.reject, PoseReject::kNone) << d.error;
  EXPECT_TRUE(d.error.empty());
  EXPECT_EQ(d.t_s, 12.25);
  EXPECT_EQ(d.pose.x, 1.5);
  EXPECT_EQ(d.pose.y, -0.25);
  EXPECT_EQ(d.pose.h, 0.5);
  EXPECT_EQ(d.sigma_xy, 0.002);
  EXPECT_EQ(d.sigma_h, 0.01);
  EXPECT_TRUE(d.has_id);
  EXPECT_EQ(d.id, 3);
  EXPECT_EQ(d.t_sent_s, 12.27);
}

TEST(UdpPoseTest, OptionalFieldsAbsent) {
  const UdpPoseDecoded d = Decode(R"({"t":1,"x":2,"y":3,"h":-1})");
  ASSERT_EQ(d.reject, PoseReject::kNone) << d.error;
  EXPECT_EQ(d.t_s, 1.0);  // integers are numbers too
  EXPECT_EQ(d.pose.x, 2.0);
  EXPECT_EQ(d.pose.y, 3.0);
  EXPECT_EQ(d.pose.h, -1.0);
  EXPECT_TRUE(std::isnan(d.sigma_xy));
  EXPECT_TRUE(std::isnan(d.sigma_h));
  EXPECT_TRUE(std::isnan(d.t_sent_s));
  EXPECT_FALSE(d.has_id);
}

TEST(UdpPoseTest, HeadingIsWrapped) {
  const UdpPoseDecoded d = Decode(R"({"t":0,"x":0,"y":0,"h":4.0})");
  ASSERT_EQ(d.reject, PoseReject::kNone);
  EXPECT_NEAR(d.pose.h, 4.0 - kTwoPi, 1e-15);
  EXPECT_NEAR(Decode(R"({"t":0,"x":0,"y":0,"h":-7.5})").pose.h, -7.5 + kTwoPi, 1e-15);
  // However large: WrapAngle alone leaves the range past about 1e16 rad.
  for (const char* h : {"1.2610078956637389e17", "-1e17", "1e300", "-1.7976931348623157e308"}) {
    const UdpPoseDecoded big = Decode(std::string(R"({"t":0,"x":0,"y":0,"h":)") + h + "}");
    ASSERT_EQ(big.reject, PoseReject::kNone) << h;
    EXPECT_GE(big.pose.h, -kPi) << h;
    EXPECT_LT(big.pose.h, kPi) << h;
  }
}

TEST(UdpPoseTest, UnknownKeysAndWhitespaceAreIgnored) {
  const UdpPoseDecoded d = Decode(
      "\n {\"frame\": \"world\", \"t\": 5, \"meta\": {\"a\": [1, 2, {\"b\": null}]},"
      " \"x\": 1, \"y\": 2, \"h\": 0, \"quality\": true}\r\n");
  ASSERT_EQ(d.reject, PoseReject::kNone) << d.error;
  EXPECT_EQ(d.pose.x, 1.0);
}

TEST(UdpPoseTest, WrongId) {
  const UdpPoseDecoded d = Decode(kAll, 2);
  EXPECT_EQ(d.reject, PoseReject::kWrongRobot);
  EXPECT_EQ(d.id, 3);
  EXPECT_EQ(d.error, "id 3, not 2");
  EXPECT_EQ(Decode(kAll, 3).reject, PoseReject::kNone);
  EXPECT_EQ(Decode(kAll, -1).reject, PoseReject::kNone);  // any id
  // A datagram without "id" is accepted whichever id is wanted.
  EXPECT_EQ(Decode(R"({"t":1,"x":2,"y":3,"h":0})", 7).reject, PoseReject::kNone);
  EXPECT_EQ(Decode(R"({"t":1,"x":2,"y":3,"h":0,"id":0})", 0).reject, PoseReject::kNone);
  EXPECT_EQ(Decode(R"({"t":1,"x":2,"y":3,"h":0,"id":-4})", 4).reject, PoseReject::kWrongRobot);
}

TEST(UdpPoseTest, NotJson) {
  ExpectReject("hello", PoseReject::kMalformed, "not valid JSON at byte");
  ExpectReject("{", PoseReject::kMalformed, "not valid JSON");
  ExpectReject(R"({"t":1,"x":2,"y":3,"h":0)", PoseReject::kMalformed, "not valid JSON");
  ExpectReject(R"({'t':1})", PoseReject::kMalformed, "not valid JSON");
  ExpectReject(R"({"t":NaN,"x":2,"y":3,"h":0})", PoseReject::kMalformed, "not valid JSON");
  ExpectReject("", PoseReject::kMalformed, "empty datagram");
  ExpectReject(std::string_view("{\"t\":1,\0\"x\":2}", 14), PoseReject::kMalformed, "not valid");
}

TEST(UdpPoseTest, NotAnObject) {
  ExpectReject("[1, 2, 3, 4]", PoseReject::kMalformed, "not a JSON object (got an array)");
  ExpectReject("5", PoseReject::kMalformed, "not a JSON object (got a number)");
  ExpectReject("\"t\"", PoseReject::kMalformed, "(got a string)");
  ExpectReject("null", PoseReject::kMalformed, "(got null)");
}

TEST(UdpPoseTest, MissingOrWrongFields) {
  ExpectReject(R"({"t":1,"y":3,"h":0})", PoseReject::kMalformed, "missing \"x\"");
  ExpectReject(R"({"x":1,"y":3,"h":0})", PoseReject::kMalformed, "missing \"t\"");
  ExpectReject(R"({"t":1,"x":1,"y":3})", PoseReject::kMalformed, "missing \"h\"");
  ExpectReject(R"({"t":1,"x":"1","y":3,"h":0})", PoseReject::kMalformed,
               "\"x\" is not a number (got a string)");
  ExpectReject(R"({"t":1,"x":null,"y":3,"h":0})", PoseReject::kMalformed, "(got null)");
  ExpectReject(R"({"t":1,"x":1,"y":[3],"h":0})", PoseReject::kMalformed, "\"y\" is not a number");
  ExpectReject(R"({"t":true,"x":1,"y":3,"h":0})", PoseReject::kMalformed, "(got a boolean)");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"t_sent":"now"})", PoseReject::kMalformed,
               "\"t_sent\" is not a number");
}

TEST(UdpPoseTest, SigmaMustBePositive) {
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"sigma_xy":0})", PoseReject::kMalformed,
               "\"sigma_xy\" must be > 0 [m]");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"sigma_xy":-0.01})", PoseReject::kMalformed,
               "(got -0.01)");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"sigma_h":-1})", PoseReject::kMalformed,
               "\"sigma_h\" must be > 0 [rad]");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"sigma_h":"0.1"})", PoseReject::kMalformed,
               "\"sigma_h\" is not a number");
  EXPECT_EQ(Decode(R"({"t":1,"x":1,"y":3,"h":0,"sigma_xy":1e-300})").reject, PoseReject::kNone);
}

TEST(UdpPoseTest, IdMustBeAnInteger) {
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"id":1.5})", PoseReject::kMalformed,
               "\"id\" is not an integer (got 1.5)");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"id":"3"})", PoseReject::kMalformed, "(got a string)");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"id":18446744073709551615})", PoseReject::kMalformed,
               "out of range");
  const UdpPoseDecoded big = Decode(R"({"t":1,"x":1,"y":3,"h":0,"id":9223372036854775807})");
  ASSERT_EQ(big.reject, PoseReject::kNone) << big.error;
  EXPECT_EQ(big.id, std::numeric_limits<std::int64_t>::max());
}

TEST(UdpPoseTest, TrailingGarbage) {
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0} x)", PoseReject::kMalformed, "not valid JSON");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0}{"t":2,"x":1,"y":3,"h":0})", PoseReject::kMalformed,
               "expected end of input");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0},)", PoseReject::kMalformed, "not valid JSON");
}

TEST(UdpPoseTest, NumbersTooLargeForADoubleAreNonFinite) {
  ExpectReject(R"({"t":1,"x":1e400,"y":3,"h":0})", PoseReject::kNonFinite,
               "\"x\": the number 1e400 is too large for a double");
  ExpectReject(R"({"t":-1e999,"x":1,"y":3,"h":0})", PoseReject::kNonFinite, "\"t\"");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"sigma_h":1e309})", PoseReject::kNonFinite,
               "\"sigma_h\"");
  ExpectReject(R"({"t":1,"x":1,"y":3,"h":0,"extra":[1,{"z":2e308}]})", PoseReject::kNonFinite,
               "\"extra\"");
  // The largest finite double is fine.
  EXPECT_EQ(Decode(R"({"t":1,"x":1.7976931348623157e308,"y":3,"h":0})").reject, PoseReject::kNone);
}

TEST(UdpPoseTest, OversizedDatagram) {
  const std::string line = R"({"t":1,"x":1,"y":3,"h":0})";
  std::string at_limit = line + std::string(kMaxDatagramBytes - line.size(), ' ');
  ASSERT_EQ(at_limit.size(), kMaxDatagramBytes);
  EXPECT_EQ(Decode(at_limit).reject, PoseReject::kNone);
  ExpectReject(at_limit + " ", PoseReject::kOversized, "65508 bytes");
}

TEST(UdpPoseTest, EncoderText) {
  EXPECT_EQ(EncodeUdpPose(12.25, {1.5, -0.25, 0.5}, 0.002, 0.01, 3, 12.27),
            R"({"t":12.25,"x":1.5,"y":-0.25,"h":0.5,"sigma_xy":0.002,"sigma_h":0.01,)"
            R"("id":3,"t_sent":12.27})");
  EXPECT_EQ(EncodeUdpPose(1.0, {0.0, 2.0, -1.0}, NAN, NAN, -1, NAN),
            R"({"t":1.0,"x":0.0,"y":2.0,"h":-1.0})");
  EXPECT_EQ(EncodeUdpPose(1.0, {0.0, 0.0, 0.0}, NAN, 0.5, 0, NAN),
            R"({"t":1.0,"x":0.0,"y":0.0,"h":0.0,"sigma_h":0.5,"id":0})");
  // JSON has no NaN: written as null, which the decoder refuses.
  const std::string bad = EncodeUdpPose(NAN, {0.0, 0.0, 0.0}, NAN, NAN, -1, NAN);
  EXPECT_EQ(bad, R"({"t":null,"x":0.0,"y":0.0,"h":0.0})");
  EXPECT_EQ(Decode(bad).reject, PoseReject::kMalformed);
}

TEST(UdpPoseTest, EncoderRoundTripsExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6), pos(1e-9, 10.0), ang(-kPi, kPi);
  for (int i = 0; i < 2000; ++i) {
    const double t = u(rng), sxy = pos(rng), sh = pos(rng), ts = u(rng);
    const Pose2 p{u(rng), u(rng), ang(rng)};
    const std::int64_t id = static_cast<std::int64_t>(rng() >> 1);
    const UdpPoseDecoded d = Decode(EncodeUdpPose(t, p, sxy, sh, id, ts));
    ASSERT_EQ(d.reject, PoseReject::kNone) << d.error;
    EXPECT_EQ(d.t_s, t);
    EXPECT_EQ(d.pose.x, p.x);
    EXPECT_EQ(d.pose.y, p.y);
    EXPECT_EQ(d.pose.h, WrapAngle(p.h));
    EXPECT_EQ(d.sigma_xy, sxy);
    EXPECT_EQ(d.sigma_h, sh);
    EXPECT_EQ(d.id, id);
    EXPECT_EQ(d.t_sent_s, ts);
  }
}

TEST(UdpPoseTest, RandomAndMutatedBytesNeverCrash) {
  std::mt19937 rng(99);
  for (int round = 0; round < 5000; ++round) {
    std::string s(rng() % 100, '\0');
    for (char& c : s) c = static_cast<char>(rng());
    const UdpPoseDecoded d = Decode(s);
    EXPECT_EQ(d.reject == PoseReject::kNone, d.error.empty());
  }
  const std::string base(kAll);
  const std::string_view alphabet = "{}[],:\"0123456789.eE+-tnfx \\";
  for (std::size_t i = 0; i < base.size(); ++i) {
    for (const char c : alphabet) {
      std::string s = base;
      s[i] = c;
      const UdpPoseDecoded d = Decode(s);
      EXPECT_EQ(d.reject == PoseReject::kNone, d.error.empty()) << s;
      EXPECT_EQ(d.error.find('\n'), std::string::npos) << s;
      if (d.reject == PoseReject::kNone) {
        EXPECT_TRUE(IsFinite(d.pose) && std::isfinite(d.t_s)) << s;
      }
    }
  }
}

}  // namespace
}  // namespace diffctl
