// `diffctl send` (docs/protocol.md): the chapter's test application. Builds one
// protocol request from the command line (or takes --json), sends it to a
// running `diffctl run`, prints the reply readably; exit 1 on an error reply,
// 2 when the server cannot be reached.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace diffctl {

inline constexpr int kDefaultCommandPort = 7070;     // `diffctl run --listen`'s default

struct SendOptions {
  std::string to = "127.0.0.1:7070";
  std::string token, token_file;
  std::string json;                // a raw request line instead of COMMAND ARGS
  std::vector<std::string> words;  // COMMAND ARGS...
  double timeout_s = 5.0;
  bool raw = false;  // print the reply line as it came
  double hold_s = 0.0;  // --hold S: renew a velocity command for S seconds, then halt
  bool repeat = false;  // --repeat: renew it until Ctrl-C, then halt
  double every_s = 0.2;  // --every: the renewal period, below supervisor.command_timeout (0.5 s)
};

/// The server of --to: "HOST:PORT", "HOST" (port 7070), ":PORT" or "PORT"
/// (host 127.0.0.1), "[V6]:PORT", "[V6]" or a bare IPv6 literal (port
/// 7070). Throws std::invalid_argument naming what is wrong.
struct SendAddress {
  std::string host;
  int port = kDefaultCommandPort;
};
SendAddress ParseSendAddress(const std::string& text);

/// The request of `words` (e.g. {"set-point", "1", "0.5"}); throws
/// std::invalid_argument naming the bad word and the command's usage.
nlohmann::ordered_json BuildRequest(const std::vector<std::string>& words);

/// The usage lines of the commands, for --help.
std::string SendUsage();

int RunSend(const SendOptions& options);

}  // namespace diffctl
