#include "fovea/net/listen.hpp"

#include <stdexcept>

#include "fovea/core/errors.hpp"

namespace fovea::net {

HostPort parse_host_port(const std::string& text, const std::string& field,
                         const std::string& example) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw ConfigError(field, "'" + text + "' is not HOST:PORT (e.g. " + example + ")");
  }
  std::string host = text.substr(0, colon);
  const std::string port_text = text.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos) {
    throw ConfigError(field, "port '" + port_text + "' is not a number in [0, 65535]");
  }
  return {host == "localhost" ? "127.0.0.1" : host, std::stoi(port_text)};
}

void require_ip_address(const std::string& field, const std::string& address) {
  boost::system::error_code ec;
  boost::asio::ip::make_address(address, ec);
  if (ec) throw ConfigError(field, "'" + address + "' is not an IPv4 or IPv6 address");
}

void listen(boost::asio::ip::tcp::acceptor& acceptor, const std::string& address,
            std::uint16_t port, const std::string& what) {
  namespace asio = boost::asio;
  boost::system::error_code ec;
  const asio::ip::address ip = asio::ip::make_address(address, ec);
  if (ec) {
    throw std::runtime_error(what + ": '" + address + "' is not an IP address to listen on");
  }
  const asio::ip::tcp::endpoint endpoint(ip, port);
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error(what + ": cannot listen on " + address + ":" + std::to_string(port) +
                             ": " + ec.message());
  }
}

bool host_allowed(const std::string& address, int port, std::string_view host) {
  if (!boost::asio::ip::make_address(address).is_loopback()) return true;
  const std::string port_text = std::to_string(port);
  for (const std::string_view name : {"127.0.0.1", "localhost", "[::1]"}) {
    if (!host.starts_with(name)) continue;
    const std::string_view rest = host.substr(name.size());
    if (rest.empty() || (rest.front() == ':' && rest.substr(1) == port_text)) return true;
  }
  return false;
}

}  // namespace fovea::net
