// For the page's server tests: blocking HTTP and WebSocket clients with read
// timeouts (a broken server fails a test instead of hanging it), whose Host,
// Origin and source address the test chooses.
#pragma once

#include <sys/socket.h>
#include <sys/time.h>

#include <string>
#include <utility>
#include <vector>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace diffctl::test {

namespace web {
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
}  // namespace web

inline void SetReadTimeout(web::tcp::socket& s, double seconds) {
  timeval tv{};
  tv.tv_sec = static_cast<int>(seconds);
  tv.tv_usec = static_cast<int>((seconds - static_cast<double>(tv.tv_sec)) * 1e6);
  setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

/// A socket connected to 127.0.0.1:port from `source` (any 127.0.0.0/8
/// address: a second "machine" on loopback).
inline void ConnectFrom(web::tcp::socket& s, int port, const std::string& source, int receive_buffer = 0) {
  namespace asio = boost::asio;
  s.open(web::tcp::v4());
  if (receive_buffer > 0) s.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
  s.bind(web::tcp::endpoint(asio::ip::make_address(source), 0));
  s.connect(web::tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  SetReadTimeout(s, 10.0);
}

struct WsOptions {
  std::string origin = {};     // empty: no Origin header (not a browser)
  std::string host = {};       // empty: 127.0.0.1:PORT
  std::string source = "127.0.0.1";
  int receive_buffer = 0;      // SO_RCVBUF; 0: the default
};

/// A blocking WebSocket client; the constructor throws when the handshake is
/// refused (WsHandshakeStatus says with which HTTP status).
class Ws {
 public:
  explicit Ws(int port, WsOptions o = {}) : ws_(io_) {
    ConnectFrom(ws_.next_layer(), port, o.source, o.receive_buffer);
    const std::string host = o.host.empty() ? "127.0.0.1:" + std::to_string(port) : o.host;
    ws_.set_option(web::websocket::stream_base::decorator([origin = o.origin](web::websocket::request_type& req) {
      if (!origin.empty()) req.set(web::http::field::origin, origin);
    }));
    ws_.read_message_max(16 << 20);
    ws_.handshake(host, "/ws");
  }
  nlohmann::json Read() {
    web::beast::flat_buffer b;
    ws_.read(b);
    return nlohmann::json::parse(web::beast::buffers_to_string(b.data()));
  }
  /// The next message that is not a frame, scene or history (a reply).
  nlohmann::json Reply() {
    for (;;) {
      nlohmann::json m = Read();
      if (!m.contains("type")) return m;
    }
  }
  /// The next message of `type`, skipping others.
  nlohmann::json Next(const std::string& type) {
    for (;;) {
      nlohmann::json m = Read();
      if (m.value("type", "") == type) return m;
    }
  }
  void Send(const std::string& text, bool binary = false) {
    ws_.binary(binary);
    ws_.write(boost::asio::buffer(text));
  }
  /// True when the server closes the WebSocket (reads past any messages).
  bool ClosedByServer() {
    try {
      for (;;) {
        web::beast::flat_buffer b;
        ws_.read(b);
      }
    } catch (const boost::system::system_error& e) {
      return e.code() == web::websocket::error::closed || e.code() == boost::asio::error::eof ||
             e.code() == boost::asio::error::connection_reset;
    }
  }

 private:
  boost::asio::io_context io_;
  web::websocket::stream<web::tcp::socket> ws_;
};

/// One HTTP/1.1 request with the given headers on a new connection; the response.
inline web::http::response<web::http::string_body> HttpRequest(
    int port, const std::string& target, const std::vector<std::pair<std::string, std::string>>& headers,
    web::http::verb verb = web::http::verb::get) {
  namespace http = web::http;
  boost::asio::io_context io;
  web::tcp::socket s(io);
  ConnectFrom(s, port, "127.0.0.1");
  http::request<http::empty_body> req{verb, target, 11};
  for (const auto& [name, value] : headers) req.set(name, value);
  http::write(s, req);
  web::beast::flat_buffer b;
  http::response_parser<http::string_body> parser;
  if (verb == http::verb::head) parser.skip(true);
  http::read(s, b, parser);
  return parser.release();
}

/// The HTTP status of a WebSocket upgrade request to /ws with this Host and Origin.
inline int WsHandshakeStatus(int port, const std::string& host, const std::string& origin) {
  std::vector<std::pair<std::string, std::string>> h = {{"Host", host},
                                                        {"Upgrade", "websocket"},
                                                        {"Connection", "Upgrade"},
                                                        {"Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="},
                                                        {"Sec-WebSocket-Version", "13"}};
  if (!origin.empty()) h.emplace_back("Origin", origin);
  namespace http = web::http;
  boost::asio::io_context io;
  web::tcp::socket s(io);
  ConnectFrom(s, port, "127.0.0.1");
  http::request<http::empty_body> req{http::verb::get, "/ws", 11};
  for (const auto& [name, value] : h) req.set(name, value);
  http::write(s, req);
  web::beast::flat_buffer b;
  http::response_parser<http::empty_body> parser;
  parser.skip(true);  // a 101 has no body; a refusal's body is not needed
  http::read_header(s, b, parser);
  return static_cast<int>(parser.get().result_int());
}

/// A keep-alive HTTP connection: it stays open (and counted by the server) between requests.
class HttpConnection {
 public:
  explicit HttpConnection(int port) : s_(io_), port_(port) { ConnectFrom(s_, port, "127.0.0.1"); }
  web::http::response<web::http::string_body> Get(const std::string& target) {
    namespace http = web::http;
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1:" + std::to_string(port_));
    req.keep_alive(true);
    http::write(s_, req);
    http::response_parser<http::string_body> parser;
    http::read(s_, b_, parser);
    return parser.release();
  }

 private:
  boost::asio::io_context io_;
  web::tcp::socket s_;
  web::beast::flat_buffer b_;
  int port_;
};

/// A TCP protocol client from `source` (CommandClient always connects from
/// 127.0.0.1): one line out, one reply line back.
class LineClient {
 public:
  LineClient(int port, const std::string& source) : s_(io_) { ConnectFrom(s_, port, source); }
  std::string Request(const std::string& line) {
    boost::asio::write(s_, boost::asio::buffer(line + "\n"));
    return ReadLine();
  }
  std::string ReadLine() {
    const std::size_t n = boost::asio::read_until(s_, boost::asio::dynamic_buffer(in_), '\n');
    std::string line = in_.substr(0, n - 1);
    in_.erase(0, n);
    return line;
  }

 private:
  boost::asio::io_context io_;
  web::tcp::socket s_;
  std::string in_;
};

}  // namespace diffctl::test
