// The viewer's HTTP + WebSocket server on Boost.Beast (server.hpp). Everything network-side
// runs on one private I/O thread; the loop's thread only touches the mutex-guarded slot, the
// control queue and the counters.

#include "fovea/viewer/server.hpp"

#include <array>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/net/listen.hpp"
#include "fovea/net/websocket.hpp"
#include "web_assets.hpp"

namespace fovea::viewer {
namespace {

using namespace net;  // asio, beast, http, websocket, tcp
using nlohmann::json;

constexpr std::size_t kMaxQueuedTexts = 256;  // acknowledgements waiting for one slow page

}  // namespace

void ViewerConfig::validate() const {
  net::require_ip_address("viewer.address", address);
  require_in_range("viewer.port", port, 0, 65535);
  require_in_range("viewer.max_control_bytes", static_cast<double>(max_control_bytes), 64, 65536);
  require_in_range("viewer.max_clients", max_clients, 1, 64);
  require_in_range("viewer.control_queue", static_cast<double>(control_queue), 1, 4096);
}

ViewerConfig parse_listen(const std::string& host_port) {
  return net::config_listening_on<ViewerConfig>(host_port, "viewer.listen", "127.0.0.1:8080");
}

std::optional<Control> parse_control(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<Control> {
    if (error) *error = why;
    return std::nullopt;
  };
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  Control c;
  if (!j.contains("id") || !j["id"].is_number_unsigned()) {
    return fail("'id' must be a non-negative integer");
  }
  c.id = j["id"].get<std::uint64_t>();
  if (!j.contains("type") || !j["type"].is_string()) return fail("'type' must be a string");
  const std::string type = j["type"].get<std::string>();
  if (type == "pause") {
    c.kind = Control::Kind::pause;
  } else if (type == "resume") {
    c.kind = Control::Kind::resume;
  } else if (type == "step") {
    c.kind = Control::Kind::step;
  } else if (type == "set") {
    c.kind = Control::Kind::set;
  } else {
    return fail("unknown type '" + type + "' (set, pause, resume, step)");
  }
  for (const auto& [key, value] : j.items()) {
    if (key == "id" || key == "type") continue;
    if (c.kind != Control::Kind::set) return fail("'" + key + "' is not allowed with " + type);
    if (key == "attention" || key == "planner") {
      if (!value.is_string()) return fail("'" + key + "' must be a string");
      (key == "attention" ? c.attention : c.planner) = value.get<std::string>();
    } else if (key == "heuristics") {
      if (!value.is_boolean()) return fail("'heuristics' must be true or false");
      c.heuristics = value.get<bool>();
    } else if (key == "threshold" || key == "sigma_deg" || key == "margin_deg") {
      if (!value.is_number()) return fail("'" + key + "' must be a number");
      const double v = value.get<double>();
      if (key == "threshold") c.threshold = v;
      if (key == "sigma_deg") c.sigma_deg = v;
      if (key == "margin_deg") c.margin_deg = v;
    } else {
      return fail("unknown field '" + key + "'");
    }
  }
  return c;
}

struct ViewerServer::Impl {
  class WsSession;
  class HttpSession;

  ViewerConfig config;

  mutable std::mutex mutex;  // guards slot, wake_posted, controls, stats
  std::shared_ptr<Snapshot> slot;
  bool wake_posted = false;
  std::deque<Control> controls;
  ViewerStats stats;

  // I/O thread only.
  net::SessionList<WsSession> sessions;
  std::shared_ptr<const std::vector<std::uint8_t>> latest;

  // Declared last: destroyed first, with the sessions its handlers own (they use the above).
  std::optional<net::Listener> listener;

  void count(std::uint64_t ViewerStats::*field) {
    std::lock_guard lock(mutex);
    ++(stats.*field);
  }

  void take_snapshot();
  void broadcast_text(const std::string& text);
  void on_control_text(const std::shared_ptr<WsSession>& from, const std::string& text);
  bool host_allowed(std::string_view host) const {
    return net::host_allowed(config.address, listener->port(), host);
  }
};

// ---- WebSocket page -------------------------------------------------------------------------

class ViewerServer::Impl::WsSession : public net::WebSocketSession {
 public:
  WsSession(Impl& server, tcp::socket socket)
      : net::WebSocketSession(std::move(socket)), server_(server) {}

  ~WsSession() override {
    if (is_open()) {
      std::lock_guard lock(server_.mutex);
      --server_.stats.clients;
    }
  }

  void send_snapshot(std::shared_ptr<const std::vector<std::uint8_t>> message) {
    if (!is_open()) return;
    if (pending_snapshot_) server_.count(&ViewerStats::dropped_slow_page);
    pending_snapshot_ = std::move(message);
    write_next();
  }

  void send_text(const std::string& text) {
    if (!is_open() || texts_.size() >= kMaxQueuedTexts) return;
    texts_.push_back(text);
    write_next();
  }

 private:
  void on_open() override {
    {
      std::lock_guard lock(server_.mutex);
      ++server_.stats.clients;
    }
    if (server_.latest) send_snapshot(server_.latest);
  }

  void on_too_big() override { server_.count(&ViewerStats::refused); }

  void on_message(bool text, std::span<const std::uint8_t> bytes) override {
    if (!text) {
      server_.count(&ViewerStats::refused);
      send_text(
          json{{"ack", nullptr}, {"ok", false}, {"message", "binary messages are not controls"}}
              .dump());
      return;
    }
    server_.on_control_text(std::static_pointer_cast<WsSession>(shared_from_this()),
                            std::string(bytes.begin(), bytes.end()));
  }

  // Acknowledgements first, then the newest snapshot (latest wins: one waits at most).
  std::optional<Message> next_message() override {
    if (!texts_.empty()) {
      current_text_ = std::move(texts_.front());
      texts_.pop_front();
      return Message{true, {asio::buffer(current_text_)}};
    }
    if (!pending_snapshot_) return std::nullopt;
    current_snapshot_ = std::move(pending_snapshot_);
    pending_snapshot_.reset();
    return Message{false, {asio::buffer(*current_snapshot_)}};
  }

  void on_written() override {
    if (current_snapshot_) server_.count(&ViewerStats::sent);
    current_snapshot_.reset();
  }

  Impl& server_;
  std::deque<std::string> texts_;
  std::string current_text_;
  std::shared_ptr<const std::vector<std::uint8_t>> pending_snapshot_;
  std::shared_ptr<const std::vector<std::uint8_t>> current_snapshot_;
};

// ---- HTTP: the page's files and the upgrade to /ws -------------------------------------------

class ViewerServer::Impl::HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Impl& server, tcp::socket socket) : server_(server), stream_(std::move(socket)) {}

  void start() { read(); }

 private:
  void read() {
    net::async_read_request(
        stream_, buffer_, parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout) return close();
    if (ec) {
      // Over-long headers or a body: answer once and close.
      const bool body = ec == http::error::body_limit || ec == http::error::unexpected_body;
      return reply(
          body ? http::status::payload_too_large : http::status::request_header_fields_too_large,
          "text/plain", body ? "request bodies are not accepted\n" : "request header too large\n",
          false, false);
    }
    server_.count(&ViewerStats::http_requests);
    const auto& req = parser_->get();
    const std::string_view target(req.target().data(), req.target().size());
    const std::string_view host(req[http::field::host].data(), req[http::field::host].size());
    if (!server_.host_allowed(host)) {
      return reply(http::status::forbidden, "text/plain", "unexpected Host header\n",
                   req.keep_alive(), false);
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return reply(http::status::method_not_allowed, "text/plain", "only GET\n", req.keep_alive(),
                   false);
    }
    if (target == "/ws") {
      if (!websocket::is_upgrade(req)) {
        return reply(http::status::bad_request, "text/plain", "WebSocket only\n", false, false);
      }
      // A page from another origin must not steer the scanner (cross-site WebSocket).
      const auto origin = req[http::field::origin];
      if (!origin.empty() &&
          std::string_view(origin.data(), origin.size()) != "http://" + std::string(host)) {
        return reply(http::status::forbidden, "text/plain", "cross-origin WebSocket refused\n",
                     false, false);
      }
      int clients = 0;
      {
        std::lock_guard lock(server_.mutex);
        clients = server_.stats.clients;
      }
      if (clients >= server_.config.max_clients) {
        return reply(http::status::service_unavailable, "text/plain", "too many pages open\n",
                     false, false);
      }
      auto session = std::make_shared<WsSession>(server_, stream_.release_socket());
      server_.sessions.add(session);
      session->start(parser_->release(), {server_.config.max_control_bytes, "", ""});
      return;
    }
    const auto asset = detail::find_web_asset(target);
    if (!asset) {
      server_.count(&ViewerStats::not_found);
      return reply(http::status::not_found, "text/plain", "not found\n", req.keep_alive(), false);
    }
    reply(http::status::ok, asset->content_type, asset->content, req.keep_alive(),
          req.method() == http::verb::head);
  }

  void reply(http::status status, std::string_view type, std::string_view body, bool keep_alive,
             bool head) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::server, "fovea-viewer");
    res->set(http::field::content_type, std::string(type));
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->set("Content-Security-Policy",
             "default-src 'self'; connect-src 'self' ws: ; img-src 'self' data: blob:");
    res->keep_alive(keep_alive);
    if (head) {
      res->content_length(body.size());
    } else {
      res->body() = std::string(body);
      res->prepare_payload();
    }
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
                        if (ec) return;
                        if (!res->keep_alive()) return self->close();
                        self->read();
                      });
  }

  // Lingering close: stop sending, then read and discard what the peer still sends (a refused
  // request's rest) for up to a second, so that closing with unread data does not reset the
  // connection before the peer has read our answer.
  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.expires_after(std::chrono::seconds(1));
    drain();
  }
  void drain() {
    stream_.async_read_some(asio::buffer(scratch_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              if (!ec) self->drain();
                            });
  }
  std::array<char, 4096> scratch_{};

  Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<net::RequestParser> parser_;
};

// ---- Impl -----------------------------------------------------------------------------------

void ViewerServer::Impl::take_snapshot() {
  std::shared_ptr<Snapshot> snapshot;
  {
    std::lock_guard lock(mutex);
    snapshot = std::move(slot);
    slot.reset();
    wake_posted = false;
    if (!snapshot) return;
    ++stats.encoded;
  }
  latest = std::make_shared<const std::vector<std::uint8_t>>(encode_snapshot(*snapshot));
  for (const auto& s : sessions.live()) s->send_snapshot(latest);
}

void ViewerServer::Impl::broadcast_text(const std::string& text) {
  for (const auto& s : sessions.live()) s->send_text(text);
}

void ViewerServer::Impl::on_control_text(const std::shared_ptr<WsSession>& from,
                                         const std::string& text) {
  std::string error;
  auto control = parse_control(text, &error);
  if (control) {
    std::lock_guard lock(mutex);
    if (controls.size() >= config.control_queue) {
      error = "too many pending requests";
      control.reset();
    } else {
      controls.push_back(*control);
      ++stats.controls;
      return;
    }
  }
  count(&ViewerStats::refused);
  // The id, when one can be read, so the page can match the refusal to its request.
  const json j = json::parse(text, nullptr, false);
  json id = nullptr;
  if (j.is_object() && j.contains("id") && j["id"].is_number_unsigned()) id = j["id"];
  from->send_text(json{{"ack", id}, {"ok", false}, {"message", error}}.dump(
      -1, ' ', false, json::error_handler_t::replace));
}

// ---- ViewerServer ---------------------------------------------------------------------------

ViewerServer::ViewerServer(const ViewerConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->config = config;
  // One thread runs every handler: the sessions, `sessions` and `latest` need no locking.
  impl_->listener.emplace("viewer", config.address, config.port).serve<Impl::HttpSession>(*impl_);
}

ViewerServer::~ViewerServer() {
  impl_->listener->stop([impl = impl_.get()] { impl->sessions.close_all(); });
}

int ViewerServer::port() const noexcept { return impl_->listener->port(); }

void ViewerServer::publish(Snapshot snapshot) {
  bool post = false;
  {
    std::lock_guard lock(impl_->mutex);
    snapshot.sequence = ++impl_->stats.published;
    if (impl_->slot) ++impl_->stats.dropped_unsent;
    impl_->slot = std::make_shared<Snapshot>(std::move(snapshot));
    post = !impl_->wake_posted;
    impl_->wake_posted = true;
  }
  if (post) asio::post(impl_->listener->io(), [impl = impl_.get()] { impl->take_snapshot(); });
}

std::optional<Control> ViewerServer::poll_control() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->controls.empty()) return std::nullopt;
  Control c = std::move(impl_->controls.front());
  impl_->controls.pop_front();
  return c;
}

void ViewerServer::acknowledge(std::uint64_t id, bool ok, std::uint64_t frame,
                               const std::string& message) {
  std::string text = json{{"ack", id}, {"ok", ok}, {"frame", frame}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
  asio::post(impl_->listener->io(),
             [impl = impl_.get(), text = std::move(text)] { impl->broadcast_text(text); });
}

ViewerStats ViewerServer::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace fovea::viewer
