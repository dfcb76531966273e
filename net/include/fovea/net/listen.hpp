#pragma once
// Listening sockets: "HOST:PORT" parsed, an acceptor bound with errors that name the endpoint,
// and the Host-header check of a server bound to loopback.

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio/ip/tcp.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace fovea::net {

/// An address and port to listen on.
struct HostPort {
  std::string address;
  int port = 0;
};

/// Splits "HOST:PORT" ("[v6]:PORT" too; "localhost" reads as 127.0.0.1). Throws ConfigError
/// for `field` naming the text, with `example` (e.g. "127.0.0.1:8080") as a well-formed one.
HostPort parse_host_port(const std::string& text, const std::string& field,
                         const std::string& example);

/// A server's config (a struct with `address`, `port` and validate()) listening on "HOST:PORT",
/// validated: parse_host_port's errors, then the config's own.
template <class Config>
Config config_listening_on(const std::string& text, const std::string& field,
                           const std::string& example) {
  const HostPort where = parse_host_port(text, field, example);
  Config config;
  config.address = where.address;
  config.port = where.port;
  config.validate();
  return config;
}

/// Throws ConfigError for `field` unless `address` is an IPv4 or IPv6 address.
void require_ip_address(const std::string& field, const std::string& address);

/// Opens `acceptor` on address:port (reuse_address) and listens; throws std::runtime_error
/// "<what>: ..." naming the address and why.
void listen(boost::asio::ip::tcp::acceptor& acceptor, const std::string& address,
            std::uint16_t port, const std::string& what);

/// Whether a request's Host header may reach a server bound to address:port: on a loopback
/// address only loopback names (a DNS-rebinding page names its own host); any host otherwise.
bool host_allowed(const std::string& address, int port, std::string_view host);

}  // namespace fovea::net
