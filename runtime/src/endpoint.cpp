#include "fovea/runtime/endpoint.hpp"

#include <charconv>

#include "fovea/core/errors.hpp"

namespace fovea::runtime {

Endpoint parse_endpoint(const std::string& text, const std::string& field, bool allow_port_zero) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) {
    throw ConfigError(field, "'" + text + "' is not HOST:PORT");
  }
  std::string host = text.substr(0, colon);
  const std::string port_text = text.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string::npos) {
    throw ConfigError(field, "'" + text + "': an IPv6 address must be written [ADDRESS]:PORT");
  }
  if (host.empty()) throw ConfigError(field, "'" + text + "' has no host");
  unsigned value = 0;
  const auto [end, ec] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), value);
  const unsigned lowest = allow_port_zero ? 0u : 1u;
  if (port_text.empty() || ec != std::errc{} || end != port_text.data() + port_text.size() ||
      value < lowest || value > 65535u) {
    throw ConfigError(field, "port '" + port_text + "' of '" + text + "' must be an integer in [" +
                                 std::to_string(lowest) + ", 65535]");
  }
  return Endpoint{host, static_cast<std::uint16_t>(value)};
}

std::string to_string(const Endpoint& endpoint) {
  const bool v6 = endpoint.host.find(':') != std::string::npos;
  return (v6 ? "[" + endpoint.host + "]" : endpoint.host) + ":" + std::to_string(endpoint.port);
}

}  // namespace fovea::runtime
