// A blocking client of the command server, for `diffctl send` and tests:
// connect, (authenticate,) send lines, read one reply per line, all within a
// timeout.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace diffctl {

class CommandClient {
 public:
  /// Connects to host:port within timeout_s; throws std::runtime_error with
  /// a clear message ("cannot connect to 127.0.0.1:7070: Connection refused").
  /// With a token, sends the auth line first and throws if it is refused.
  CommandClient(const std::string& host, int port, double timeout_s, const std::string& token = "");
  ~CommandClient();
  CommandClient(const CommandClient&) = delete;
  CommandClient& operator=(const CommandClient&) = delete;

  /// Sends one line (a '\n' is added) and returns the reply line without its
  /// newline; throws std::runtime_error on a timeout or a closed connection.
  std::string Request(const std::string& line);
  /// Sends raw bytes (tests: partial lines, byte by byte).
  void SendRaw(const std::string& bytes);
  /// Reads one reply line; throws on timeout or a closed connection.
  std::string ReadLine();
  /// True when the server has closed the connection (reads EOF within timeout_s).
  bool ClosedByPeer(double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace diffctl
