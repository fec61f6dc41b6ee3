// The command protocol codec (io/protocol.h, docs/protocol.md).
//
// ParseRequest in four steps, each of which may end with the error reply's
// text: (1) byte checks before any JSON (length, NUL, nesting depth, empty
// line), (2) JSON parsing with nlohmann's SAX interface into a DOM of our
// own builder, which also catches duplicate fields and numbers that overflow
// a double and stops at once when the top level is not an object, (3) the
// fields of the command against the table below (names, types, required and
// optional; the motion commands' are core/commands.h's, the scenario loader's),
// (4) ValidateCommand on the filled Command (limits, field, point counts).
#include "io/protocol.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <new>
#include <span>
#include <string>
#include <utility>

#include "core/message.h"

namespace diffctl {
namespace {

using Json = nlohmann::json;

constexpr int kMaxDepth = 4;                 // [ and { levels: {"points": [[x, y]]} needs 3
constexpr std::size_t kMaxIdBytes = 64;      // a string id
constexpr std::size_t kMaxTokenBytes = 256;  // auth token
constexpr std::size_t kClip = 60;            // longest value echoed in a message

// ---- The commands and their fields ------------------------------------------------

// A request the codec knows: the motion commands with their fields from the
// one table (core/commands.h kCommandFields; its scenario-only fields are not
// taken from a client), and the protocol's own requests.
struct CommandSpec {
  std::string_view name;
  RequestKind kind;
  CommandType type;  // kMotion only
  std::span<const CommandField> fields;
};

constexpr CommandField kAuthFields[] = {Required("token", FieldType::kString, "")};
constexpr CommandField kSeekFields[] = {Required("t", FieldType::kNumber, "s")};
constexpr CommandField kSpeedFields[] = {Required("speed", FieldType::kNumber, "")};

constexpr CommandSpec Motion(const CommandFields& c) {
  return {c.name, RequestKind::kMotion, c.type, c.fields()};
}

constexpr std::array<CommandSpec, 10> kCommands = {{
    Motion(kCommandFields[0]),
    Motion(kCommandFields[1]),
    Motion(kCommandFields[2]),
    Motion(kCommandFields[3]),
    Motion(kCommandFields[4]),
    Motion(kCommandFields[5]),
    {"status", RequestKind::kStatus, CommandType::kHalt, {}},
    {"auth", RequestKind::kAuth, CommandType::kHalt, kAuthFields},
    {"replay_seek", RequestKind::kReplaySeek, CommandType::kHalt, kSeekFields},
    {"replay_speed", RequestKind::kReplaySpeed, CommandType::kHalt, kSpeedFields},
}};
static_assert(kCommandFields.size() == 6, "kCommands lists every motion command of the table");

const CommandSpec* FindCommand(std::string_view name) {
  for (const CommandSpec& spec : kCommands) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

// Whether `receiver` takes the request: a live node its motion commands, a
// replay its timeline; both status and auth.
bool Takes(Receiver receiver, RequestKind kind) {
  switch (kind) {
    case RequestKind::kMotion:
      return receiver == Receiver::kLive;
    case RequestKind::kReplaySeek:
    case RequestKind::kReplaySpeed:
      return receiver == Receiver::kReplay;
    case RequestKind::kStatus:
    case RequestKind::kAuth:
      return true;
  }
  return false;
}

// The commands that `receiver` takes, for messages.
std::string CommandList(Receiver receiver) {
  std::string s;
  for (const CommandSpec& spec : kCommands) {
    if (!Takes(receiver, spec.kind)) continue;
    if (!s.empty()) s += ", ";
    s += spec.name;
  }
  return s;
}

// A field a client may send (the table's scenario-only fields are not).
bool ClientField(const CommandField& f) { return !f.scenario_only; }

// ---- Text helpers -------------------------------------------------------------------

// Cuts `s` to at most `max` bytes at a UTF-8 character boundary, marking the cut.
std::string Clip(std::string s, std::size_t max = kClip) {
  if (s.size() <= max) return s;
  std::size_t n = max;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  s.resize(n);
  s += "...";
  return s;
}

// Compact JSON text of a value; invalid UTF-8 (impossible after parsing) replaced.
std::string Dump(const Json& value) {
  return value.dump(-1, ' ', false, Json::error_handler_t::replace);
}

// Bytes of the request as printable ASCII for a message: others as \xNN.
std::string Printable(std::string_view bytes, std::size_t max = kClip) {
  std::string s;
  for (const char c : bytes.substr(0, max)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) {
      s += c;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", u);
      s += hex;
    }
  }
  if (bytes.size() > max) s += "...";
  return s;
}

// A (decoded, valid UTF-8) field name or string value for a message: JSON
// escapes for control characters and quotes, clipped, without outer quotes.
std::string Name(std::string_view text) {
  std::string s = Dump(Json(text));
  s = s.substr(1, s.size() - 2);
  return Clip(std::move(s), 40);
}

// What was sent instead, for "(got ...)": its JSON type and its text.
std::string Got(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return std::string("a boolean: ") + (v.get<bool>() ? "true" : "false");
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number: " + Dump(v);
    case Json::value_t::string:
      return "a string: " + Clip(Dump(v));
    case Json::value_t::array:
      return "an array: " + Clip(Dump(v));
    case Json::value_t::object:
      return "an object: " + Clip(Dump(v));
    default:
      return "a value of another kind";
  }
}

// ---- Step 1: bytes ------------------------------------------------------------------

constexpr std::string_view kExample = "a JSON object such as {\"cmd\": \"status\"}";

bool IsJsonSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// The NUL and nesting checks in one pass; "" when the bytes may go to the parser.
std::string ScanBytes(std::string_view text) {
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\0') return "NUL byte at byte " + std::to_string(i + 1) + " (JSON text has none)";
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxDepth) {
        return "nested deeper than " + std::to_string(kMaxDepth) + " levels of [ and { (at byte " +
               std::to_string(i + 1) + "; a request needs at most 3: {\"points\": [[x, y], ...]})";
      }
    } else if (c == ']' || c == '}') {
      --depth;  // unbalanced text is the parser's to report
    }
  }
  return {};
}

// Whether the text holds, outside strings, a word NaN or Inf[inity] (any case):
// the usual non-JSON spellings of non-finite numbers.
bool HasNonFiniteWord(std::string_view text) {
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      continue;
    }
    const auto alpha = [](char x) { return (x >= 'a' && x <= 'z') || (x >= 'A' && x <= 'Z'); };
    if (!alpha(c)) continue;
    std::string word;
    while (i < text.size() && alpha(text[i])) {
      word += static_cast<char>(text[i] | 0x20);  // lower case
      ++i;
    }
    if (word == "nan" || word == "inf" || word == "infinity") return true;
    --i;
  }
  return false;
}

// ---- Step 2: JSON -------------------------------------------------------------------

// nlohmann SAX events into a DOM, as nlohmann's own DOM parser does, and:
// stops at once when the top level is not an object, stops on a duplicate
// field of the top-level object, keeps the parse error's details, and
// remembers the top-level field being read and the "cmd" seen so far.
class DomBuilder {
 public:
  enum class Stop { kNone, kNotObject, kDuplicate, kSyntax, kOverflow, kTooDeep };

  Json root;
  Stop stop = Stop::kNone;
  Json::value_t top_type = Json::value_t::discarded;  // kNotObject
  std::string duplicate;                              // kDuplicate
  std::size_t error_byte = 0;                         // kSyntax: bytes read
  std::string error_what, error_token;                // kSyntax, kOverflow
  std::string field;  // the top-level field whose value is being read
  std::string cmd;    // the "cmd" string, when read

  bool null() { return Value(nullptr); }
  bool boolean(bool v) { return Value(v); }
  bool number_integer(Json::number_integer_t v) { return Value(v); }
  bool number_unsigned(Json::number_unsigned_t v) { return Value(v); }
  bool number_float(Json::number_float_t v, const std::string& /*text*/) { return Value(v); }
  bool string(std::string& v) {
    if (depth_ == 1 && field == "cmd") cmd = v;
    return Value(std::move(v));
  }
  bool binary(Json::binary_t& /*v*/) { return false; }  // not in JSON text
  bool start_object(std::size_t /*n*/) { return Open(Json::value_t::object); }
  bool start_array(std::size_t /*n*/) { return Open(Json::value_t::array); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }
  bool key(std::string& k) {
    Json::object_t& object = stack_[depth_ - 1]->get_ref<Json::object_t&>();
    if (depth_ == 1) {
      auto [it, inserted] = object.try_emplace(k);
      if (!inserted) {
        stop = Stop::kDuplicate;
        duplicate = k;
        return false;
      }
      field = k;
      member_ = &it->second;
    } else {
      member_ = &object[k];  // a duplicate inside a field's value: the last one wins
    }
    return true;
  }
  template <class Exception>
  bool parse_error(std::size_t position, const std::string& token, const Exception& e) {
    stop = e.id == 406 ? Stop::kOverflow : Stop::kSyntax;  // out_of_range.406: number overflow
    error_byte = position;
    error_what = e.what();
    error_token = token;
    return false;
  }

 private:
  template <class V>
  Json* Place(V&& v) {
    if (depth_ == 0) {
      root = Json(std::forward<V>(v));
      return &root;
    }
    Json* parent = stack_[depth_ - 1];
    if (parent->is_array()) {
      parent->emplace_back(std::forward<V>(v));
      return &parent->back();
    }
    *member_ = Json(std::forward<V>(v));
    return member_;
  }
  template <class V>
  bool Value(V&& v) {
    if (depth_ == 0) {
      stop = Stop::kNotObject;
      top_type = Json(v).type();
      return false;
    }
    Place(std::forward<V>(v));
    return true;
  }
  bool Open(Json::value_t type) {
    if (depth_ == 0 && type != Json::value_t::object) {
      stop = Stop::kNotObject;
      top_type = type;
      return false;
    }
    if (depth_ == static_cast<int>(stack_.size())) {  // the byte scan makes it unreachable
      stop = Stop::kTooDeep;
      return false;
    }
    stack_[depth_] = Place(type);
    ++depth_;
    return true;
  }
  bool Close() {
    --depth_;
    return true;
  }

  std::array<Json*, kMaxDepth> stack_{};
  int depth_ = 0;
  Json* member_ = nullptr;
};

// "not valid JSON at byte N (near '...'): <nlohmann's reason><hint>".
std::string SyntaxMessage(std::string_view text, const DomBuilder& dom) {
  std::string reason = dom.error_what;
  // "[json.exception.parse_error.101] parse error at line 1, column 5: REASON"
  const std::size_t column = reason.find("column ");
  const std::size_t colon = reason.find(": ", column == std::string::npos ? 0 : column);
  if (colon != std::string::npos) reason.erase(0, colon + 2);
  // Its "last read: '<token>'" holds raw bytes and is often longer than the
  // token: the excerpt below says the same, printably.
  const std::string last_read = "; last read: '" + dom.error_token + "'";
  const std::size_t at = reason.find(last_read);
  if (at != std::string::npos) reason.erase(at, last_read.size());
  if (reason.find("UTF-8") != std::string::npos) {
    reason = "invalid UTF-8 in a string or field name (JSON text must be UTF-8)";
  }
  const std::size_t end = std::min(dom.error_byte, text.size());
  const std::size_t begin = end > 24 ? end - 24 : 0;
  std::string message = "not valid JSON at byte " + std::to_string(dom.error_byte) + " (near '" +
                        (begin > 0 ? "..." : "") + Printable(text.substr(begin, end - begin)) +
                        "'): " + reason;
  if (HasNonFiniteWord(text)) {
    message += "; NaN and Infinity are not JSON numbers: send finite numbers only";
  } else if (reason.find("unexpected end of input") != std::string::npos ||
             reason.find("missing closing quote") != std::string::npos) {
    message += "; the line ends before the JSON object does";
  }
  message += " (a request is one JSON object a line, such as {\"cmd\": \"status\"})";
  return message;
}

// ---- Step 3: fields -----------------------------------------------------------------

// Reads the fields of one request into `result`; each method returns false
// with result->error set when the field is wrong.
class Reader {
 public:
  Reader(const Json::object_t& object, const CommandSpec& spec, ParseResult* result)
      : object_(object), spec_(spec), result_(result) {}

  bool Fail(const std::string& text) {
    result_->error = std::string(spec_.name) + ": " + text;
    return false;
  }

  // Every field known, every required one present.
  bool CheckNames() {
    for (const auto& [name, value] : object_) {
      if (name == "cmd" || name == "id" || Find(name) != nullptr) continue;
      std::string allowed = "cmd";
      for (const CommandField& f : spec_.fields) {
        if (!ClientField(f)) continue;
        allowed += ", ";
        allowed += f.name;
      }
      return Fail("unknown field '" + Name(name) + "' (allowed: " + allowed + ", id)");
    }
    for (const CommandField& f : spec_.fields) {
      if (!f.required || object_.count(f.name) != 0) continue;
      std::string required, optional;
      for (const CommandField& k : spec_.fields) {
        if (!ClientField(k)) continue;
        std::string& list = k.required ? required : optional;
        if (!list.empty()) list += ", ";
        list += k.name;
      }
      return Fail("missing required field '" + std::string(f.name) + "' (required: " + required +
                  (optional.empty() ? "" : "; optional: " + optional) + ")");
    }
    return true;
  }

  const Json* Get(std::string_view name) const {
    const auto it = object_.find(name);
    return it == object_.end() ? nullptr : &it->second;
  }

  // A finite number; `what` names it ("v", "points[2][0]").
  bool NumberValue(const std::string& what, const Json& v, std::string_view unit, double* out) {
    if (!v.is_number()) {
      return Fail("field '" + what + "' must be a number" +
                  (unit.empty() ? "" : " [" + std::string(unit) + "]") + " (got " + Got(v) + ")");
    }
    *out = v.get<double>();
    if (!std::isfinite(*out)) return Fail("field '" + what + "' is not a finite number");
    return true;
  }

  // The field `name` of the command, which is present, as a number in its unit.
  bool Number(std::string_view name, double* out) {
    return NumberValue(std::string(name), *Get(name), Find(name)->unit, out);
  }

  // The range of a tolerance is ValidateCommand's (one rule, one message).
  bool Tolerance(const std::string& what, const Json& v, Waypoint* point) {
    if (!NumberValue(what, v, "m", &point->tolerance_m)) return false;
    point->has_tolerance = true;
    return true;
  }

  bool Frame(std::string_view name, bool* robot) {
    const Json& v = *Get(name);
    if (v.is_string()) {
      const std::string& s = v.get_ref<const std::string&>();
      if (s == "world" || s == "robot") {
        *robot = s == "robot";
        return true;
      }
    }
    return Fail("field 'frame' must be \"world\" or \"robot\" (got " + Got(v) + ")");
  }

  // A non-empty list is ValidateCommand's to check (it says how many are allowed).
  bool Points(std::string_view name, bool heading_allowed, std::vector<Waypoint>* points) {
    const Json& list = *Get(name);
    const std::string allowed =
        heading_allowed ? "a point [x, y] or [x, y, h] [m, m, rad]" : "a point [x, y] [m]";
    if (!list.is_array()) {
      return Fail("field 'points' must be a list of points, each " + allowed + " (got " +
                  Got(list) + ")");
    }
    points->reserve(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Json& p = list[i];
      // The names only for the messages of a point that fails.
      const auto name = [i] { return "points[" + std::to_string(i) + "]"; };
      if (!p.is_array() || !(p.size() == 2 || (heading_allowed && p.size() == 3))) {
        return Fail("field '" + name() + "' must be " + allowed + " (got " + Got(p) + ")");
      }
      Waypoint w;
      double* const out[3] = {&w.x_m, &w.y_m, &w.h_rad};
      for (std::size_t k = 0; k < p.size(); ++k) {
        const Json& x = p[k];
        *out[k] = x.is_number() ? x.get<double>() : std::nan("");
        if (!std::isfinite(*out[k]) &&
            !NumberValue(name() + "[" + std::to_string(k) + "]", x, k < 2 ? "m" : "rad", out[k])) {
          return false;
        }
      }
      w.has_heading = p.size() == 3;
      points->push_back(w);
    }
    return true;
  }

  // One tolerance [m] a point.
  bool Tolerances(std::string_view name, std::vector<Waypoint>* points) {
    const Json& list = *Get(name);
    const std::string n = std::to_string(points->size());
    if (!list.is_array()) {
      return Fail("field 'tolerances' must be a list of numbers [m], one per point (got " +
                  Got(list) + ")");
    }
    if (list.size() != points->size()) {
      return Fail("field 'tolerances' has " + std::to_string(list.size()) +
                  (list.size() == 1 ? " number" : " numbers") + " but points has " + n +
                  (points->size() == 1 ? " point" : " points") + " (one tolerance per point)");
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (!Tolerance("tolerances[" + std::to_string(i) + "]", list[i], &(*points)[i])) {
        return false;
      }
    }
    return true;
  }

  // Never echoed: a token may be a near-miss of the real one.
  bool Token(std::string_view name, std::string* token) {
    const Json& v = *Get(name);
    const std::string allowed =
        "field 'token' must be a string of 1 to " + std::to_string(kMaxTokenBytes) + " bytes";
    if (!v.is_string()) return Fail(allowed + " (got " + std::string(JsonKindName(v.type())) + ")");
    const std::string& s = v.get_ref<const std::string&>();
    if (s.empty() || s.size() > kMaxTokenBytes) {
      return Fail(allowed + " (got a string of " + std::to_string(s.size()) + " bytes)");
    }
    *token = s;
    return true;
  }

 private:
  const CommandField* Find(std::string_view name) const {
    for (const CommandField& f : spec_.fields) {
      if (f.name == name && ClientField(f)) return &f;
    }
    return nullptr;
  }

  const Json::object_t& object_;
  const CommandSpec& spec_;
  ParseResult* result_;
};

// "set_velocity: " when the command is known, else "".
std::string Prefix(const CommandSpec* spec) {
  return spec == nullptr ? std::string() : std::string(spec->name) + ": ";
}

// The id's JSON text, or "" with `error` set (or "" when there is none).
std::string ReadId(const Json::object_t& object, const CommandSpec* spec, std::string* error) {
  const auto it = object.find("id");
  if (it == object.end()) return {};
  const Json& id = it->second;
  if (id.is_number() && std::isfinite(id.get<double>())) return Dump(id);
  if (id.is_string() && id.get_ref<const std::string&>().size() <= kMaxIdBytes) return Dump(id);
  std::string got = Got(id);
  if (id.is_string()) {
    got = "a string of " + std::to_string(id.get_ref<const std::string&>().size()) + " bytes";
  } else if (id.is_null()) {
    got = "null; leave the id out for none";
  }
  *error = Prefix(spec) + "field 'id' must be a number or a string of at most " +
           std::to_string(kMaxIdBytes) + " bytes (got " + got + ")";
  return {};
}

static std::string ReplaySpeedError(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return std::string("replay_speed: speed = ") + buf + " is outside [0, 100] (0 pauses)";
}

// Steps 3 and 4 on a parsed object.
void ReadRequest(const Json::object_t& object, const Params& params, Receiver receiver,
                 ParseResult* result) {
  const auto cmd = object.find("cmd");
  const CommandSpec* spec = cmd != object.end() && cmd->second.is_string()
                                ? FindCommand(cmd->second.get_ref<const std::string&>())
                                : nullptr;
  std::string error;
  result->id_json = ReadId(object, spec, &error);
  if (!error.empty()) {
    result->error = std::move(error);
    return;
  }
  if (cmd == object.end()) {
    result->error = "missing field 'cmd' (a request is {\"cmd\": NAME, ...} with NAME one of: " +
                    CommandList(receiver) + ")";
    return;
  }
  if (!cmd->second.is_string()) {
    result->error = "field 'cmd' must be a string, one of: " + CommandList(receiver) + " (got " +
                    Got(cmd->second) + ")";
    return;
  }
  if (spec == nullptr) {
    result->error = "unknown command '" + Name(cmd->second.get_ref<const std::string&>()) +
                    "' (allowed: " + CommandList(receiver) + ")";
    return;
  }

  Reader read(object, *spec, result);
  if (!read.CheckNames()) return;
  Request& request = result->request;
  request.kind = spec->kind;
  Command& c = request.command;
  c.type = spec->type;
  bool ok = true;
  switch (spec->kind) {
    case RequestKind::kStatus:
      break;
    case RequestKind::kAuth:
      ok = read.Token("token", &request.token);
      break;
    case RequestKind::kReplaySeek:
      ok = read.Number("t", &request.value);
      break;
    case RequestKind::kReplaySpeed:
      ok = read.Number("speed", &request.value);
      if (ok && !(request.value >= 0.0 && request.value <= 100.0)) {
        result->error = ReplaySpeedError(request.value);
        return;
      }
      break;
    case RequestKind::kMotion:
      switch (c.type) {
        case CommandType::kSetVelocity:
          c.watchdog = true;
          ok = read.Number("v", &c.v_mps) && read.Number("angle", &c.angle_rad);
          if (ok && read.Get("w") != nullptr) {
            ok = read.Number("w", &c.w_radps);
            c.has_w = true;
          }
          if (ok && read.Get("frame") != nullptr) ok = read.Frame("frame", &c.robot_frame);
          break;
        case CommandType::kSetAngularVelocity:
          c.watchdog = true;
          ok = read.Number("w", &c.w_radps);
          break;
        case CommandType::kSetPoint:
          ok = read.Number("x", &c.target.x_m) && read.Number("y", &c.target.y_m);
          if (ok && read.Get("h") != nullptr) {
            ok = read.Number("h", &c.target.h_rad);
            c.target.has_heading = true;
          }
          if (ok && read.Get("tolerance") != nullptr) {
            ok = read.Tolerance("tolerance", *read.Get("tolerance"), &c.target);
          }
          break;
        case CommandType::kSetTrajectory:
          ok = read.Points("points", /*heading_allowed=*/true, &request.points);
          if (ok && read.Get("tolerances") != nullptr) ok = read.Tolerances("tolerances", &request.points);
          break;
        case CommandType::kFollowPath:
          ok = read.Points("points", /*heading_allowed=*/false, &request.points) &&
               read.Number("v", &c.v_mps);
          break;
        case CommandType::kHalt:
          break;
      }
      if (!ok) return;
      c.points = std::span<const Waypoint>(request.points);
      Message why;
      ok = ValidateCommand(c, params, &why);
      c.points = {};  // the receiver binds its own storage (protocol.h)
      if (!ok) {
        result->error = why.str();
        if (result->error.empty()) result->error = std::string(spec->name) + ": rejected";
        return;
      }
      break;
  }
  if (!ok) return;
  result->ok = true;
}

// The id of an object cut short by a duplicate or an overflowing number, when
// it was read completely before (and is not the field at fault).
std::string PartialId(const DomBuilder& dom, const std::string& field_at_fault) {
  if (!dom.root.is_object() || field_at_fault == "id") return {};
  std::string ignored;
  return ReadId(dom.root.get_ref<const Json::object_t&>(), FindCommand(dom.cmd), &ignored);
}

void Parse(std::string_view line, const Params& params, Receiver receiver, ParseResult* result) {
  const auto max_line = static_cast<std::size_t>(params.server.max_line_bytes);
  if (line.size() > max_line) {
    result->error = "line is " + std::to_string(line.size()) + " bytes; at most " +
                    std::to_string(max_line) + " allowed (server.max_line_bytes)";
    return;
  }
  std::string_view text = line;
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  if (std::all_of(text.begin(), text.end(), IsJsonSpace)) {
    result->error = "empty line: expected " + std::string(kExample);
    return;
  }
  result->error = ScanBytes(text);
  if (!result->error.empty()) return;

  DomBuilder dom;
  Json::sax_parse(text.data(), text.data() + text.size(), &dom);
  const CommandSpec* known = FindCommand(dom.cmd);
  switch (dom.stop) {
    case DomBuilder::Stop::kNone:
      break;
    case DomBuilder::Stop::kNotObject:
      result->error =
          "expected " + std::string(kExample) + " (got " + std::string(JsonKindName(dom.top_type)) + ")";
      return;
    case DomBuilder::Stop::kSyntax:
      result->error = SyntaxMessage(text, dom);
      return;
    case DomBuilder::Stop::kOverflow:
      result->id_json = PartialId(dom, dom.field);
      result->error =
          Prefix(known) +
          (dom.field.empty() ? std::string("a number") : "field '" + Name(dom.field) + "'") + ": " +
          Printable(dom.error_token, 40) + " is not a finite number (it overflows a double)";
      return;
    case DomBuilder::Stop::kDuplicate:
      result->id_json = PartialId(dom, dom.duplicate);
      result->error = Prefix(known) + "field '" + Name(dom.duplicate) +
                      "' appears twice (each field at most once)";
      return;
    case DomBuilder::Stop::kTooDeep:
      result->error = "nested deeper than " + std::to_string(kMaxDepth) + " levels";
      return;
  }
  if (!dom.root.is_object()) {  // unreachable: every early stop is handled above
    result->error = "expected " + std::string(kExample);
    return;
  }
  ReadRequest(dom.root.get_ref<const Json::object_t&>(), params, receiver, result);
}

// {"ok":...[,"id":ID]}\n from the text between the braces.
std::string FinishReply(std::string reply, std::string_view id_json) {
  if (!id_json.empty()) {
    if (reply.size() > 1) reply += ',';
    reply += "\"id\":";
    reply += id_json;
  }
  reply += "}\n";
  return reply;
}

}  // namespace

ParseResult ParseRequest(std::string_view line, const Params& params, Receiver receiver) {
  ParseResult result;
  try {
    Parse(line, params, receiver, &result);
  } catch (const std::bad_alloc&) {
    result.ok = false;
    result.error = "out of memory";  // short: fits the string's own buffer, no allocation
  } catch (...) {
    result.ok = false;
    result.error = "internal error";
  }
  if (!result.ok) result.request = Request{};
  return result;
}

std::string EncodeOk(std::string_view id_json) { return FinishReply("{\"ok\":true", id_json); }

std::string EncodeError(std::string_view error, std::string_view id_json) {
  std::string reply = "{\"ok\":false,\"error\":";
  reply += Json(error).dump(-1, ' ', false, Json::error_handler_t::replace);
  return FinishReply(std::move(reply), id_json);
}

std::string EncodeObject(std::string_view body_json, std::string_view id_json) {
  std::string reply = "{";
  reply += body_json;
  return FinishReply(std::move(reply), id_json);
}

std::string TooLongLineError(std::size_t max_line) {
  return "line is longer than " + std::to_string(max_line) + " bytes; at most " +
         std::to_string(max_line) + " allowed (it was discarded up to its newline)";
}

LineFramer::LineFramer(std::size_t max_line) : max_line_(max_line) { buffer_.reserve(max_line); }

bool TokenEquals(std::string_view a, std::string_view b) {
  // Every byte up to the longer length is read whatever the contents; the
  // lengths' difference joins the accumulated XOR differences.
  const std::size_t n = std::max(a.size(), b.size());
  volatile unsigned char diff = 0;  // volatile: no early exit may be derived
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0u;
    const auto y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0u;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  return (diff | (a.size() ^ b.size())) == 0;
}

std::string_view JsonKindName(nlohmann::json::value_t type) {
  using Json = nlohmann::json;
  switch (type) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::object:
      return "an object";
    default:
      return "a value of another kind";
  }
}

}  // namespace diffctl
