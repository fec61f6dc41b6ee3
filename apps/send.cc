#include "apps/send.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <thread>

#include <fmt/format.h>

#include "apps/run.h"
#include "io/command_client.h"

namespace diffctl {
namespace {

struct Usage {
  const char* word;
  const char* cmd;
  const char* args;  // "" when the command takes none
  const char* what;
};
constexpr Usage kUsages[] = {
    {"set-velocity", "set_velocity", "V ANGLE [W]",
     "speed [m/s], direction [rad, world], turn rate [rad/s]; stops after 0.5 s unless "
     "--hold S or --repeat renews it"},
    {"set-angular-velocity", "set_angular_velocity", "W",
     "turn in place [rad/s]; renewed like set-velocity"},
    {"set-point", "set_point", "X Y [H]", "target [m, m, rad]"},
    {"set-trajectory", "set_trajectory", "X,Y[,H] X,Y[,H] ...", "set_points in turn"},
    {"follow-path", "follow_path", "V X,Y X,Y ...", "the spline through the points at V [m/s]"},
    {"halt", "halt", "", "stop now"},
    {"status", "status", "", "pose, mode, target, θ̂, timing"},
};

const Usage& Find(const std::string& word) {
  for (const Usage& u : kUsages) {
    if (word == u.word || word == u.cmd) return u;
  }
  std::string known;
  for (const Usage& u : kUsages) known += std::string(known.empty() ? "" : ", ") + u.word;
  throw std::invalid_argument(fmt::format("unknown command '{}' (known: {})", word, known));
}

// "set-point X Y [H]", "status".
std::string Synopsis(const Usage& u) {
  return *u.args == '\0' ? std::string(u.word) : fmt::format("{} {}", u.word, u.args);
}

double Number(const std::string& text, const char* what, const Usage& u) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw std::invalid_argument(fmt::format("{}: {} must be a finite number, got '{}' (usage: {})",
                                            u.word, what, text, Synopsis(u)));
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
  if (n >= lo && n <= hi) return;
  if (hi == 0) {
    std::string got;
    for (std::size_t i = 1; i < w.size(); ++i) got += fmt::format("{}'{}'", i > 1 ? " " : "", w[i]);
    throw std::invalid_argument(fmt::format("{} takes no arguments (got {})", u.word, got));
  }
  throw std::invalid_argument(fmt::format("{}: expected {} (got {} argument{}; usage: {})", u.word,
                                          u.args, n, n == 1 ? "" : "s", Synopsis(u)));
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
  for (const Usage& u : kUsages) s += fmt::format("  {:<38} {}\n", Synopsis(u), u.what);
  return s;
}

SendAddress ParseSendAddress(const std::string& text) {
  const auto is_port = [](const std::string& p) {
    return !p.empty() && p.size() <= 5 &&
           std::all_of(p.begin(), p.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  SendAddress a;
  a.host = "127.0.0.1";
  std::string port;
  if (text.empty()) throw std::invalid_argument("--to: expected HOST[:PORT], got ''");
  if (text.front() == '[') {  // [V6] or [V6]:PORT
    const std::size_t close = text.find(']');
    if (close == std::string::npos || close == 1 ||
        (close + 1 < text.size() && text[close + 1] != ':')) {
      throw std::invalid_argument(fmt::format("--to '{}': expected [IPV6] or [IPV6]:PORT", text));
    }
    a.host = text.substr(1, close - 1);
    if (close + 1 < text.size()) port = text.substr(close + 2);
    if (close + 1 < text.size() && port.empty()) {
      throw std::invalid_argument(fmt::format("--to '{}': the port is missing after ':'", text));
    }
  } else if (std::count(text.begin(), text.end(), ':') > 1) {
    a.host = text;  // a bare IPv6 literal: its colons are not a port's
  } else if (const std::size_t colon = text.find(':'); colon != std::string::npos) {
    if (colon > 0) a.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (port.empty()) {
      throw std::invalid_argument(fmt::format("--to '{}': the port is missing after ':'", text));
    }
  } else if (is_port(text)) {
    port = text;  // a port alone: on this machine
  } else {
    a.host = text;  // a host alone: the default port
  }
  if (!port.empty()) {
    if (!is_port(port) || std::stoi(port) < 1 || std::stoi(port) > 65535) {
      throw std::invalid_argument(
          fmt::format("--to '{}': the port must be a number from 1 to 65535, got '{}'", text, port));
    }
    a.port = std::stoi(port);
  }
  return a;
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

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSendSignal(int) { g_stop.store(true); }

// Whether the request is one the velocity watchdog stops (so that --hold and
// --repeat renew it).
bool IsWatched(const std::string& cmd) {
  return cmd == "set_velocity" || cmd == "set_angular_velocity";
}

// The printed error of a reply that is not {"ok": true}; "" when it is.
std::string ReplyError(const std::string& reply) {
  const Json j = Json::parse(reply, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("ok")) return "not a reply: " + reply;
  if (j["ok"] == true) return {};
  return "error: " + j.value("error", std::string("(no message)"));
}

// Renews `line` every o.every_s until `hold_s` has passed (0: until
// Ctrl-C), then sends halt. Returns the exit code.
int Hold(CommandClient& client, const std::string& line, const SendOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(o.repeat ? 1e9 : o.hold_s));
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(o.every_s));
  g_stop.store(false);
  std::signal(SIGINT, OnSendSignal);
  std::signal(SIGTERM, OnSendSignal);
  int renewals = 0;
  std::string error;
  for (auto next = start + interval; !g_stop.load() && Clock::now() < end; next += interval) {
    // Short waits, so that Ctrl-C halts at once.
    while (!g_stop.load() && Clock::now() < std::min(next, end)) {
      std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(20),
                                                            std::min(next, end) - Clock::now()));
    }
    if (g_stop.load() || Clock::now() >= end) break;
    error = ReplyError(client.Request(line));
    if (!error.empty()) break;
    ++renewals;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const std::string halt_error = ReplyError(client.Request(R"({"cmd":"halt"})"));
  const double held_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!error.empty()) {
    fmt::print(stderr, "diffctl send: renewal {} {} (halted)\n", renewals + 1, error);
    return 1;
  }
  if (!halt_error.empty()) {
    fmt::print(stderr, "diffctl send: halt: {}\n", halt_error);
    return 1;
  }
  fmt::print("ok: renewed {} times in {:.1f} s{}, then halted\n", renewals, held_s,
             g_stop.load() ? " (interrupted)" : "");
  return 0;
}

}  // namespace

int RunSend(const SendOptions& o) {
  std::string line, cmd;
  SendAddress to;
  try {
    if (!o.json.empty()) {
      if (!o.words.empty()) throw std::invalid_argument("give --json or COMMAND ARGS, not both");
      line = o.json;
      const Json j = Json::parse(o.json, nullptr, false);
      if (j.is_object() && j.contains("cmd") && j["cmd"].is_string()) cmd = j["cmd"].get<std::string>();
    } else {
      const nlohmann::ordered_json j = BuildRequest(o.words);
      line = j.dump();
      cmd = j["cmd"].get<std::string>();
    }
    if (o.hold_s > 0.0 && o.repeat) throw std::invalid_argument("give --hold or --repeat, not both");
    if ((o.hold_s > 0.0 || o.repeat) && !IsWatched(cmd)) {
      throw std::invalid_argument(
          "--hold and --repeat renew set-velocity and set-angular-velocity, which stop after "
          "supervisor.command_timeout unless renewed; the other commands hold by themselves");
    }
    to = ParseSendAddress(o.to);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "diffctl send: {}\n", e.what());
    return 1;
  }
  std::unique_ptr<CommandClient> client;
  std::string reply;
  try {
    const std::string token = ReadToken(o.token, o.token_file, nullptr);
    client = std::make_unique<CommandClient>(to.host, to.port, o.timeout_s, token);
    reply = client->Request(line);
  } catch (const std::exception& e) {
    // Nothing listens there: the likely cause is a node that is not running.
    const bool refused = std::string_view(e.what()).find("onnection refused") != std::string_view::npos;
    fmt::print(stderr, "diffctl send: {}{}\n", e.what(),
               refused ? " (is `diffctl run` running there?)" : "");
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
  if (o.hold_s > 0.0 || o.repeat) {
    try {
      return Hold(*client, line, o);
    } catch (const std::exception& e) {
      fmt::print(stderr, "diffctl send: {} (the robot stops by itself within "
                         "supervisor.command_timeout)\n", e.what());
      return 2;
    }
  }
  if (!o.raw) {
    if (cmd == "status") {
      PrintStatus(j);
    } else {
      std::cout << "ok\n";
    }
  }
  return 0;
}

}  // namespace diffctl
