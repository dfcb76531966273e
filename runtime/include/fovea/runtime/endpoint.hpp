#pragma once
// HOST:PORT endpoints of the three programs.

#include <cstdint>
#include <string>

namespace fovea::runtime {

struct Endpoint {
  std::string host = "127.0.0.1";  ///< IPv4/IPv6 literal or a host name (connecting only)
  std::uint16_t port = 0;          ///< 0 for a listener: an ephemeral port
};

/// Parses "HOST:PORT" ("[::1]:PORT" for IPv6). Throws fovea::ConfigError naming `field` when
/// the text has no colon, an empty host, or a port that is not an integer in [0, 65535]
/// ([1, 65535] when `allow_port_zero` is false).
Endpoint parse_endpoint(const std::string& text, const std::string& field,
                        bool allow_port_zero = true);

/// "HOST:PORT" (brackets around IPv6 literals).
std::string to_string(const Endpoint& endpoint);

}  // namespace fovea::runtime
