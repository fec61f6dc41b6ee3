// Tests of the command protocol codec (io/protocol.h,
// docs/protocol.md): every malformed request with its message, every command
// parsed with its values, the replies byte for byte, the line framer, the
// token comparison, and a seeded robustness run over random and mutated lines.
#include "io/protocol.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "config/scenario.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

// Default Params (core/params.h): limits.v_max 0.5 m/s, limits.w_max 6 rad/s,
// field x [-2.5, 2.5] m, y [-2, 2] m, planner.max_trajectory_points 1000,
// planner.max_path_points 20000.
const Params kDefaults{};

// Coordinates compare exactly: they are decimal literals that the parser and
// the compiler both round to the nearest double.
ParseResult Parse(std::string_view line, const Params& params = kDefaults) {
  ParseResult r = ParseRequest(line, params);
  // Invariants of every result.
  EXPECT_EQ(r.ok, r.error.empty()) << line;
  EXPECT_EQ(r.error.find('\n'), std::string::npos) << "one-line message: " << r.error;
  return r;
}

// The error of a line that must be rejected.
std::string ErrorOf(std::string_view line, const Params& params = kDefaults) {
  const ParseResult r = Parse(line, params);
  EXPECT_FALSE(r.ok) << "accepted: " << line;
  return r.error;
}

// The request of a line that must be accepted.
Request RequestOf(std::string_view line, const Params& params = kDefaults) {
  ParseResult r = Parse(line, params);
  EXPECT_TRUE(r.ok) << line << " -> " << r.error;
  return r.request;
}

// ---- Valid requests ------------------------------------------------------------------

TEST(ParseRequestTest, SetVelocity) {
  const ParseResult r = Parse(R"({"cmd":"set_velocity","v":0.3,"angle":-1.25,"id":7})");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.id_json, "7");
  EXPECT_EQ(r.request.kind, RequestKind::kMotion);
  const Command& c = r.request.command;
  EXPECT_EQ(c.type, CommandType::kSetVelocity);
  EXPECT_EQ(c.v_mps, 0.3);
  EXPECT_EQ(c.angle_rad, -1.25);
  EXPECT_FALSE(c.has_w);
  EXPECT_FALSE(c.robot_frame);
  EXPECT_TRUE(c.watchdog);  // a live velocity command stops unless renewed
  EXPECT_TRUE(c.points.empty());
  EXPECT_TRUE(r.request.points.empty());
}

TEST(ParseRequestTest, SetVelocityWithTurnRateAndFrame) {
  Request q = RequestOf(R"({"cmd":"set_velocity","v":-0.5,"angle":0,"w":1.5,"frame":"robot"})");
  EXPECT_EQ(q.command.v_mps, -0.5);  // the limit itself is allowed
  EXPECT_EQ(q.command.angle_rad, 0.0);
  EXPECT_TRUE(q.command.has_w);
  EXPECT_EQ(q.command.w_radps, 1.5);
  EXPECT_TRUE(q.command.robot_frame);
  q = RequestOf(R"({"cmd":"set_velocity","v":0.1,"angle":7,"frame":"world"})");
  EXPECT_FALSE(q.command.robot_frame);
  EXPECT_EQ(q.command.angle_rad, 7.0);  // any finite angle: the planner wraps it
}

TEST(ParseRequestTest, SetAngularVelocity) {
  const Request q = RequestOf(R"({"cmd":"set_angular_velocity","w":-6})");
  EXPECT_EQ(q.command.type, CommandType::kSetAngularVelocity);
  EXPECT_EQ(q.command.w_radps, -6.0);
  EXPECT_TRUE(q.command.watchdog);
}

TEST(ParseRequestTest, SetPoint) {
  Request q = RequestOf(R"({"cmd":"set_point","x":1.2,"y":-0.4})");
  EXPECT_EQ(q.command.type, CommandType::kSetPoint);
  EXPECT_EQ(q.command.target.x_m, 1.2);
  EXPECT_EQ(q.command.target.y_m, -0.4);
  EXPECT_FALSE(q.command.target.has_heading);
  EXPECT_EQ(q.command.target.tolerance_m, 0.0);  // 0: supervisor.arrival_tolerance
  EXPECT_FALSE(q.command.watchdog);
  q = RequestOf(R"({"cmd":"set_point","x":-2.5,"y":2,"h":1.57,"tolerance":0.02,"id":"p1"})");
  EXPECT_EQ(q.command.target.x_m, -2.5);  // on the field's edge
  EXPECT_TRUE(q.command.target.has_heading);
  EXPECT_EQ(q.command.target.h_rad, 1.57);
  EXPECT_EQ(q.command.target.tolerance_m, 0.02);
}

TEST(ParseRequestTest, SetTrajectory) {
  const ParseResult r = Parse(
      R"({"cmd":"set_trajectory","points":[[0,0],[1,0.5,3.14],[-1,-1]],"tolerances":[0.01,0.5,1]})");
  ASSERT_TRUE(r.ok) << r.error;
  const Request& q = r.request;
  EXPECT_EQ(q.command.type, CommandType::kSetTrajectory);
  EXPECT_TRUE(q.command.points.empty());  // the receiver binds its own storage
  ASSERT_EQ(q.points.size(), 3u);
  EXPECT_EQ(q.points[0].x_m, 0.0);
  EXPECT_FALSE(q.points[0].has_heading);
  EXPECT_EQ(q.points[1].x_m, 1.0);
  EXPECT_EQ(q.points[1].y_m, 0.5);
  EXPECT_TRUE(q.points[1].has_heading);
  EXPECT_EQ(q.points[1].h_rad, 3.14);
  EXPECT_EQ(q.points[2].y_m, -1.0);
  EXPECT_EQ(q.points[0].tolerance_m, 0.01);
  EXPECT_EQ(q.points[1].tolerance_m, 0.5);
  EXPECT_EQ(q.points[2].tolerance_m, 1.0);
  EXPECT_FALSE(q.command.watchdog);
  // Without tolerances every point has 0 (the default arrival tolerance).
  const Request d = RequestOf(R"({"cmd":"set_trajectory","points":[[0.5,0.5]]})");
  ASSERT_EQ(d.points.size(), 1u);
  EXPECT_EQ(d.points[0].tolerance_m, 0.0);
}

TEST(ParseRequestTest, FollowPath) {
  const Request q = RequestOf(R"({"cmd":"follow_path","v":0.25,"points":[[0,0],[1,0],[1,1]]})");
  EXPECT_EQ(q.command.type, CommandType::kFollowPath);
  EXPECT_EQ(q.command.v_mps, 0.25);
  EXPECT_TRUE(q.command.points.empty());
  ASSERT_EQ(q.points.size(), 3u);
  EXPECT_EQ(q.points[2].x_m, 1.0);
  EXPECT_EQ(q.points[2].y_m, 1.0);
  EXPECT_FALSE(q.points[2].has_heading);
  EXPECT_FALSE(q.command.watchdog);
}

TEST(ParseRequestTest, HaltStatusAuth) {
  Request q = RequestOf(R"({"cmd":"halt"})");
  EXPECT_EQ(q.kind, RequestKind::kMotion);
  EXPECT_EQ(q.command.type, CommandType::kHalt);
  EXPECT_FALSE(q.command.watchdog);
  q = RequestOf(R"({"cmd":"status","id":3})");
  EXPECT_EQ(q.kind, RequestKind::kStatus);
  q = RequestOf(R"({"cmd":"auth","token":"s3cr\u00e9t"})");
  EXPECT_EQ(q.kind, RequestKind::kAuth);
  EXPECT_EQ(q.token, "s3cr\xC3\xA9t");  // the escape decoded to UTF-8
}

TEST(ParseRequestTest, LayoutDoesNotMatter) {
  // Any field order, JSON whitespace anywhere, a '\r\n' line ending.
  Request q =
      RequestOf(" { \"id\" : 1 ,\t\"angle\":0.5, \"v\" : 0.2, \"cmd\" : \"set_velocity\" } \r");
  EXPECT_EQ(q.command.v_mps, 0.2);
  EXPECT_EQ(q.command.angle_rad, 0.5);
  // Integers and exponents are numbers like any other.
  q = RequestOf(R"({"cmd":"set_point","x":1,"y":-15E-1})");
  EXPECT_EQ(q.command.target.x_m, 1.0);
  EXPECT_EQ(q.command.target.y_m, -1.5);
}

TEST(ParseRequestTest, OnlyOneTrailingCarriageReturnIsStripped) {
  EXPECT_TRUE(Parse("{\"cmd\":\"halt\"}\r").ok);
  // A second '\r' is JSON whitespace before the first: still fine.
  EXPECT_TRUE(Parse("{\"cmd\":\"halt\"}\r\r").ok);
  // A '\r' alone is an empty line.
  EXPECT_THAT(ErrorOf("\r"), HasSubstr("empty line"));
}

// ---- Ids -----------------------------------------------------------------------------

TEST(ParseRequestTest, IdsAreEchoedCompactly) {
  EXPECT_EQ(Parse(R"({"cmd":"halt","id": 42})").id_json, "42");
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":-3})").id_json, "-3");
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":1.5})").id_json, "1.5");
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":18446744073709551615})").id_json, "18446744073709551615");
  EXPECT_EQ(Parse(R"({"cmd":"halt","id": "abc"})").id_json, "\"abc\"");
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":""})").id_json, "\"\"");
  // Escapes are re-serialised: the echo is one line whatever the id holds.
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":"a\nb\u00e9"})").id_json, "\"a\\nb\xC3\xA9\"");
  EXPECT_EQ(Parse(R"({"cmd":"halt"})").id_json, "");
  const std::string id64(64, 'x');
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":")" + id64 + "\"}").id_json, "\"" + id64 + "\"");
}

TEST(ParseRequestTest, BadIds) {
  const std::string rule = "halt: field 'id' must be a number or a string of at most 64 bytes";
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":{"a":1}})"), HasSubstr(rule + " (got an object"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":[1]})"), HasSubstr(rule + " (got an array: [1])"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":true})"), HasSubstr(rule + " (got a boolean: true)"));
  // null is not "no id": a client leaves the id out for none.
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":null})"),
              HasSubstr(rule + " (got null; leave the id out for none)"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":")" + std::string(65, 'x') + "\"}"),
              HasSubstr(rule + " (got a string of 65 bytes)"));
  // Without a known command there is no prefix.
  EXPECT_THAT(ErrorOf(R"({"id":false})"),
              StartsWith("field 'id' must be a number or a string of at most 64 bytes"));
  // A bad id is not echoed.
  EXPECT_EQ(Parse(R"({"cmd":"halt","id":[1]})").id_json, "");
}

TEST(ParseRequestTest, IdIsEchoedWhenTheRequestFailsLater) {
  ParseResult r = Parse(R"({"cmd":"set_velocity","v":9,"angle":0,"id":"a1"})");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.id_json, "\"a1\"");
  r = Parse(R"({"cmd":"nope","id":5})");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.id_json, "5");
  r = Parse(R"({"id":5})");
  EXPECT_THAT(r.error, HasSubstr("missing field 'cmd'"));
  EXPECT_EQ(r.id_json, "5");
  // Read before the number that overflows: echoed; the line was a JSON object.
  r = Parse(R"({"id":6,"cmd":"set_velocity","v":1e999,"angle":0})");
  EXPECT_THAT(r.error, HasSubstr("not a finite number"));
  EXPECT_EQ(r.id_json, "6");
  // Not JSON: nothing is echoed.
  r = Parse(R"({"id":7,"cmd":"halt")");
  EXPECT_THAT(r.error, HasSubstr("not valid JSON"));
  EXPECT_EQ(r.id_json, "");
}

// ---- Bytes before JSON ---------------------------------------------------------------

TEST(ParseRequestTest, EmptyLines) {
  const std::string expected = "empty line: expected a JSON object such as {\"cmd\": \"status\"}";
  EXPECT_EQ(ErrorOf(""), expected);
  EXPECT_EQ(ErrorOf("  \t "), expected);
  EXPECT_EQ(ErrorOf("\r"), expected);
}

// A valid halt padded with spaces to `n` bytes.
std::string HaltOfLength(std::size_t n) {
  std::string line = R"({"cmd":"halt"})";
  line.insert(line.size() - 1, n - line.size(), ' ');
  return line;
}

TEST(ParseRequestTest, LineLength) {
  // server.max_line_bytes: the default holds a follow_path of 20 000 points.
  EXPECT_TRUE(Parse(HaltOfLength(kDefaultMaxLineBytes)).ok);
  EXPECT_THAT(ErrorOf(HaltOfLength(kDefaultMaxLineBytes + 1)),
              HasSubstr("line is 1048577 bytes; at most 1048576 allowed"));
  Params short_lines;
  short_lines.server.max_line_bytes = 4096;
  EXPECT_TRUE(Parse(HaltOfLength(4096), short_lines).ok);
  EXPECT_EQ(ErrorOf(HaltOfLength(4097), short_lines),
            "line is 4097 bytes; at most 4096 allowed (server.max_line_bytes)");
  // The '\r' counts, as in LineFramer.
  EXPECT_EQ(ErrorOf(HaltOfLength(4096) + "\r", short_lines),
            "line is 4097 bytes; at most 4096 allowed (server.max_line_bytes)");
  EXPECT_THAT(ErrorOf(std::string(100000, '{'), short_lines), HasSubstr("line is 100000 bytes"));
}

TEST(ParseRequestTest, NulBytes) {
  using namespace std::string_literals;
  EXPECT_THAT(ErrorOf("{\"cmd\":\"ha\0lt\"}"s), HasSubstr("NUL byte at byte 11"));
  EXPECT_THAT(ErrorOf("\0"s), HasSubstr("NUL byte at byte 1"));
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\"}\0"s), HasSubstr("NUL byte at byte 15"));
}

TEST(ParseRequestTest, Nesting) {
  EXPECT_THAT(ErrorOf(R"({"a":[[[[1]]]]})"), HasSubstr("nested deeper than 4 levels"));
  EXPECT_THAT(ErrorOf(std::string(3000, '[')), HasSubstr("nested deeper than 4 levels"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","x":{"a":{"b":{"c":{}}}}})"),
              HasSubstr("nested deeper than 4 levels"));
  // Four levels pass the scan (and fail as an unknown field); brackets in
  // strings do not count.
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","x":[[[1]]]})"), HasSubstr("halt: unknown field 'x'"));
  EXPECT_TRUE(Parse(R"({"cmd":"halt","id":"[[[[[{{{{\"[["})").ok);
}

// ---- JSON ----------------------------------------------------------------------------

TEST(ParseRequestTest, NotJson) {
  EXPECT_THAT(ErrorOf("hello"), StartsWith("not valid JSON at byte 1"));
  EXPECT_THAT(ErrorOf("{'cmd':'halt'}"), StartsWith("not valid JSON at byte 2"));
  EXPECT_THAT(ErrorOf("{cmd: halt}"), HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt",})"), HasSubstr("not valid JSON at byte 15"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt"} x)"), HasSubstr("expected end of input"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt"}{"cmd":"halt"})"), HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":+1,"y":0})"), HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":.5,"y":0})"), HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":0x10,"y":0})"), HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\" /* c */}"), HasSubstr("not valid JSON"));
  // Every JSON message says what a request looks like.
  EXPECT_THAT(ErrorOf("hello"), HasSubstr("such as {\"cmd\": \"status\"}"));
}

TEST(ParseRequestTest, TruncatedJson) {
  const std::string error = ErrorOf(R"({"cmd":"set_point","x":1)");
  EXPECT_THAT(error, StartsWith("not valid JSON at byte 25"));
  EXPECT_THAT(error, HasSubstr("unexpected end of input"));
  EXPECT_THAT(error, HasSubstr("the line ends before the JSON object does"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"hal)"), HasSubstr("the line ends before the JSON object does"));
  EXPECT_THAT(ErrorOf("{"), HasSubstr("the line ends before the JSON object does"));
}

TEST(ParseRequestTest, NonFiniteLiterals) {
  for (const char* literal : {"NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"}) {
    const std::string line =
        std::string(R"({"cmd":"set_velocity","v":)") + literal + R"(,"angle":0})";
    const std::string error = ErrorOf(line);
    EXPECT_THAT(error, StartsWith("not valid JSON at byte 2")) << literal;  // 27 or 28
    EXPECT_THAT(error, HasSubstr("NaN and Infinity are not JSON numbers")) << literal;
  }
  // In a string it is only text.
  EXPECT_THAT(ErrorOf(R"({"cmd":"NaN"})"), StartsWith("unknown command 'NaN'"));
}

TEST(ParseRequestTest, NumbersThatOverflowADouble) {
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":1e999,"angle":0})"),
            "set_velocity: field 'v': 1e999 is not a finite number (it overflows a double)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":0.1,"angle":-1e999})"),
            "set_velocity: field 'angle': -1e999 is not a finite number (it overflows a double)");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,1e400]]})"),
              HasSubstr("set_trajectory: field 'points': 1e400 is not a finite number"));
  // Before "cmd" the command is not known yet.
  EXPECT_EQ(ErrorOf(R"({"v":1e999,"cmd":"set_velocity","angle":0})"),
            "field 'v': 1e999 is not a finite number (it overflows a double)");
  EXPECT_THAT(ErrorOf("-1e999"), HasSubstr("-1e999 is not a finite number"));
  // Large but finite is a range question for ValidateCommand.
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_velocity","v":1e308,"angle":0})"),
              HasSubstr("set_velocity: v = 1e+308 m/s is outside [-0.5, 0.5] m/s"));
}

TEST(ParseRequestTest, InvalidUtf8) {
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\",\"id\":\"\xFF\"}"), HasSubstr("invalid UTF-8"));
  EXPECT_THAT(ErrorOf("{\"cmd\":\"auth\",\"token\":\"ab\xC3(\"}"), HasSubstr("invalid UTF-8"));
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\",\"\xC3\":1}"), HasSubstr("invalid UTF-8"));  // a key
  EXPECT_THAT(ErrorOf("{\"cmd\":\"set_point\xE2\x82\"}"), HasSubstr("invalid UTF-8"));
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\",\"id\":\"\xC0\x80\"}"),  // an overlong NUL
              HasSubstr("invalid UTF-8"));
  // The message itself is printable ASCII: bytes shown as \xNN.
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\",\"id\":\"\xFF\"}"), HasSubstr("\\xFF"));
  // Escaped surrogates must pair.
  EXPECT_THAT(ErrorOf(R"({"cmd":"halt","id":"\ud800"})"), HasSubstr("not valid JSON"));
  // Valid UTF-8 is fine anywhere in strings.
  EXPECT_TRUE(Parse("{\"cmd\":\"halt\",\"id\":\"r\xC3\xB6\xE2\x82\xAC\xF0\x9F\xA4\x96\"}").ok);
}

TEST(ParseRequestTest, ControlCharactersInStrings) {
  EXPECT_THAT(ErrorOf("{\"cmd\":\"halt\",\"id\":\"a\tb\"}"), HasSubstr("must be escaped"));
}

TEST(ParseRequestTest, TopLevelMustBeAnObject) {
  const std::string expected = "expected a JSON object such as {\"cmd\": \"status\"} (got ";
  EXPECT_EQ(ErrorOf(R"([{"cmd":"halt"}])"), expected + "an array)");
  EXPECT_EQ(ErrorOf(R"("halt")"), expected + "a string)");
  EXPECT_EQ(ErrorOf("12"), expected + "a number)");
  EXPECT_EQ(ErrorOf("-0.5"), expected + "a number)");
  EXPECT_EQ(ErrorOf("true"), expected + "a boolean)");
  EXPECT_EQ(ErrorOf("null"), expected + "null)");
}

TEST(ParseRequestTest, DuplicateFields) {
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":0.1,"v":0.2,"angle":0})"),
            "set_velocity: field 'v' appears twice (each field at most once)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"halt","cmd":"status"})"),
            "halt: field 'cmd' appears twice (each field at most once)");
  // An id before the duplicate is echoed; a duplicated id is not.
  ParseResult r = Parse(R"({"id":1,"cmd":"halt","x":1,"x":2})");
  EXPECT_EQ(r.id_json, "1");
  r = Parse(R"({"cmd":"halt","id":1,"id":2})");
  EXPECT_THAT(r.error, HasSubstr("field 'id' appears twice"));
  EXPECT_EQ(r.id_json, "");
}

// ---- cmd and fields ------------------------------------------------------------------

// What a live node takes (the default receiver); a replay takes its timeline instead.
const char kCommandList[] =
    "set_velocity, set_angular_velocity, set_point, set_trajectory, follow_path, halt, status, "
    "auth";
const char kReplayCommandList[] = "status, auth, replay_seek, replay_speed";

TEST(ParseRequestTest, CommandListsNameWhatTheReceiverTakes) {
  const ParseResult live = ParseRequest(R"({"cmd":"stop"})", kDefaults, Receiver::kLive);
  EXPECT_EQ(live.error, std::string("unknown command 'stop' (allowed: ") + kCommandList + ")");
  EXPECT_THAT(live.error, Not(HasSubstr("replay_")));
  const ParseResult replay = ParseRequest(R"({"cmd":"stop"})", kDefaults, Receiver::kReplay);
  EXPECT_EQ(replay.error,
            std::string("unknown command 'stop' (allowed: ") + kReplayCommandList + ")");
  EXPECT_EQ(ParseRequest("{}", kDefaults, Receiver::kReplay).error,
            std::string("missing field 'cmd' (a request is {\"cmd\": NAME, ...} with NAME one "
                        "of: ") +
                kReplayCommandList + ")");
  // Each is still parsed, so that the server says why it does not take it.
  EXPECT_TRUE(ParseRequest(R"({"cmd":"replay_seek","t":1})", kDefaults, Receiver::kLive).ok);
  EXPECT_TRUE(ParseRequest(R"({"cmd":"halt"})", kDefaults, Receiver::kReplay).ok);
}

TEST(ParseRequestTest, Cmd) {
  EXPECT_EQ(
      ErrorOf("{}"),
      std::string("missing field 'cmd' (a request is {\"cmd\": NAME, ...} with NAME one of: ") +
          kCommandList + ")");
  EXPECT_EQ(ErrorOf(R"({"cmd":5})"), std::string("field 'cmd' must be a string, one of: ") +
                                         kCommandList + " (got a number: 5)");
  EXPECT_THAT(ErrorOf(R"({"cmd":null})"), HasSubstr("(got null)"));
  EXPECT_THAT(ErrorOf(R"({"cmd":["halt"]})"), HasSubstr("(got an array: [\"halt\"])"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"stop"})"),
            std::string("unknown command 'stop' (allowed: ") + kCommandList + ")");
  EXPECT_THAT(ErrorOf(R"({"cmd":"HALT"})"), StartsWith("unknown command 'HALT'"));  // exact case
  EXPECT_THAT(ErrorOf(R"({"cmd":"set-velocity"})"), StartsWith("unknown command"));
  // A long or odd name is shown clipped and escaped, on one line.
  EXPECT_THAT(ErrorOf(R"({"cmd":"a\nb"})"), StartsWith("unknown command 'a\\nb'"));
  EXPECT_THAT(ErrorOf(R"({"cmd":")" + std::string(500, 'z') + "\"}"), HasSubstr("zzz...'"));
}

TEST(ParseRequestTest, UnknownFields) {
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":0.1,"angle":0,"speed":1})"),
            "set_velocity: unknown field 'speed' (allowed: cmd, v, angle, w, frame, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_angular_velocity","w":1,"v":0})"),
            "set_angular_velocity: unknown field 'v' (allowed: cmd, w, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_point","x":0,"y":0,"heading":1})"),
            "set_point: unknown field 'heading' (allowed: cmd, x, y, h, tolerance, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,0]],"v":0.2})"),
            "set_trajectory: unknown field 'v' (allowed: cmd, points, tolerances, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","points":[[0,0],[1,0]],"v":0.2,"tolerances":[1,1]})"),
            "follow_path: unknown field 'tolerances' (allowed: cmd, points, v, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"halt","now":true})"),
            "halt: unknown field 'now' (allowed: cmd, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"status","verbose":1})"),
            "status: unknown field 'verbose' (allowed: cmd, id)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth","token":"x","user":"me"})"),
            "auth: unknown field 'user' (allowed: cmd, token, id)");
  // `t` is a scenario field (simulated time), not a protocol one.
  EXPECT_THAT(ErrorOf(R"({"t":0,"cmd":"halt"})"), HasSubstr("halt: unknown field 't'"));
  // Case matters.
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","X":0,"y":0})"), HasSubstr("unknown field 'X'"));
}

TEST(ParseRequestTest, MissingFields) {
  EXPECT_EQ(
      ErrorOf(R"({"cmd":"set_velocity","v":0.1})"),
      "set_velocity: missing required field 'angle' (required: v, angle; optional: w, frame)");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_velocity","angle":0.1})"),
              HasSubstr("set_velocity: missing required field 'v'"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_angular_velocity"})"),
            "set_angular_velocity: missing required field 'w' (required: w)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_point","y":0})"),
            "set_point: missing required field 'x' (required: x, y; optional: h, tolerance)");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":0})"), HasSubstr("missing required field 'y'"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory"})"),
            "set_trajectory: missing required field 'points' (required: points; optional: "
            "tolerances)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","points":[[0,0],[1,1]]})"),
            "follow_path: missing required field 'v' (required: points, v)");
  EXPECT_THAT(ErrorOf(R"({"cmd":"follow_path","v":0.1})"),
              HasSubstr("missing required field 'points'"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth"})"), "auth: missing required field 'token' (required: token)");
}

TEST(ParseRequestTest, NumberFieldsOfTheWrongType) {
  const std::string head = R"({"cmd":"set_velocity","angle":0,"v":)";
  const std::string rule = "set_velocity: field 'v' must be a number [m/s] (got ";
  EXPECT_EQ(ErrorOf(head + R"("0.3"})"), rule + "a string: \"0.3\")");
  EXPECT_EQ(ErrorOf(head + "true}"), rule + "a boolean: true)");
  EXPECT_EQ(ErrorOf(head + "null}"), rule + "null)");
  EXPECT_EQ(ErrorOf(head + "[0.3]}"), rule + "an array: [0.3])");
  EXPECT_EQ(ErrorOf(head + R"({"value":0.3}})"), rule + "an object: {\"value\":0.3})");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_velocity","v":0,"angle":"north"})"),
              HasSubstr("field 'angle' must be a number [rad] (got a string: \"north\")"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_velocity","v":0,"angle":0,"w":false})"),
              HasSubstr("field 'w' must be a number [rad/s] (got a boolean: false)"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_angular_velocity","w":"1"})"),
              HasSubstr("set_angular_velocity: field 'w' must be a number [rad/s]"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":[1],"y":0})"),
              HasSubstr("set_point: field 'x' must be a number [m] (got an array: [1])"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":1,"y":{}})"),
              HasSubstr("set_point: field 'y' must be a number [m] (got an object: {})"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_point","x":1,"y":0,"h":"1"})"),
              HasSubstr("set_point: field 'h' must be a number [rad]"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"follow_path","points":[[0,0],[1,0]],"v":"fast"})"),
              HasSubstr("follow_path: field 'v' must be a number [m/s] (got a string: \"fast\")"));
  // A long value is clipped in the message.
  EXPECT_THAT(ErrorOf(head + "\"" + std::string(300, 'a') + "\"}"), HasSubstr("aaa...)"));
}

TEST(ParseRequestTest, Frame) {
  const std::string head = R"({"cmd":"set_velocity","v":0,"angle":0,"frame":)";
  const std::string rule = "set_velocity: field 'frame' must be \"world\" or \"robot\" (got ";
  EXPECT_EQ(ErrorOf(head + R"("left"})"), rule + "a string: \"left\")");
  EXPECT_EQ(ErrorOf(head + R"("Robot"})"), rule + "a string: \"Robot\")");
  EXPECT_EQ(ErrorOf(head + "1}"), rule + "a number: 1)");
  EXPECT_EQ(ErrorOf(head + "null}"), rule + "null)");
}

TEST(ParseRequestTest, Tolerance) {
  const std::string head = R"({"cmd":"set_point","x":0,"y":0,"tolerance":)";
  // One rule, (0, 1] m, and one message for 0 and 2 alike.
  const std::string rule = " m is outside (0, 1] m (leave it out for supervisor.arrival_tolerance)";
  EXPECT_EQ(ErrorOf(head + "0}"), "set_point: tolerance = 0" + rule);
  EXPECT_EQ(ErrorOf(head + "2}"), "set_point: tolerance = 2" + rule);
  EXPECT_EQ(ErrorOf(head + "-0.01}"), "set_point: tolerance = -0.01" + rule);
  EXPECT_EQ(ErrorOf(head + "1.5}"), "set_point: tolerance = 1.5" + rule);
  EXPECT_THAT(ErrorOf(head + "\"0.1\"}"),
              HasSubstr("field 'tolerance' must be a number [m] (got a string"));
  const Request r = RequestOf(head + "1}");
  EXPECT_EQ(r.command.target.tolerance_m, 1.0);
  EXPECT_TRUE(r.command.target.has_tolerance);
  EXPECT_FALSE(RequestOf(R"({"cmd":"set_point","x":0,"y":0})").command.target.has_tolerance);
}

TEST(ParseRequestTest, Points) {
  const std::string xyh = "a point [x, y] or [x, y, h] [m, m, rad]";
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":{"x":0}})"),
            "set_trajectory: field 'points' must be a list of points, each " + xyh +
                " (got an object: {\"x\":0})");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":"0,0"})"),
              HasSubstr("field 'points' must be a list of points"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[0,0]})"),
              HasSubstr("field 'points[0]' must be " + xyh + " (got a number: 0)"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,0],[1]]})"),
            "set_trajectory: field 'points[1]' must be " + xyh + " (got an array: [1])");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,0,0,0]]})"),
              HasSubstr("field 'points[0]' must be " + xyh));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[[]]})"),
              HasSubstr("field 'points[0]' must be " + xyh + " (got an array: [])"));
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,"1"]]})"),
            "set_trajectory: field 'points[0][1]' must be a number [m] (got a string: \"1\")");
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,1,null]]})"),
              HasSubstr("field 'points[0][2]' must be a number [rad] (got null)"));
  EXPECT_THAT(ErrorOf(R"({"cmd":"set_trajectory","points":[{"x":0,"y":0}]})"),
              HasSubstr("field 'points[0]' must be"));
  // follow_path: positions only.
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[[0,0],[1,0,0]]})"),
            "follow_path: field 'points[1]' must be a point [x, y] [m] (got an array: [1,0,0])");
  EXPECT_THAT(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[[0,0],[true,0]]})"),
              HasSubstr("follow_path: field 'points[1][0]' must be a number [m]"));
}

TEST(ParseRequestTest, Tolerances) {
  const std::string head = R"({"cmd":"set_trajectory","points":[[0,0],[1,1]],"tolerances":)";
  EXPECT_EQ(ErrorOf(head + "0.1}"),
            "set_trajectory: field 'tolerances' must be a list of numbers [m], one per point (got "
            "a number: 0.1)");
  EXPECT_EQ(ErrorOf(head + "[0.1]}"),
            "set_trajectory: field 'tolerances' has 1 number but points has 2 points (one "
            "tolerance per point)");
  EXPECT_THAT(ErrorOf(head + "[0.1,0.1,0.1]}"), HasSubstr("has 3 numbers but points has 2"));
  EXPECT_EQ(ErrorOf(head + "[0.1,0]}"),
            "set_trajectory: points[1].tolerance = 0 m is outside (0, 1] m (leave it out for "
            "supervisor.arrival_tolerance)");
  EXPECT_THAT(ErrorOf(head + "[\"a\",0.1]}"),
              HasSubstr("field 'tolerances[0]' must be a number [m] (got a string: \"a\")"));
  EXPECT_EQ(ErrorOf(head + "[0.1,2]}"),
            "set_trajectory: points[1].tolerance = 2 m is outside (0, 1] m (leave it out for "
            "supervisor.arrival_tolerance)");
}

TEST(ParseRequestTest, Token) {
  const std::string rule = "auth: field 'token' must be a string of 1 to 256 bytes (got ";
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth","token":12345})"), rule + "a number)");  // not echoed
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth","token":["x"]})"), rule + "an array)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth","token":""})"), rule + "a string of 0 bytes)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"auth","token":")" + std::string(257, 'k') + "\"}"),
            rule + "a string of 257 bytes)");
  EXPECT_EQ(RequestOf(R"({"cmd":"auth","token":")" + std::string(256, 'k') + "\"}").token,
            std::string(256, 'k'));
}

// ---- Values out of range (ValidateCommand) ------------------------------------------

TEST(ParseRequestTest, OutOfRange) {
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":0.51,"angle":0})"),
            "set_velocity: v = 0.51 m/s is outside [-0.5, 0.5] m/s (limits.v_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_velocity","v":0.1,"angle":0,"w":-7})"),
            "set_velocity: w = -7 rad/s is outside [-6, 6] rad/s (limits.w_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_angular_velocity","w":6.5})"),
            "set_angular_velocity: w = 6.5 rad/s is outside [-6, 6] rad/s (limits.w_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_point","x":2.6,"y":0})"),
            "set_point: x = 2.6 m is outside the field [-2.5, 2.5] m (field.x_min..field.x_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_point","x":0,"y":-2.1})"),
            "set_point: y = -2.1 m is outside the field [-2, 2] m (field.y_min..field.y_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,0],[0,3,0]]})"),
            "set_trajectory: points[1].y = 3 m is outside the field [-2, 2] m "
            "(field.y_min..field.y_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[[0,0],[-3,0]]})"),
            "follow_path: points[1].x = -3 m is outside the field [-2.5, 2.5] m "
            "(field.x_min..field.x_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0,"points":[[0,0],[1,0]]})"),
            "follow_path: v = 0 m/s is outside (0, 0.5] m/s (limits.v_max)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[[0,0],[0,0]]})"),
            "follow_path: points 0 and 1 coincide");
}

TEST(ParseRequestTest, PointCounts) {
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[]})"),
            "set_trajectory: needs at least one point");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[]})"),
            "follow_path: needs at least 2 points (got 0)");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.2,"points":[[0,0]]})"),
            "follow_path: needs at least 2 points (got 1)");
  // The default capacities (1000 and 20000 points) are beyond what a
  // 4096-byte line holds: smaller capacities show the check.
  Params small;
  small.planner.max_trajectory_points = 3;
  small.planner.max_path_points = 2;
  EXPECT_TRUE(Parse(R"({"cmd":"set_trajectory","points":[[0,0],[1,0],[1,1]]})", small).ok);
  EXPECT_EQ(ErrorOf(R"({"cmd":"set_trajectory","points":[[0,0],[1,0],[1,1],[0,1]]})", small),
            "set_trajectory: 4 points exceed planner.max_trajectory_points = 3");
  EXPECT_EQ(ErrorOf(R"({"cmd":"follow_path","v":0.1,"points":[[0,0],[1,0],[1,1]]})", small),
            "follow_path: 3 points exceed planner.max_path_points = 2");
  // The most points a line holds, with the defaults: accepted.
  std::string line = R"({"cmd":"set_trajectory","points":[)";
  int n = 0;
  while (line.size() + 8 < 4096) line += (n++ ? ",[0,0]" : "[0,0]");
  line += "]}";
  const ParseResult r = Parse(line);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.request.points.size(), static_cast<std::size_t>(n));
}

TEST(ParseRequestTest, MessagesStartWithTheCommand) {
  for (const char* line : {
           R"({"cmd":"set_velocity","v":"x","angle":0})",
           R"({"cmd":"set_velocity","v":1,"angle":0})",
           R"({"cmd":"set_point","x":0})",
           R"({"cmd":"set_trajectory","points":[[0]]})",
           R"({"cmd":"follow_path","points":[[0,0],[1,1]],"v":-1})",
           R"({"cmd":"halt","x":0})",
           R"({"cmd":"status","id":{}})",
           R"({"cmd":"auth","token":0})",
       }) {
    const std::string error = ErrorOf(line);
    const std::string name = nlohmann::json::parse(line)["cmd"].get<std::string>();
    EXPECT_THAT(error, StartsWith(name + ": ")) << line;
  }
}

// ---- Replies -------------------------------------------------------------------------

TEST(EncodeTest, Ok) {
  EXPECT_EQ(EncodeOk(""), "{\"ok\":true}\n");
  EXPECT_EQ(EncodeOk("7"), "{\"ok\":true,\"id\":7}\n");
  EXPECT_EQ(EncodeOk("\"a\""), "{\"ok\":true,\"id\":\"a\"}\n");
}

TEST(EncodeTest, Error) {
  EXPECT_EQ(EncodeError("bad", ""), "{\"ok\":false,\"error\":\"bad\"}\n");
  EXPECT_EQ(EncodeError("bad", "1.5"), "{\"ok\":false,\"error\":\"bad\",\"id\":1.5}\n");
  // Quotes, backslashes and control characters escaped: one line.
  EXPECT_EQ(EncodeError("say \"hi\"\\\n\t", "\"x\""),
            "{\"ok\":false,\"error\":\"say \\\"hi\\\"\\\\\\n\\t\",\"id\":\"x\"}\n");
  // UTF-8 kept, invalid UTF-8 replaced by U+FFFD (EF BF BD): never throws.
  EXPECT_EQ(EncodeError("r\xC3\xB6", ""), "{\"ok\":false,\"error\":\"r\xC3\xB6\"}\n");
  EXPECT_EQ(EncodeError("a\xFF"
                        "b",
                        ""),
            "{\"ok\":false,\"error\":\"a\xEF\xBF\xBD"
            "b\"}\n");
  EXPECT_NO_THROW(EncodeError(std::string("\xC3\0\xFE\xFF", 4), "2"));
}

TEST(EncodeTest, Object) {
  EXPECT_EQ(EncodeObject("\"ok\":true,\"mode\":\"ghost\"", "3"),
            "{\"ok\":true,\"mode\":\"ghost\",\"id\":3}\n");
  EXPECT_EQ(EncodeObject("\"ok\":true,\"pose\":[1,2,0]", ""), "{\"ok\":true,\"pose\":[1,2,0]}\n");
  EXPECT_EQ(EncodeObject("", "3"), "{\"id\":3}\n");
}

TEST(EncodeTest, RepliesToParsedRequestsAreJson) {
  for (const char* line : {R"({"cmd":"halt","id":"q\"1"})", R"({"cmd":"nope","id":-2.5e3})",
                           "{\"cmd\":\"halt\",\"id\":\"\xFF\"}", "[1"}) {
    const ParseResult r = ParseRequest(line, kDefaults);
    const std::string reply = r.ok ? EncodeOk(r.id_json) : EncodeError(r.error, r.id_json);
    ASSERT_FALSE(reply.empty());
    EXPECT_EQ(reply.back(), '\n');
    EXPECT_EQ(reply.find('\n'), reply.size() - 1);
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(reply);
    EXPECT_EQ(j.begin().key(), "ok");
    if (!r.id_json.empty()) {
      EXPECT_EQ((--j.end()).key(), "id");
      EXPECT_EQ(j["id"].dump(), r.id_json);
    }
  }
}

TEST(EncodeTest, TooLongLineError) {
  EXPECT_EQ(TooLongLineError(4096),
            "line is longer than 4096 bytes; at most 4096 allowed (it was discarded up to its "
            "newline)");
}

// ---- LineFramer ----------------------------------------------------------------------

// Every event of a framer as text: lines as is, over-long ones as "<too long>".
struct Recorder {
  std::vector<std::string> events;
  void operator()(const LineFramer::Event& e) {
    events.push_back(e.kind == LineFramer::Event::kLine ? std::string(e.line) : "<too long>");
  }
};

std::vector<std::string> FeedAll(LineFramer& framer, const std::vector<std::string>& chunks) {
  Recorder recorder;
  for (const std::string& chunk : chunks) framer.Feed(chunk, recorder);
  return recorder.events;
}

using Events = std::vector<std::string>;

TEST(LineFramerTest, SplitAcrossFeeds) {
  LineFramer framer;
  Recorder r;
  framer.Feed("{\"cmd\":", r);
  EXPECT_TRUE(r.events.empty());
  EXPECT_TRUE(framer.partial());
  framer.Feed("\"halt\"", r);
  framer.Feed("}", r);
  EXPECT_TRUE(r.events.empty());
  framer.Feed("\n", r);
  EXPECT_EQ(r.events, Events({"{\"cmd\":\"halt\"}"}));
  EXPECT_FALSE(framer.partial());
  // One byte at a time.
  LineFramer bytewise;
  Recorder b;
  for (const char c : std::string("ab\ncd\n")) bytewise.Feed(std::string_view(&c, 1), b);
  EXPECT_EQ(b.events, Events({"ab", "cd"}));
}

TEST(LineFramerTest, ManyLinesInOneFeed) {
  LineFramer framer;
  EXPECT_EQ(FeedAll(framer, {"a\nbb\n\nccc\r\nrest"}), Events({"a", "bb", "", "ccc\r"}));
  EXPECT_TRUE(framer.partial());
  EXPECT_EQ(FeedAll(framer, {"\n"}), Events({"rest"}));
  EXPECT_FALSE(framer.partial());
}

TEST(LineFramerTest, LimitIsExact) {
  EXPECT_EQ(LineFramer().max_line(), kDefaultMaxLineBytes);
  LineFramer framer(4096);
  EXPECT_EQ(framer.max_line(), 4096u);
  const std::string line4096(4096, 'x');
  EXPECT_EQ(FeedAll(framer, {line4096 + "\n"}), Events({line4096}));
  // Exactly at the limit while buffered, across feeds.
  EXPECT_EQ(FeedAll(framer, {line4096.substr(0, 1000), line4096.substr(1000), "\n"}),
            Events({line4096}));
  EXPECT_EQ(FeedAll(framer, {line4096 + "y\n"}), Events({"<too long>"}));
  EXPECT_FALSE(framer.partial());
  // A '\r' counts.
  EXPECT_EQ(FeedAll(framer, {line4096 + "\r\n"}), Events({"<too long>"}));
}

TEST(LineFramerTest, OverLongLineReportedOnceAndTheNextLineParsed) {
  LineFramer framer(10);
  Recorder r;
  framer.Feed("0123456789", r);  // 10 bytes: still fine
  EXPECT_TRUE(r.events.empty());
  framer.Feed("A", r);  // 11: reported at once
  EXPECT_EQ(r.events, Events({"<too long>"}));
  EXPECT_TRUE(framer.partial());  // discarding
  framer.Feed(std::string(100000, 'B'), r);
  framer.Feed("CCC", r);
  EXPECT_EQ(r.events, Events({"<too long>"}));  // once
  framer.Feed("DD\nnext\nafter", r);            // bytes after the newline are kept
  EXPECT_EQ(r.events, Events({"<too long>", "next"}));
  framer.Feed("\n", r);
  EXPECT_EQ(r.events, Events({"<too long>", "next", "after"}));
  EXPECT_FALSE(framer.partial());
}

TEST(LineFramerTest, OverLongLineWithinOneFeed) {
  LineFramer framer(4);
  EXPECT_EQ(FeedAll(framer, {"abcdefgh\nok\n0123456\n1234\n"}),
            Events({"<too long>", "ok", "<too long>", "1234"}));
  EXPECT_FALSE(framer.partial());
}

TEST(LineFramerTest, OverLongLinesParsedAfterwards) {
  // The server's loop: an over-long line is answered with TooLongLineError,
  // the next one parsed as usual.
  LineFramer framer(4096);
  std::vector<std::string> replies;
  const auto on_event = [&](const LineFramer::Event& e) {
    if (e.kind == LineFramer::Event::kTooLong) {
      replies.push_back(EncodeError(TooLongLineError(4096), ""));
      return;
    }
    const ParseResult r = ParseRequest(e.line, kDefaults);
    replies.push_back(r.ok ? EncodeOk(r.id_json) : EncodeError(r.error, r.id_json));
  };
  framer.Feed(HaltOfLength(5000).substr(0, 4500), on_event);
  framer.Feed(HaltOfLength(5000).substr(4500) + "\n{\"cmd\":\"halt\",\"id\":1}\r\n", on_event);
  framer.Feed(HaltOfLength(4096) + "\n", on_event);
  ASSERT_EQ(replies.size(), 3u);
  EXPECT_THAT(replies[0], HasSubstr("line is longer than 4096 bytes"));
  EXPECT_EQ(replies[1], "{\"ok\":true,\"id\":1}\n");
  EXPECT_EQ(replies[2], "{\"ok\":true}\n");
}

TEST(LineFramerTest, ExceptionFromTheCallback) {
  LineFramer framer(8);
  const auto thrower = [](const LineFramer::Event&) { throw std::runtime_error("x"); };
  framer.Feed("abc", [](const LineFramer::Event&) {});
  EXPECT_THROW(framer.Feed("\n", thrower), std::runtime_error);
  EXPECT_FALSE(framer.partial());  // the buffered line was consumed
  EXPECT_THROW(framer.Feed("0123456789", thrower), std::runtime_error);
  EXPECT_TRUE(framer.partial());  // and the over-long line is being discarded
  EXPECT_EQ(FeedAll(framer, {"rest\nok\n"}), Events({"ok"}));
}

// ---- TokenEquals ---------------------------------------------------------------------

TEST(TokenEqualsTest, Cases) {
  EXPECT_TRUE(TokenEquals("", ""));
  EXPECT_TRUE(TokenEquals("s3cret", "s3cret"));
  EXPECT_FALSE(TokenEquals("s3cret", "s3creT"));
  EXPECT_FALSE(TokenEquals("s3cret", "S3cret"));
  EXPECT_FALSE(TokenEquals("s3cret", "s3cre"));  // a prefix
  EXPECT_FALSE(TokenEquals("s3cre", "s3cret"));
  EXPECT_FALSE(TokenEquals("", "x"));
  EXPECT_FALSE(TokenEquals("x", ""));
  using namespace std::string_literals;
  EXPECT_FALSE(TokenEquals("abc"s, "abc\0"s));  // the padding byte equals NUL: lengths differ
  EXPECT_TRUE(TokenEquals("a\0b"s, "a\0b"s));
  EXPECT_FALSE(TokenEquals("\x80", "\x00"s));
  const std::string long_token(256, 'k');
  EXPECT_TRUE(TokenEquals(long_token, long_token));
  EXPECT_FALSE(TokenEquals(long_token, long_token.substr(0, 255) + "j"));
}

// ---- Robustness ----------------------------------------------------------------------

// 20000 seeded lines: random bytes (biased towards JSON's characters) and
// valid requests with bytes flipped, inserted, deleted or duplicated, fed in
// random chunks. Every line gets a result that is either ok or has an error,
// and every reply is one line of JSON.
TEST(ProtocolRobustnessTest, RandomAndMutatedLines) {
  std::mt19937_64 rng(0x70c0'1e57);
  const std::vector<std::string> valid = {
      R"({"cmd":"set_velocity","v":0.3,"angle":0.5,"id":7})",
      R"({"cmd":"set_velocity","v":-0.1,"angle":1,"w":0.5,"frame":"robot"})",
      R"({"cmd":"set_angular_velocity","w":1.5,"id":"t"})",
      R"({"cmd":"set_point","x":1.2,"y":-0.4,"h":1.57,"tolerance":0.02,"id":"p-17"})",
      R"({"cmd":"set_trajectory","points":[[0,0],[1,0.5,3.14]],"tolerances":[0.1,0.2]})",
      R"({"cmd":"follow_path","v":0.25,"points":[[0,0],[1,0],[1,1]]})",
      R"({"cmd":"halt"})",
      R"({"cmd":"status","id":1})",
      R"({"cmd":"auth","token":"abc"})",
  };
  const std::string alphabet = "{}[]\",:0123456789.eE+-truefalsnNI \t\r\\u\xC3\xFF\x01";
  std::uniform_int_distribution<int> byte(0, 255), coin(0, 9);
  LineFramer framer;
  std::size_t lines = 0, accepted = 0;
  const auto on_event = [&](const LineFramer::Event& e) {
    std::string reply;
    if (e.kind == LineFramer::Event::kTooLong) {
      reply = EncodeError(TooLongLineError(), "");
    } else {
      ++lines;
      const ParseResult r = ParseRequest(e.line, kDefaults);
      ASSERT_EQ(r.ok, r.error.empty()) << e.line;
      if (r.ok) ++accepted;
      if (r.ok) {
        ASSERT_TRUE(r.request.command.points.empty());
      }
      reply = r.ok ? EncodeOk(r.id_json) : EncodeError(r.error, r.id_json);
    }
    ASSERT_EQ(reply.find('\n'), reply.size() - 1);
    ASSERT_TRUE(nlohmann::json::accept(reply)) << reply;
  };
  for (int i = 0; i < 20000; ++i) {
    std::string line;
    if (i % 2 == 0) {
      const std::size_t n = rng() % 80;
      for (std::size_t k = 0; k < n; ++k) {
        line += coin(rng) < 7 ? alphabet[rng() % alphabet.size()] : static_cast<char>(byte(rng));
      }
    } else {
      line = valid[rng() % valid.size()];
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < edits && !line.empty(); ++k) {
        const std::size_t at = rng() % line.size();
        switch (rng() % 4) {
          case 0:
            line[at] = static_cast<char>(byte(rng));
            break;
          case 1:
            line.insert(at, 1, alphabet[rng() % alphabet.size()]);
            break;
          case 2:
            line.erase(at, 1);
            break;
          default:
            line.insert(at, line.substr(at, rng() % 16));
            break;
        }
      }
    }
    if (i % 997 == 0) line.append(5000, ' ');  // now and then too long
    line += '\n';
    // In up to three random chunks.
    std::size_t start = 0;
    for (int c = 0; c < 2 && start < line.size(); ++c) {
      const std::size_t len = rng() % (line.size() - start + 1);
      framer.Feed(std::string_view(line).substr(start, len), on_event);
      start += len;
    }
    framer.Feed(std::string_view(line).substr(start), on_event);
    if (HasFatalFailure()) return;
  }
  EXPECT_FALSE(framer.partial());
  EXPECT_GT(lines, 19000u);  // a '\n' among the random bytes adds lines; too-long ones remove
  EXPECT_GT(accepted, 0u);   // some mutations keep a request valid
}

// ---- One command table for the files and the protocol ---------------------------------

// A valid value of a field of the table, written as JSON (which YAML reads too).
std::string ValueOf(const CommandField& f) {
  switch (f.type) {
    case FieldType::kNumber:
      return "0.1";
    case FieldType::kFrame:
      return "\"robot\"";
    case FieldType::kBool:
      return "true";
    case FieldType::kPoints:
      return "[[0, 0], [1, 0]]";
    case FieldType::kPointsH:
      return "[[0, 0], [1, 0, 0.5]]";
    case FieldType::kTolerances:
      return "[0.1, 0.1]";  // one per point of kPoints/kPointsH above
    case FieldType::kString:
      return "\"x\"";
  }
  return "null";
}

// The command with the given fields, as one JSON object's members after "cmd".
std::string Request(const CommandFields& c, const std::vector<const CommandField*>& fields,
                    const std::string& extra = "") {
  std::string text = "\"cmd\": \"" + std::string(c.name) + "\"";
  for (const CommandField* f : fields) text += ", \"" + std::string(f->name) + "\": " + ValueOf(*f);
  return text + extra;
}

// "" when the protocol takes the request, else its error.
std::string ProtocolError(const std::string& members) {
  return ParseRequest("{" + members + "}", kDefaults).error;
}

// "" when a scenario file takes the request as a command, else the loader's error.
std::string LoaderError(const std::string& members) {
  try {
    LoadScenarioText("duration: 5\ncommands:\n  - {\"t\": 0, " + members + "}\n", "table.yaml",
                     ".");
    return "";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

TEST(CommandTableTest, FilesAndTheProtocolTakeTheSameFieldsForEveryCommand) {
  for (const CommandFields& c : kCommandFields) {
    SCOPED_TRACE(std::string(c.name));
    std::vector<const CommandField*> required;
    for (const CommandField& f : c.fields()) {
      if (f.required) required.push_back(&f);
    }
    // The required fields alone: both take it.
    EXPECT_EQ(ProtocolError(Request(c, required)), "");
    EXPECT_EQ(LoaderError(Request(c, required)), "");
    for (const CommandField& f : c.fields()) {
      SCOPED_TRACE(std::string(f.name));
      if (f.required) {
        // Without it: both refuse, naming it as missing.
        std::vector<const CommandField*> without;
        for (const CommandField* r : required) {
          if (r != &f) without.push_back(r);
        }
        EXPECT_THAT(ProtocolError(Request(c, without)),
                    HasSubstr("missing required field '" + std::string(f.name) + "'"));
        EXPECT_THAT(LoaderError(Request(c, without)),
                    HasSubstr("." + std::string(f.name) + ": missing required field"));
        continue;
      }
      // An optional field: a file takes every one, a client all but the scenario-only ones.
      std::vector<const CommandField*> with = required;
      with.push_back(&f);
      EXPECT_EQ(LoaderError(Request(c, with)), "");
      if (f.scenario_only) {
        EXPECT_THAT(ProtocolError(Request(c, with)),
                    HasSubstr("unknown field '" + std::string(f.name) + "'"));
      } else {
        EXPECT_EQ(ProtocolError(Request(c, with)), "");
      }
    }
    // A field the table does not have: both refuse it.
    EXPECT_THAT(ProtocolError(Request(c, required, ", \"bogus\": 1")),
                HasSubstr("unknown field 'bogus'"));
    EXPECT_THAT(LoaderError(Request(c, required, ", \"bogus\": 1")),
                HasSubstr("bogus: unknown field of " + std::string(c.name)));
  }
}

TEST(CommandTableTest, EveryFieldHasItsUnitInTheProtocolsMessages) {
  // A wrong type names the table's unit: the codec reads it from the table.
  for (const CommandFields& c : kCommandFields) {
    for (const CommandField& f : c.fields()) {
      if (f.type != FieldType::kNumber || f.scenario_only) continue;
      std::vector<const CommandField*> fields;
      for (const CommandField& g : c.fields()) {
        if (g.required && &g != &f) fields.push_back(&g);
      }
      const std::string members =
          Request(c, fields, ", \"" + std::string(f.name) + "\": \"text\"");
      EXPECT_THAT(ProtocolError(members),
                  HasSubstr("field '" + std::string(f.name) + "' must be a number [" +
                            std::string(f.unit) + "]"))
          << c.name;
    }
  }
}

}  // namespace
}  // namespace diffctl
