// A UDP endpoint written "address:port" (IPv4 `127.0.0.1:10010`, IPv6
// `[::1]:10010`): where a pose source listens (docs/pose-sources.md). Numeric
// addresses only: no name is looked up at run time.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace diffctl {

struct Endpoint {
  std::string address;  // the numeric address, without brackets
  std::uint16_t port = 0;
  bool ipv6 = false;
  bool multicast = false;  // 224.0.0.0/4 or ff00::/8: a group to join
};

/// Parses `text`; on failure returns false with `*why` saying what is wrong.
/// Port 0 (the system picks one) parses; a config refuses it.
bool ParseEndpoint(std::string_view text, Endpoint* out, std::string* why);

/// True when `text` is a numeric IPv4 address (a multicast interface).
bool IsIpv4Address(std::string_view text);

/// The league's SSL-Vision group, for real fields; and the plain UDP default.
inline constexpr std::string_view kSslVisionDefaultListen = "224.5.23.2:10006";
inline constexpr std::string_view kUdpPoseDefaultListen = "127.0.0.1:10010";

}  // namespace diffctl
