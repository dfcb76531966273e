// The Foxglove WebSocket server on Boost.Beast (server.hpp). Everything network-side runs on
// one private I/O thread, so sessions, their queues and the channel registry need no locks;
// the host's threads touch only the mutex-guarded counters, channel ids, subscriber counts
// and the publication queue, and post work to the I/O thread.

#include "fovea/foxglove/server.hpp"

#include <array>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>

#include "fovea/core/errors.hpp"
#include "fovea/net/listen.hpp"
#include "fovea/net/websocket.hpp"

namespace fovea::foxglove {
namespace {

using namespace net;  // asio, beast, http, websocket, tcp

}  // namespace

void ServerConfig::validate() const {
  net::require_ip_address("foxglove.address", address);
  require_in_range("foxglove.port", port, 0, 65535);
  require_in_range("foxglove.max_clients", max_clients, 1, 256);
  queue.validate();
  require_in_range("foxglove.max_client_message_bytes",
                   static_cast<double>(max_client_message_bytes), 64, 16 << 20);
  require_in_range("foxglove.pending_messages", static_cast<double>(pending_messages), 1, 1e6);
  require_in_range("foxglove.publication_queue", static_cast<double>(publication_queue), 1, 4096);
}

ServerConfig parse_listen(const std::string& host_port) {
  return net::config_listening_on<ServerConfig>(host_port, "foxglove.listen", "127.0.0.1:8765");
}

struct Server::Impl {
  class Session;
  class HttpSession;

  ServerConfig config;

  mutable std::mutex mutex;  // guards the fields down to `stats`
  ros::ChannelId next_channel = 1;
  std::set<ros::ChannelId> channel_ids;
  std::map<ros::ChannelId, int> subscribers;
  std::size_t pending = 0;
  std::deque<ClientPublication> publications;
  ServerStats stats;

  // I/O thread only.
  std::map<ros::ChannelId, ros::Channel> channels;
  net::SessionList<Session> sessions;
  std::uint64_t next_client = 1;

  // Declared last: destroyed first, with the sessions its handlers own (they use the above).
  std::optional<net::Listener> listener;

  template <typename F>
  void with_stats(F&& f) {
    std::lock_guard lock(mutex);
    f(stats);
  }
  // Origins are not checked: Foxglove's web app connects from its own origin.
  bool host_allowed(std::string_view host) const {
    return net::host_allowed(config.address, listener->port(), host);
  }
  void deliver(ros::ChannelId channel, std::uint64_t log_time_ns,
               const std::shared_ptr<const std::vector<std::uint8_t>>& payload);
};

// ---- one WebSocket client --------------------------------------------------------------------

class Server::Impl::Session : public net::WebSocketSession {
 public:
  Session(Impl& server, tcp::socket socket, std::uint64_t id)
      : net::WebSocketSession(std::move(socket)),
        server_(server),
        queue_(server.config.queue),
        id_(id) {}

  std::uint64_t id() const noexcept { return id_; }

  ~Session() override {
    if (!is_open()) return;
    std::lock_guard lock(server_.mutex);
    --server_.stats.clients;
    for (const auto& [sub, channel] : subscriptions_) --server_.subscribers[channel];
  }

  void send_text(std::string text) {
    if (!is_open()) return;
    queue_.push_text(std::move(text));
    write_next();
  }

  /// messageData for every subscription of this client to `channel`.
  void send_data(ros::ChannelId channel, std::uint64_t log_time_ns,
                 const std::shared_ptr<const std::vector<std::uint8_t>>& payload) {
    if (!is_open()) return;
    const auto it = by_channel_.find(channel);
    if (it == by_channel_.end()) return;
    const SendQueue::PushResult r =
        queue_.push_data(DataMessage{message_data_header(it->second, log_time_ns), payload});
    if (r.dropped > 0) {
      server_.with_stats([&](ServerStats& s) {
        s.dropped_slow_client += r.dropped;
        if (r.warn) ++s.slow_warnings;
      });
    }
    if (r.warn) {
      queue_.push_text(status_json(
          StatusLevel::warning,
          "dropping messages: this client reads slower than fovea publishes (" +
              std::to_string(queue_.dropped_data()) +
              " dropped so far; the newest are kept, at most " +
              std::to_string(server_.config.queue.max_messages) + " messages queued)"));
    }
    write_next();
  }

  void advertise(const std::vector<AdvertisedChannel>& channels) {
    send_text(advertise_json(channels));
  }
  void unadvertise(ros::ChannelId channel) {
    for (auto it = subscriptions_.begin(); it != subscriptions_.end();) {
      if (it->second == channel) {
        {
          std::lock_guard lock(server_.mutex);
          --server_.subscribers[channel];
        }
        it = subscriptions_.erase(it);
      } else {
        ++it;
      }
    }
    by_channel_.erase(channel);
    const ros::ChannelId ids[] = {channel};
    send_text(unadvertise_json(ids));
  }

 private:
  void on_open() override {
    server_.with_stats([](ServerStats& s) { ++s.clients; });
    ServerInfo info;
    info.name = server_.config.name;
    if (!server_.config.client_topics.empty()) {
      info.capabilities.push_back("clientPublish");
      info.supported_encodings.push_back("json");
    }
    info.session_id = std::to_string(id_);
    send_text(server_info_json(info));
    std::vector<AdvertisedChannel> all;
    for (const auto& [id, channel] : server_.channels) all.push_back({id, channel});
    if (!all.empty()) advertise(all);
  }

  void refuse(const std::string& why) {
    server_.with_stats([](ServerStats& s) { ++s.client_errors; });
    send_text(status_json(StatusLevel::error, why));
  }

  void on_too_big() override {
    server_.with_stats([](ServerStats& s) { ++s.client_errors; });
  }

  void on_message(bool text, std::span<const std::uint8_t> bytes) override {
    if (text) {
      on_text(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    } else {
      on_binary(bytes);
    }
  }

  void on_text(std::string_view text) {
    std::string error;
    const auto message = parse_client_text(text, &error);
    if (!message) return refuse(error);
    if (const auto* s = std::get_if<Subscribe>(&*message)) {
      for (const Subscription& sub : s->subscriptions) {
        if (!server_.channels.contains(sub.channel_id)) {
          refuse("subscribe: channel " + std::to_string(sub.channel_id) + " is not advertised");
        } else if (subscriptions_.contains(sub.id)) {
          refuse("subscribe: subscription id " + std::to_string(sub.id) + " is already in use");
        } else if (by_channel_.contains(sub.channel_id)) {
          refuse("subscribe: channel " + std::to_string(sub.channel_id) +
                 " is already subscribed (subscription " +
                 std::to_string(by_channel_[sub.channel_id]) + ")");
        } else {
          subscriptions_[sub.id] = sub.channel_id;
          by_channel_[sub.channel_id] = sub.id;
          std::lock_guard lock(server_.mutex);
          ++server_.subscribers[sub.channel_id];
        }
      }
    } else if (const auto* u = std::get_if<Unsubscribe>(&*message)) {
      for (const std::uint32_t id : u->subscription_ids) {
        const auto it = subscriptions_.find(id);
        if (it == subscriptions_.end()) {
          refuse("unsubscribe: no subscription " + std::to_string(id));
          continue;
        }
        by_channel_.erase(it->second);
        {
          std::lock_guard lock(server_.mutex);
          --server_.subscribers[it->second];
        }
        subscriptions_.erase(it);
      }
    } else if (const auto* a = std::get_if<ClientAdvertise>(&*message)) {
      const auto& topics = server_.config.client_topics;
      if (topics.empty()) return refuse("advertise: this server has no clientPublish capability");
      for (std::size_t i = 0; i < a->channels.size(); ++i) {
        const ClientChannel& c = a->channels[i];
        const std::string where = "advertise: channels[" + std::to_string(i) + "]";
        if (std::find(topics.begin(), topics.end(), c.topic) == topics.end()) {
          std::string allowed;
          for (const auto& t : topics) allowed += (allowed.empty() ? "" : ", ") + t;
          refuse(where + ".topic '" + c.topic + "' is not one clients may publish on (" +
                 allowed + ")");
        } else if (c.encoding != "json") {
          refuse(where + ".encoding '" + c.encoding + "' is not supported (json)");
        } else {
          client_channels_[c.id] = c;
        }
      }
    } else if (const auto* ua = std::get_if<ClientUnadvertise>(&*message)) {
      for (const std::uint32_t id : ua->channel_ids) {
        if (client_channels_.erase(id) == 0) {
          refuse("unadvertise: channel " + std::to_string(id) + " was not advertised by this client");
        }
      }
    }
  }

  void on_binary(std::span<const std::uint8_t> bytes) {
    std::string error;
    const auto data = parse_client_binary(bytes, &error);
    if (!data) return refuse(error);
    const auto it = client_channels_.find(data->channel_id);
    if (it == client_channels_.end()) {
      return refuse("message data: channel " + std::to_string(data->channel_id) +
                    " was not advertised by this client");
    }
    {
      std::lock_guard lock(server_.mutex);
      if (server_.publications.size() < server_.config.publication_queue) {
        server_.publications.push_back(ClientPublication{
            id_, it->second.topic, it->second.encoding,
            std::vector<std::uint8_t>(data->payload.begin(), data->payload.end())});
        ++server_.stats.publications;
        return;
      }
    }
    refuse("message data on " + it->second.topic + ": too many publications waiting (" +
           std::to_string(server_.config.publication_queue) + "), refused");
  }

  std::optional<Message> next_message() override {
    auto next = queue_.pop();
    if (!next) return std::nullopt;
    current_ = std::move(*next);
    if (const auto* text = std::get_if<std::string>(&current_)) {
      return Message{true, {asio::buffer(*text)}};
    }
    const auto& data = std::get<DataMessage>(current_);
    return Message{false, {asio::buffer(data.header), asio::buffer(*data.payload)}};
  }

  void on_written() override {
    if (std::holds_alternative<DataMessage>(current_)) {
      server_.with_stats([](ServerStats& s) { ++s.sent; });
    }
    current_ = std::string();
  }

  Impl& server_;
  SendQueue queue_;
  std::uint64_t id_;
  Outgoing current_;
  std::map<std::uint32_t, ros::ChannelId> subscriptions_;  ///< subscription id -> channel
  std::map<ros::ChannelId, std::uint32_t> by_channel_;     ///< channel -> subscription id
  std::map<std::uint32_t, ClientChannel> client_channels_;
};

// ---- the HTTP upgrade ------------------------------------------------------------------------

class Server::Impl::HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Impl& server, tcp::socket socket) : server_(server), stream_(std::move(socket)) {}

  void start() {
    net::async_read_request(stream_, buffer_, parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       if (ec) return;  // timeout, closed, oversized: nothing to answer
                       self->on_request();
                     });
  }

 private:
  void on_request() {
    const auto& req = parser_->get();
    const std::string_view host(req[http::field::host].data(), req[http::field::host].size());
    if (!server_.host_allowed(host)) return refuse(http::status::forbidden, "unexpected Host header\n");
    if (!websocket::is_upgrade(req)) {
      return refuse(http::status::bad_request,
                    "a Foxglove WebSocket server: connect with subprotocol foxglove.websocket.v1 "
                    "or foxglove.sdk.v1\n");
    }
    const auto offered = req[http::field::sec_websocket_protocol];
    const auto subprotocol =
        choose_subprotocol(std::string_view(offered.data(), offered.size()));
    if (!subprotocol) {
      return refuse(http::status::bad_request,
                    "no supported subprotocol offered (foxglove.websocket.v1, foxglove.sdk.v1)\n");
    }
    int clients = 0;
    {
      std::lock_guard lock(server_.mutex);
      clients = server_.stats.clients;
    }
    if (clients >= server_.config.max_clients) {
      return refuse(http::status::service_unavailable, "too many clients\n");
    }
    auto session =
        std::make_shared<Session>(server_, stream_.release_socket(), server_.next_client++);
    server_.sessions.add(session);
    session->start(parser_->release(), {server_.config.max_client_message_bytes,
                                        std::string(*subprotocol), "fovea-foxglove"});
  }

  void refuse(http::status status, std::string body) {
    server_.with_stats([](ServerStats& s) { ++s.refused_handshakes; });
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::server, "fovea-foxglove");
    res->set(http::field::content_type, "text/plain");
    res->keep_alive(false);
    res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code, std::size_t) {
      beast::error_code ec;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    });
  }

  Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<net::RequestParser> parser_;
};

// ---- Impl ------------------------------------------------------------------------------------

void Server::Impl::deliver(ros::ChannelId channel, std::uint64_t log_time_ns,
                           const std::shared_ptr<const std::vector<std::uint8_t>>& payload) {
  {
    std::lock_guard lock(mutex);
    --pending;
  }
  for (const auto& s : sessions.live()) s->send_data(channel, log_time_ns, payload);
}

// ---- Server ----------------------------------------------------------------------------------

Server::Server(const ServerConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->config = config;
  impl_->listener.emplace("foxglove", config.address, config.port)
      .serve<Impl::HttpSession>(*impl_);
}

Server::~Server() {
  impl_->listener->stop([impl = impl_.get()] { impl->sessions.close_all(); });
}

int Server::port() const noexcept { return impl_->listener->port(); }

ros::ChannelId Server::advertise(const ros::Channel& channel) {
  ros::ChannelId id = 0;
  {
    std::lock_guard lock(impl_->mutex);
    id = impl_->next_channel++;
    impl_->channel_ids.insert(id);
  }
  asio::post(impl_->listener->io(), [impl = impl_.get(), id, channel] {
    impl->channels[id] = channel;
    const std::vector<AdvertisedChannel> one{{id, channel}};
    for (const auto& s : impl->sessions.live()) s->advertise(one);
  });
  return id;
}

void Server::unadvertise(ros::ChannelId channel) {
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->channel_ids.erase(channel) == 0) return;
  }
  asio::post(impl_->listener->io(), [impl = impl_.get(), channel] {
    impl->channels.erase(channel);
    for (const auto& s : impl->sessions.live()) s->unadvertise(channel);
  });
}

void Server::publish(ros::ChannelId channel, std::uint64_t log_time_ns, std::uint64_t,
                     std::span<const std::uint8_t> data) {
  {
    std::lock_guard lock(impl_->mutex);
    ++impl_->stats.published;
    if (!impl_->channel_ids.contains(channel)) return;
    if (impl_->subscribers[channel] <= 0) return;  // nobody listens: nothing to copy
    if (impl_->pending >= impl_->config.pending_messages) {
      ++impl_->stats.dropped_pending;
      return;
    }
    ++impl_->pending;
  }
  auto payload = std::make_shared<const std::vector<std::uint8_t>>(data.begin(), data.end());
  asio::post(impl_->listener->io(), [impl = impl_.get(), channel, log_time_ns, payload = std::move(payload)] {
    impl->deliver(channel, log_time_ns, payload);
  });
}

bool Server::has_subscribers(ros::ChannelId channel) const {
  std::lock_guard lock(impl_->mutex);
  const auto it = impl_->subscribers.find(channel);
  return it != impl_->subscribers.end() && it->second > 0;
}

std::optional<ClientPublication> Server::poll_publication() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->publications.empty()) return std::nullopt;
  ClientPublication p = std::move(impl_->publications.front());
  impl_->publications.pop_front();
  return p;
}

void Server::status(std::uint64_t client, StatusLevel level, const std::string& message) {
  asio::post(impl_->listener->io(), [impl = impl_.get(), client, text = status_json(level, message)] {
    for (const auto& s : impl->sessions.live()) {
      if (client == 0 || s->id() == client) s->send_text(text);
    }
  });
}

ServerStats Server::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace fovea::foxglove
