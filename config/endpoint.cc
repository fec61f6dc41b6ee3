#include "config/endpoint.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <charconv>

namespace diffctl {

bool IsIpv4Address(std::string_view text) {
  in_addr a{};
  return inet_pton(AF_INET, std::string(text).c_str(), &a) == 1;
}

bool ParseEndpoint(std::string_view text, Endpoint* out, std::string* why) {
  Endpoint e;
  std::string_view host, port;
  if (text.starts_with('[')) {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      *why = "an IPv6 address is written [address]:port";
      return false;
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
    e.ipv6 = true;
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) {
      *why = "expected address:port";
      return false;
    }
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) {
      *why = "an IPv6 address is written [address]:port";
      return false;
    }
  }
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535) {
    *why = "the port must be a number from 1 to 65535";
    return false;
  }
  e.port = static_cast<std::uint16_t>(value);
  e.address = std::string(host);
  if (e.ipv6) {
    in6_addr a{};
    if (inet_pton(AF_INET6, e.address.c_str(), &a) != 1) {
      *why = "not a numeric IPv6 address";
      return false;
    }
    e.multicast = a.s6_addr[0] == 0xff;
  } else {
    in_addr a{};
    if (inet_pton(AF_INET, e.address.c_str(), &a) != 1) {
      *why = "not a numeric IPv4 address (names are not looked up)";
      return false;
    }
    const std::uint32_t h = ntohl(a.s_addr);
    e.multicast = (h >> 28) == 0xE;
  }
  *out = e;
  return true;
}

}  // namespace diffctl
