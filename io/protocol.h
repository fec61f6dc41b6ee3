// The command protocol (docs/protocol.md) as a pure codec: bytes in, a validated
// request or an error out; replies to bytes. No I/O, no clocks, no global
// state, so it is fuzzed (fuzz/codec_fuzz.cc) and unit-tested on its own.
//
// One request a line, newline-delimited JSON, at most server.max_line_bytes a line
// (kDefaultMaxLineBytes).
// Request: {"cmd": NAME, ...fields..., "id": optional}. Every request gets
// exactly one reply: {"ok": true, "id": ...} or
// {"ok": false, "error": "what was wrong and what is allowed", "id": ...}.
// The fields are those of the scenario files' commands (one table,
// core/commands.h kCommandFields), checked with the same ValidateCommand;
// unknown commands and unknown fields are errors.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/commands.h"
#include "core/params.h"

namespace diffctl {

/// The default of server.max_line_bytes, without the newline: room for a
/// follow_path of 20 000 points (planner.max_path_points) of 6 decimals.
inline constexpr std::size_t kDefaultMaxLineBytes = std::size_t{1} << 20;

enum class RequestKind {
  kMotion,  // set_velocity, set_angular_velocity, set_point, set_trajectory, follow_path, halt
  kStatus,  // status
  kAuth,    // auth: {"cmd": "auth", "token": "..."}
  kReplaySeek,   // replay_seek: {"t": s} (a replay server only)
  kReplaySpeed,  // replay_speed: {"speed": ×, 0..100; 0 pauses} (a replay server only)
};

/// A validated request.
struct Request {
  RequestKind kind = RequestKind::kStatus;
  /// kMotion: the command, validated with ValidateCommand. Its `points` span
  /// is EMPTY here: the points are in `points` below, and the receiver binds
  /// the span to storage of its own (command.points = {storage, n}).
  /// set_velocity and set_angular_velocity have command.watchdog = true.
  Command command;
  std::vector<Waypoint> points;  // set_trajectory, follow_path
  std::string token;             // kAuth
  double value = 0.0;            // kReplaySeek: t [s]; kReplaySpeed: speed
};

/// The outcome of parsing one line.
struct ParseResult {
  bool ok = false;
  Request request;    // when ok
  std::string error;  // when !ok: what was wrong and what is allowed
  /// The request's "id" as JSON text (`7`, `"abc"`), echoed in the reply;
  /// empty when there is none or it could not be read. Set whenever the
  /// line was a JSON object with a valid id, even if the request failed.
  std::string id_json;
};

/// Who receives the requests: a live node (`diffctl run`: motion commands)
/// or a replay (`diffctl replay`: its timeline). Both take status and auth.
enum class Receiver { kLive, kReplay };

/// Parses and validates one line (without its newline; a trailing '\r' is
/// ignored). `params` gives the limits, the field and the planner's
/// capacities; the lists of commands in errors name those `receiver` takes.
/// Never throws.
ParseResult ParseRequest(std::string_view line, const Params& params,
                         Receiver receiver = Receiver::kLive);

/// {"ok":true[,"id":ID]}\n
std::string EncodeOk(std::string_view id_json);
/// {"ok":false,"error":ERROR[,"id":ID]}\n (the error's invalid UTF-8, if any, replaced)
std::string EncodeError(std::string_view error, std::string_view id_json);
/// A reply object of the caller's (e.g. status): `body_json` is the text of a
/// JSON object WITHOUT the braces' closing, e.g. "\"ok\":true,\"pose\":[...]";
/// the id is added and the line ended. {"ok":true,...,"id":ID}\n
std::string EncodeObject(std::string_view body_json, std::string_view id_json);

/// The error text of a line longer than `max_line` bytes (LineFramer's
/// kTooLong): "line is longer than N bytes; at most N allowed ...".
std::string TooLongLineError(std::size_t max_line = kDefaultMaxLineBytes);

/// Splits a byte stream into lines of at most `max_line` bytes. A longer line
/// is reported once, as soon as it passes the limit, and its remaining bytes
/// are discarded up to its newline without being buffered. The limit counts
/// every byte before the '\n', a '\r' included (ParseRequest counts alike).
/// If on_event throws, the framer stays consistent (the line is consumed) and
/// the rest of that Feed's bytes are not processed.
class LineFramer {
 public:
  explicit LineFramer(std::size_t max_line = kDefaultMaxLineBytes);

  struct Event {
    enum Kind { kLine, kTooLong } kind;
    std::string_view line;  // kLine: the line without '\n' (valid until the next Feed)
  };
  /// Feeds bytes; calls on_event(const Event&) for each complete line and
  /// each over-long one, in order.
  template <class F>
  void Feed(std::string_view bytes, F&& on_event);

  /// Bytes of an incomplete line are held (or being discarded).
  bool partial() const { return !buffer_.empty() || discarding_; }
  std::size_t max_line() const { return max_line_; }

 private:
  std::size_t max_line_;
  std::string buffer_;  // reserved max_line bytes once
  bool discarding_ = false;
};

/// Compares two tokens in time that depends only on their lengths' maximum,
/// not on where they differ.
bool TokenEquals(std::string_view a, std::string_view b);

/// A JSON value's kind for error lines ("a string", "an array", "null"...),
/// without echoing the value (the protocol's and the pose stream's errors).
std::string_view JsonKindName(nlohmann::json::value_t type);

// ---------------------------------------------------------------- inline ---

template <class F>
void LineFramer::Feed(std::string_view bytes, F&& on_event) {
  while (!bytes.empty()) {
    const std::size_t nl = bytes.find('\n');
    const std::string_view chunk = bytes.substr(0, nl);
    if (discarding_) {
      if (nl == std::string_view::npos) return;
      discarding_ = false;
    } else if (buffer_.size() + chunk.size() > max_line_) {
      // State first, so that an exception out of on_event leaves it consistent.
      buffer_.clear();
      discarding_ = nl == std::string_view::npos;
      on_event(Event{Event::kTooLong, {}});
      if (discarding_) return;
    } else if (nl == std::string_view::npos) {
      buffer_.append(chunk);  // within the reserved capacity: no allocation
      return;
    } else if (buffer_.empty()) {
      on_event(Event{Event::kLine, chunk});
    } else {
      buffer_.append(chunk);
      struct ClearOnExit {
        std::string& s;
        ~ClearOnExit() { s.clear(); }
      } clear{buffer_};
      on_event(Event{Event::kLine, buffer_});
    }
    bytes.remove_prefix(nl + 1);
  }
}

}  // namespace diffctl
