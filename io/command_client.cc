#include "io/command_client.h"

#include <array>
#include <chrono>
#include <functional>
#include <stdexcept>
#include <utility>  // before Asio (std::exchange)

#include <boost/asio.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace diffctl {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

struct CommandClient::Impl {
  asio::io_context io;
  tcp::socket socket{io};
  std::string buffer;  // bytes read past the last line
  std::string where;
  double timeout_s = 5.0;

  // Runs the io context until `done` or the timeout; on timeout cancels.
  template <class Done>
  void RunUntil(Done&& done, double timeout_s) {
    io.restart();
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(timeout_s));
    while (!done()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline || io.stopped()) break;
      io.run_one_for(deadline - now);
    }
    if (!done()) {
      boost::system::error_code ec;
      socket.cancel(ec);
      io.restart();
      io.run_for(std::chrono::milliseconds(100));  // let the cancelled handlers run
    }
  }
};

CommandClient::CommandClient(const std::string& host, int port, double timeout_s,
                             const std::string& token)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.where = fmt::format("{}:{}", host, port);
  s.timeout_s = timeout_s;
  boost::system::error_code ec;
  tcp::resolver resolver(s.io);
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (ec) throw std::runtime_error(fmt::format("cannot resolve {}: {}", host, ec.message()));
  bool done = false;
  boost::system::error_code result = asio::error::timed_out;
  asio::async_connect(s.socket, endpoints, [&](boost::system::error_code e, const tcp::endpoint&) {
    result = e;
    done = true;
  });
  s.RunUntil([&] { return done; }, timeout_s);
  if (!done || result) {
    throw std::runtime_error(fmt::format("cannot connect to {}: {}", s.where,
                                         done ? result.message() : "timed out"));
  }
  s.socket.set_option(tcp::no_delay(true), ec);
  if (!token.empty()) {
    const nlohmann::json auth = {{"cmd", "auth"}, {"token", token}};
    const std::string reply =
        Request(auth.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    if (reply.find("\"ok\":true") == std::string::npos) {
      throw std::runtime_error(fmt::format("{} refused the token: {}", s.where, reply));
    }
  }
}

CommandClient::~CommandClient() = default;

void CommandClient::SendRaw(const std::string& bytes) {
  Impl& s = *impl_;
  bool done = false;
  boost::system::error_code result;
  asio::async_write(s.socket, asio::buffer(bytes), [&](boost::system::error_code e, std::size_t) {
    result = e;
    done = true;
  });
  s.RunUntil([&] { return done; }, s.timeout_s);
  if (!done || result) {
    throw std::runtime_error(fmt::format("cannot send to {}: {}", s.where,
                                         done ? result.message() : "timed out"));
  }
}

std::string CommandClient::ReadLine() {
  Impl& s = *impl_;
  bool done = false;
  boost::system::error_code result;
  std::size_t n = 0;
  asio::async_read_until(s.socket, asio::dynamic_buffer(s.buffer), '\n',
                         [&](boost::system::error_code e, std::size_t k) {
                           result = e;
                           n = k;
                           done = true;
                         });
  s.RunUntil([&] { return done; }, s.timeout_s);
  if (!done) throw std::runtime_error(fmt::format("no reply from {} within {:g} s", s.where, s.timeout_s));
  if (result) {
    throw std::runtime_error(fmt::format("{} closed the connection ({})", s.where, result.message()));
  }
  std::string line = s.buffer.substr(0, n - 1);
  s.buffer.erase(0, n);
  return line;
}

std::string CommandClient::Request(const std::string& line) {
  SendRaw(line + "\n");
  return ReadLine();
}

bool CommandClient::ClosedByPeer(double timeout_s) {
  Impl& s = *impl_;
  bool done = false;
  boost::system::error_code result;
  std::array<char, 256> sink{};
  // Reads (and drops) whatever comes until EOF or the timeout.
  std::function<void()> read = [&] {
    s.socket.async_read_some(asio::buffer(sink), [&](boost::system::error_code e, std::size_t) {
      if (e) {
        result = e;
        done = true;
      } else {
        read();
      }
    });
  };
  read();
  s.RunUntil([&] { return done; }, timeout_s);
  return done && (result == asio::error::eof || result == asio::error::connection_reset);
}

}  // namespace diffctl
