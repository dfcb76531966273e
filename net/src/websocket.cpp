#include "fovea/net/websocket.hpp"

#include "fovea/net/listen.hpp"

namespace fovea::net {

Listener::Listener(const std::string& what, const std::string& address, int port) {
  listen(acceptor_, address, static_cast<std::uint16_t>(port), what);
  port_ = acceptor_.local_endpoint().port();
}

Listener::~Listener() { stop(); }

void Listener::start(std::function<void(tcp::socket)> on_accept) {
  on_accept_ = std::move(on_accept);
  accept();
  thread_ = std::thread([this] { io_.run(); });
}

void Listener::stop(std::function<void()> before_stop) {
  if (!thread_.joinable()) return;
  asio::post(io_, [this, before_stop = std::move(before_stop)] {
    beast::error_code ec;
    acceptor_.close(ec);
    if (before_stop) before_stop();
    io_.stop();
  });
  thread_.join();
}

void Listener::accept() {
  acceptor_.async_accept(io_, [this](beast::error_code ec, tcp::socket socket) {
    if (ec) return;  // acceptor closed
    on_accept_(std::move(socket));
    accept();
  });
}

void WebSocketSession::start(http::request<http::empty_body> request, const Options& options) {
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  if (!options.subprotocol.empty() || !options.server.empty()) {
    ws_.set_option(websocket::stream_base::decorator(
        [subprotocol = options.subprotocol, server = options.server](websocket::response_type& res) {
          if (!subprotocol.empty()) res.set(http::field::sec_websocket_protocol, subprotocol);
          if (!server.empty()) res.set(http::field::server, server);
        }));
  }
  ws_.read_message_max(options.max_message_bytes);
  ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
    if (ec) return;
    self->open_ = true;
    self->on_open();
    self->read();
  });
}

void WebSocketSession::close() {
  beast::error_code ec;
  beast::get_lowest_layer(ws_).socket().close(ec);
}

void WebSocketSession::read() {
  ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
    if (ec) {
      if (ec == websocket::error::message_too_big) self->on_too_big();
      return self->close();
    }
    const auto data = self->buffer_.cdata();
    self->on_message(self->ws_.got_text(),
                     std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data.data()),
                                                   data.size()));
    self->buffer_.consume(self->buffer_.size());
    self->read();
  });
}

void WebSocketSession::write_next() {
  if (writing_) return;
  auto next = next_message();
  if (!next) return;
  writing_ = true;
  ws_.text(next->text);
  ws_.async_write(std::move(next->buffers),
                  [self = shared_from_this()](beast::error_code ec, std::size_t) {
                    self->writing_ = false;
                    if (ec) return self->close();
                    self->on_written();
                    self->write_next();
                  });
}

}  // namespace fovea::net
