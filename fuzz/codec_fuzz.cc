// libFuzzer target of the command protocol codec (io/protocol.h): arbitrary
// bytes through LineFramer (in chunks the input chooses) and ParseRequest,
// replies through Encode*, with the codec's invariants checked; a violation
// aborts (a finding), as does any crash or sanitizer report.
//
// Invariants: a result is ok with an empty error or not ok with a non-empty
// one-line error; an ok motion request has an empty command.points span and
// passes ValidateCommand once bound to its points; id_json is empty or a JSON
// number or string; every reply is one line of JSON starting with "ok"; the
// framer's events do not depend on how the bytes were chunked (checked
// against a plain reference split).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/commands.h"
#include "core/message.h"
#include "core/params.h"
#include "io/protocol.h"

namespace {

using diffctl::LineFramer;

[[noreturn]] void Violation(const char* what, std::string_view detail) {
  std::fprintf(stderr, "codec_fuzz invariant violated: %s: %.*s\n", what,
               static_cast<int>(std::min<std::size_t>(detail.size(), 400)), detail.data());
  std::abort();
}

void CheckReply(const std::string& reply) {
  if (reply.empty() || reply.back() != '\n' || reply.find('\n') != reply.size() - 1) {
    Violation("reply is not one line", reply);
  }
  if (reply.rfind("{\"ok\":", 0) != 0) Violation("reply does not start with ok", reply);
  if (!nlohmann::json::accept(std::string_view(reply).substr(0, reply.size() - 1))) {
    Violation("reply is not JSON", reply);
  }
}

void CheckResult(std::string_view line, const diffctl::ParseResult& r,
                 const diffctl::Params& params) {
  if (r.ok != r.error.empty()) Violation("ok must go with an empty error", line);
  if (r.error.find('\n') != std::string::npos) Violation("error is not one line", r.error);
  if (!r.id_json.empty()) {
    const nlohmann::json id = nlohmann::json::parse(r.id_json, nullptr, false);
    if (!(id.is_number() || id.is_string())) Violation("id_json is not a number or string", line);
  }
  if (r.ok && r.request.kind == diffctl::RequestKind::kMotion) {
    if (!r.request.command.points.empty()) Violation("command.points not empty", line);
    diffctl::Command bound = r.request.command;
    bound.points = std::span<const diffctl::Waypoint>(r.request.points);
    diffctl::Message why;
    if (!diffctl::ValidateCommand(bound, params, &why)) Violation("accepted but invalid", line);
  }
  if (r.ok && r.request.kind == diffctl::RequestKind::kAuth &&
      (r.request.token.empty() || r.request.token.size() > 256)) {
    Violation("token length", line);
  }
  CheckReply(r.ok ? diffctl::EncodeOk(r.id_json) : diffctl::EncodeError(r.error, r.id_json));
}

// The framer's events as text ("\x01" marks an over-long line).
struct Events {
  std::vector<std::string> list;
  void operator()(const LineFramer::Event& e) {
    if (e.kind == LineFramer::Event::kLine) {
      if (e.line.size() > kMax || e.line.find('\n') != std::string_view::npos) {
        Violation("framer line too long or holds a newline", e.line);
      }
      list.emplace_back(e.line);
    } else {
      list.emplace_back("\x01");
    }
  }
  std::size_t kMax;
};

// What a framer of `max` must report for `bytes`, done the obvious way.
std::vector<std::string> ReferenceSplit(std::string_view bytes, std::size_t max) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t nl; (nl = bytes.find('\n', start)) != std::string_view::npos; start = nl + 1) {
    const std::string_view line = bytes.substr(start, nl - start);
    out.emplace_back(line.size() > max ? std::string_view("\x01") : line);
  }
  if (bytes.size() - start > max) out.emplace_back("\x01");  // reported before its newline
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const diffctl::Params params;
  if (size == 0) return 0;
  // The first byte chooses the chunk size and the framer's limit; the rest is the stream.
  const unsigned control = data[0];
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);

  // The whole input as one line.
  CheckResult(bytes, diffctl::ParseRequest(bytes, params), params);

  // Framed in chunks of 1..64 bytes, with a 4096-byte limit or a small one.
  const std::size_t chunk = 1 + (control & 63);
  const std::size_t max = (control & 64) ? 16 : 4096;
  LineFramer framer(max);
  Events events{{}, max};
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    framer.Feed(bytes.substr(at, chunk), [&](const LineFramer::Event& e) {
      events(e);
      if (e.kind == LineFramer::Event::kLine) {
        CheckResult(e.line, diffctl::ParseRequest(e.line, params), params);
      } else {
        CheckReply(diffctl::EncodeError(diffctl::TooLongLineError(max), ""));
      }
    });
  }
  if (events.list != ReferenceSplit(bytes, max))
    Violation("framer differs from a plain split", bytes);
  const bool tail = bytes.find_last_of('\n') != bytes.size() - 1 && !bytes.empty();
  if (framer.partial() != tail) Violation("framer partial() wrong", bytes);

  // Arbitrary bytes as an error text (invalid UTF-8, NULs, control characters).
  CheckReply(diffctl::EncodeError(bytes, "1"));
  (void)diffctl::EncodeObject(bytes, "\"x\"");

  // TokenEquals agrees with ==.
  const std::string_view a = bytes.substr(0, bytes.size() / 2), b = bytes.substr(bytes.size() / 2);
  if (diffctl::TokenEquals(a, b) != (a == b) || !diffctl::TokenEquals(a, a)) {
    Violation("TokenEquals", bytes);
  }
  return 0;
}
