#include "io/udp_pose.h"

#include "io/protocol.h"

#include <cmath>
#include <cstddef>
#include <exception>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

namespace diffctl {
namespace {

using Json = nlohmann::json;

// WrapAngle, kept in [-pi, pi) for headings of any size: past about 1e16 rad its
// floor((a + pi) / 2pi) loses whole turns (1.26e17 came out as -16). No sender means
// such a heading, but a fix must hold Pose2's range whatever arrives; std::remainder is
// exact at any size. Below that, WrapAngle's own value, so that fixes agree with it.
double WrapHeading(double a) {
  const double r = WrapAngle(a);
  if (r >= -kPi && r < kPi) return r;
  const double q = std::remainder(a, kTwoPi);  // [-pi, pi]
  return q >= kPi ? q - kTwoPi : q;
}

// What the JSON text holds at the first parse error, found by a second pass through
// nlohmann's SAX interface: the DOM parse only says that the text failed. The parser
// stops at the first error, so this sees the same one.
class ErrorFinder final : public nlohmann::json_sax<Json> {
 public:
  int id = 0;            // nlohmann's error id: 101 syntax, 406 a number overflowing a double
  std::size_t byte = 0;  // bytes read when it failed
  std::string what;      // nlohmann's message
  std::string token;     // the last token read
  std::string field;     // the top-level key whose value was being read ("" outside the object)

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return Open(); }
  bool key(string_t& k) override {
    if (depth_ == 1) field = k;
    return true;
  }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t) override { return Open(); }
  bool end_array() override { return Close(); }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& e) override {
    id = e.id;
    byte = position;
    what = e.what();
    token = last_token;
    return false;
  }

 private:
  bool Open() {
    ++depth_;
    return true;
  }
  bool Close() {
    if (--depth_ == 0) field.clear();
    return true;
  }
  int depth_ = 0;
};

// Bytes from the datagram into an error line: printable ASCII only, and short.
std::string Printable(std::string_view s, std::size_t max = 60) {
  std::string out;
  for (const char c : s.substr(0, max)) {
    out += (c >= 0x20 && c < 0x7F) ? c : '?';
  }
  if (s.size() > max) out += "...";
  return out;
}

std::string Quoted(std::string_view key) {
  std::string out = "\"";  // appended, not "\"" + ...: GCC 12 warns falsely on that (-Wrestrict)
  out += Printable(key);
  out += '"';
  return out;
}

// nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 5: REASON"
// without its prefix and without the "; last read: '<token>'" in REASON: the token holds
// raw bytes, and the byte offset says where.
std::string Reason(std::string what, const std::string& token) {
  const std::size_t column = what.find("column ");
  const std::size_t colon = what.find(": ", column == std::string::npos ? 0 : column);
  if (colon != std::string::npos) what.erase(0, colon + 2);
  const std::string last_read = "; last read: '" + token + "'";
  const std::size_t at = what.find(last_read);
  if (at != std::string::npos) what.erase(at, last_read.size());
  return Printable(what, 160);
}

void Fail(UdpPoseDecoded* out, PoseReject reject, std::string error) {
  out->reject = reject;
  out->error = std::move(error);
}

// The text did not parse: kNonFinite for a number too large for a double, else kMalformed.
void Diagnose(std::string_view text, UdpPoseDecoded* out) {
  ErrorFinder finder;
  Json::sax_parse(text.begin(), text.end(), &finder);
  if (finder.id == 406) {
    Fail(out, PoseReject::kNonFinite,
         (finder.field.empty() ? std::string() : Quoted(finder.field) + ": ") + "the number " +
             Printable(finder.token) + " is too large for a double");
    return;
  }
  Fail(out, PoseReject::kMalformed,
       "not valid JSON at byte " + std::to_string(finder.byte) + ": " +
           Reason(finder.what, finder.token));
}

std::string KindOf(const Json& v) { return std::string(JsonKindName(v.type())); }

// The number at `key`: false with the reject set when it is absent and `required`, or
// present and not a finite number. *value stays NaN when absent.
bool Number(const Json& object, const char* key, bool required, UdpPoseDecoded* out,
            double* value) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) Fail(out, PoseReject::kMalformed, "missing " + Quoted(key));
    return !required;
  }
  if (!it->is_number()) {
    Fail(out, PoseReject::kMalformed, Quoted(key) + " is not a number (got " + KindOf(*it) + ")");
    return false;
  }
  *value = it->get<double>();
  // The parser refuses numbers that overflow, so this does not happen; kept so that no
  // infinity can pass whatever parses the text.
  if (!std::isfinite(*value)) {
    Fail(out, PoseReject::kNonFinite, Quoted(key) + " is not finite");
    return false;
  }
  return true;
}

// An optional standard deviation: absent, or a number > 0.
bool Sigma(const Json& object, const char* key, const char* unit, UdpPoseDecoded* out,
           double* value) {
  if (!Number(object, key, false, out, value)) return false;
  if (std::isnan(*value) || *value > 0.0) return true;
  Fail(out, PoseReject::kMalformed,
       Quoted(key) + " must be > 0 [" + unit + "] (got " + Json(*value).dump() + ")");
  *value = NAN;
  return false;
}

bool Id(const Json& object, UdpPoseDecoded* out) {
  const auto it = object.find("id");
  if (it == object.end()) return true;
  if (it->is_number_unsigned()) {
    const std::uint64_t u = it->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      Fail(out, PoseReject::kMalformed, "\"id\" is out of range (got " + it->dump() + ")");
      return false;
    }
    out->id = static_cast<std::int64_t>(u);
  } else if (it->is_number_integer()) {
    out->id = it->get<std::int64_t>();
  } else {
    Fail(out, PoseReject::kMalformed,
         std::string("\"id\" is not an integer (got ") +
             (it->is_number() ? it->dump() : KindOf(*it)) + ")");
    return false;
  }
  out->has_id = true;
  return true;
}

UdpPoseDecoded Decode(std::span<const std::uint8_t> datagram, std::int64_t want_id) {
  UdpPoseDecoded out;
  if (datagram.size() > kMaxDatagramBytes) {
    Fail(&out, PoseReject::kOversized,
         "datagram of " + std::to_string(datagram.size()) + " bytes (at most " +
             std::to_string(kMaxDatagramBytes) + ")");
    return out;
  }
  if (datagram.empty()) {
    Fail(&out, PoseReject::kMalformed, "empty datagram (one JSON object expected)");
    return out;
  }
  const std::string_view text(reinterpret_cast<const char*>(datagram.data()), datagram.size());
  // No exceptions: a parse error gives a discarded value.
  const Json j = Json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    Diagnose(text, &out);
    return out;
  }
  if (!j.is_object()) {
    Fail(&out, PoseReject::kMalformed,
         std::string("not a JSON object (got ") + KindOf(j) +
             "): send {\"t\": ..., \"x\": ..., \"y\": ..., \"h\": ...}");
    return out;
  }
  double t = NAN, t_sent = NAN;
  Pose2 p{NAN, NAN, NAN};
  if (!Number(j, "t", true, &out, &t) || !Number(j, "x", true, &out, &p.x) ||
      !Number(j, "y", true, &out, &p.y) || !Number(j, "h", true, &out, &p.h) ||
      !Sigma(j, "sigma_xy", "m", &out, &out.sigma_xy) ||
      !Sigma(j, "sigma_h", "rad", &out, &out.sigma_h) ||
      !Number(j, "t_sent", false, &out, &t_sent) || !Id(j, &out)) {
    return out;
  }
  out.t_s = t;
  out.t_sent_s = t_sent;
  out.pose = {p.x, p.y, WrapHeading(p.h)};
  if (want_id >= 0 && out.has_id && out.id != want_id) {
    Fail(&out, PoseReject::kWrongRobot,
         "id " + std::to_string(out.id) + ", not " + std::to_string(want_id));
    return out;
  }
  out.reject = PoseReject::kNone;
  return out;
}

}  // namespace

UdpPoseDecoded DecodeUdpPose(std::span<const std::uint8_t> datagram, std::int64_t want_id) {
  try {
    return Decode(datagram, want_id);
  } catch (const std::exception& e) {  // std::bad_alloc; nlohmann throws nothing here
    UdpPoseDecoded out;
    Fail(&out, PoseReject::kMalformed, std::string("cannot decode: ") + e.what());
    return out;
  }
}

std::string EncodeUdpPose(double t, const Pose2& p, double sigma_xy, double sigma_h,
                          std::int64_t id, double t_sent) {
  // ordered_json: the keys in the documented order, not sorted.
  nlohmann::ordered_json j;
  j["t"] = t;
  j["x"] = p.x;
  j["y"] = p.y;
  j["h"] = p.h;
  if (!std::isnan(sigma_xy)) j["sigma_xy"] = sigma_xy;
  if (!std::isnan(sigma_h)) j["sigma_h"] = sigma_h;
  if (id >= 0) j["id"] = id;
  if (!std::isnan(t_sent)) j["t_sent"] = t_sent;
  return j.dump();
}

}  // namespace diffctl
