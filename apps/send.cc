#include "apps/send.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>

#include "apps/run.h"
#include "io/command_client.h"
#include "io/command_server.h"

namespace diffctl {
namespace {

struct Usage {
  const char* word;
  const char* cmd;
  const char* args;
};
constexpr Usage kUsages[] = {
    {"set-velocity", "set_velocity", "V ANGLE [W]   speed [m/s], direction [rad, world], turn rate [rad/s]"},
    {"set-angular-velocity", "set_angular_velocity", "W   turn in place [rad/s]"},
    {"set-point", "set_point", "X Y [H]   target [m, m, rad]"},
    {"set-trajectory", "set_trajectory", "X,Y[,H] X,Y[,H] ...   set_points in turn"},
    {"follow-path", "follow_path", "V X,Y X,Y ...   the spline through the points at V [m/s]"},
    {"halt", "halt", "   stop now"},
    {"status", "status", "   pose, mode, target, θ̂, timing"},
};

const Usage& Find(const std::string& word) {
  for (const Usage& u : kUsages) {
    if (word == u.word || word == u.cmd) return u;
  }
  std::string known;
  for (const Usage& u : kUsages) known += std::string(known.empty() ? "" : ", ") + u.word;
  throw std::invalid_argument(fmt::format("unknown command '{}' (known: {})", word, known));
}

double Number(const std::string& text, const char* what, const Usage& u) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw std::invalid_argument(fmt::format("{}: {} must be a finite number, got '{}' (usage: {} {})",
                                            u.word, what, text, u.word, u.args));
  }
  return v;
}

nlohmann::ordered_json Point(const std::string& text, bool allow_h, const Usage& u) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (parts.size() < 2 || parts.size() > (allow_h ? 3u : 2u)) {
    throw std::invalid_argument(fmt::format("{}: a point is {}, got '{}'", u.word,
                                            allow_h ? "X,Y or X,Y,H" : "X,Y", text));
  }
  nlohmann::ordered_json p = nlohmann::ordered_json::array();
  for (const std::string& s : parts) p.push_back(Number(s, "a coordinate", u));
  return p;
}

void Arity(const std::vector<std::string>& w, std::size_t lo, std::size_t hi, const Usage& u) {
  const std::size_t n = w.size() - 1;
  if (n < lo || n > hi) {
    throw std::invalid_argument(fmt::format("{}: expected {} (got {} argument{})", u.word, u.args,
                                            n, n == 1 ? "" : "s"));
  }
}

using Json = nlohmann::ordered_json;

void PrintStatus(const Json& j) {
  auto num = [&](const Json& v) { return v.is_number() ? v.get<double>() : NAN; };
  const Json pose = j.value("pose", Json::array({0, 0, 0}));
  fmt::print("t {:.2f} s   mode {}{}\n", num(j.value("t", Json(0.0))),
             j.value("mode", std::string("?")),
             j.contains("reason") ? " (" + j["reason"].get<std::string>() + ")" : "");
  fmt::print("estimate  x {:+.4f} m  y {:+.4f} m  h {:+.4f} rad\n", num(pose[0]), num(pose[1]), num(pose[2]));
  if (j.contains("truth")) {
    const auto& t = j["truth"];
    fmt::print("truth     x {:+.4f} m  y {:+.4f} m  h {:+.4f} rad\n", num(t[0]), num(t[1]), num(t[2]));
  }
  if (j.contains("target") && j["target"].is_object()) {
    const auto& t = j["target"];
    fmt::print("target    {} of {}: x {:+.4f} y {:+.4f}\n", t.value("index", 0) + 1, t.value("count", 0),
               num(t.value("x", Json(0.0))), num(t.value("y", Json(0.0))));
  } else {
    fmt::print("target    none\n");
  }
  if (j.contains("theta")) fmt::print("theta     {}\n", j["theta"].dump());
  if (j.contains("commands")) {
    const auto& c = j["commands"];
    fmt::print("commands  {} accepted, {} rejected, {} watchdog stops{}\n", c.value("accepted", 0),
               c.value("rejected", 0), c.value("watchdog_stops", 0),
               c.contains("last_rejection") ? "; last rejection: " + c["last_rejection"].get<std::string>()
                                            : "");
  }
  if (j.contains("timing")) {
    for (const auto& [name, t] : j["timing"].items()) {
      fmt::print("timing    {:<10} {:>8} runs {:>4} overruns  wake p99 {:>8.1f} µs  exec p99 {:>7.1f} µs\n",
                 name, t.value("activations", 0), t.value("overruns", 0),
                 num(t["wake_latency"].value("p99_us", Json(0.0))),
                 num(t["execution"].value("p99_us", Json(0.0))));
    }
  }
}

}  // namespace

std::string SendUsage() {
  std::string s;
  for (const Usage& u : kUsages) s += fmt::format("  {} {}\n", u.word, u.args);
  return s;
}

nlohmann::ordered_json BuildRequest(const std::vector<std::string>& w) {
  if (w.empty()) throw std::invalid_argument("no command given (commands:\n" + SendUsage() + ")");
  const Usage& u = Find(w[0]);
  nlohmann::ordered_json j;
  j["cmd"] = u.cmd;
  const std::string cmd = u.cmd;
  if (cmd == "set_velocity") {
    Arity(w, 2, 3, u);
    j["v"] = Number(w[1], "V", u);
    j["angle"] = Number(w[2], "ANGLE", u);
    if (w.size() == 4) j["w"] = Number(w[3], "W", u);
  } else if (cmd == "set_angular_velocity") {
    Arity(w, 1, 1, u);
    j["w"] = Number(w[1], "W", u);
  } else if (cmd == "set_point") {
    Arity(w, 2, 3, u);
    j["x"] = Number(w[1], "X", u);
    j["y"] = Number(w[2], "Y", u);
    if (w.size() == 4) j["h"] = Number(w[3], "H", u);
  } else if (cmd == "set_trajectory") {
    Arity(w, 1, 100000, u);
    j["points"] = nlohmann::ordered_json::array();
    for (std::size_t i = 1; i < w.size(); ++i) j["points"].push_back(Point(w[i], true, u));
  } else if (cmd == "follow_path") {
    Arity(w, 3, 100000, u);
    j["v"] = Number(w[1], "V", u);
    j["points"] = nlohmann::ordered_json::array();
    for (std::size_t i = 2; i < w.size(); ++i) j["points"].push_back(Point(w[i], false, u));
  } else {
    Arity(w, 0, 0, u);
  }
  return j;
}

int RunSend(const SendOptions& o) {
  std::string line;
  bool is_status = false;
  try {
    if (!o.json.empty()) {
      if (!o.words.empty()) throw std::invalid_argument("give --json or COMMAND ARGS, not both");
      line = o.json;
      is_status = o.json.find("\"status\"") != std::string::npos;
    } else {
      const nlohmann::ordered_json j = BuildRequest(o.words);
      line = j.dump();
      is_status = j["cmd"] == "status";
    }
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "diffctl send: {}\n", e.what());
    return 1;
  }
  const ListenAddress to = ParseListenAddress(o.to);
  std::string reply;
  try {
    const std::string token = ReadToken(o.token, o.token_file, nullptr);
    CommandClient client(to.host, to.port, o.timeout_s, token);
    reply = client.Request(line);
  } catch (const std::exception& e) {
    fmt::print(stderr, "diffctl send: {} (is `diffctl run` running there?)\n", e.what());
    return 2;
  }
  if (o.raw) std::cout << reply << '\n';
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(reply, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("ok")) {
    fmt::print(stderr, "diffctl send: not a reply: {}\n", reply);
    return 1;
  }
  if (j["ok"] != true) {
    fmt::print(stderr, "diffctl send: error: {}\n", j.value("error", std::string("(no message)")));
    return 1;
  }
  if (!o.raw) {
    if (is_status) {
      PrintStatus(j);
    } else {
      std::cout << "ok\n";
    }
  }
  return 0;
}

}  // namespace diffctl
