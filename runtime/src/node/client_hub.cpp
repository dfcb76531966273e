#include "node/client_hub.hpp"

#include <vector>

namespace fovea::runtime::detail {

namespace {

/// Saliency maps share the clients' queues with frames; the tag tells them apart when counting
/// frames dropped or discarded.
constexpr std::uint64_t kSaliencyTag = std::uint64_t{1} << 63;

}  // namespace

ClientHub::ClientHub(NodeShared& shared)
    : shared_(shared),
      acceptor_(make_acceptor(io_.io(), shared.config.listen.host, shared.config.listen.port,
                              "node")) {}

std::uint16_t ClientHub::port() const noexcept {
  boost::system::error_code ec;
  return acceptor_.local_endpoint(ec).port();
}

void ClientHub::start(int priority) {
  asio::post(io_.io(), [this] { accept(); });
  io_.start([this, priority] { shared_.become_realtime(priority); });
}

std::future<void> ClientHub::shut_down() {
  return io_.run([this] {
    boost::system::error_code ec;
    acceptor_.close(ec);
    std::vector<std::shared_ptr<Connection>> conns;
    for (auto& [key, session] : clients_) conns.push_back(session.conn);
    for (auto& c : conns) c->close("node stopping");
  });
}

void ClientHub::stop() { io_.stop(); }

void ClientHub::post_frame(std::shared_ptr<const FrameItem> item) {
  asio::post(io_.io(), [this, item = std::move(item)] { deliver_frame(*item); });
}

void ClientHub::post_roi(std::shared_ptr<const protocol::RegionOfInterest> roi) {
  asio::post(io_.io(), [this, roi = std::move(roi)] {
    broadcast(protocol::kStreamRoi, encode_shared(protocol::Message{*roi}), false, 0);
  });
}

void ClientHub::post_attention(std::shared_ptr<const Bytes> saliency,
                               std::shared_ptr<const Bytes> input, std::uint64_t frame) {
  asio::post(io_.io(), [this, saliency = std::move(saliency), input = std::move(input), frame] {
    if (input) broadcast(0, input, false, 0);
    if (!saliency->empty()) broadcast(protocol::kStreamSaliency, saliency, true, kSaliencyTag | frame);
  });
}

void ClientHub::accept() {
  acceptor_.async_accept([this](boost::system::error_code ec, asio::ip::tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted && !shared_.stopping) accept();
      return;
    }
    auto conn = std::make_shared<Connection>(std::move(socket));
    ClientSession& session = clients_[conn.get()];
    session.conn = conn;
    protocol::NodeHello hello;
    hello.node_name = shared_.config.name;
    shared_.locked([&] {
      ++shared_.counters.clients_total;
      ++shared_.counters.clients_connected;
      hello.sensor_connected = shared_.status.connected;
      hello.scanner = shared_.sensor_scanner.value_or(ScannerConfig{});
    });
    conn->send(encode_shared(protocol::Message{hello}));
    Connection* key = conn.get();
    Connection::Handlers handlers;
    handlers.on_message = [this, key](protocol::Message&& m) {
      on_client_message(key, std::move(m));
    };
    handlers.on_decode_error = [this, peer = conn->peer()](const protocol::DecodeError& e, bool) {
      shared_.locked([&] {
        ++shared_.counters.rejected_messages;
        shared_.counters.last_rejected = "client " + peer + ": " + e.reason;
      });
    };
    handlers.on_close = [this, key](const std::string&) { on_client_closed(key); };
    conn->start(std::move(handlers));
    accept();
  });
}

void ClientHub::on_client_closed(Connection* key) {
  auto it = clients_.find(key);
  if (it == clients_.end()) return;
  std::uint64_t discarded = 0;
  for (const std::uint64_t tag : it->second.conn->droppable_tags()) {
    if ((tag & kSaliencyTag) == 0) ++discarded;
  }
  const bool subscribed = it->second.subscribed;
  shared_.locked([&] {
    --shared_.counters.clients_connected;
    if (subscribed) --shared_.counters.clients_subscribed;
    shared_.counters.frames_discarded += discarded;
  });
  clients_.erase(it);
}

void ClientHub::on_client_message(Connection* key, protocol::Message&& message) {
  auto it = clients_.find(key);
  if (it == clients_.end()) return;
  ClientSession& session = it->second;
  if (auto* sub = std::get_if<protocol::Subscribe>(&message)) {
    const bool first = !session.subscribed;
    session.subscribed = true;
    session.streams = sub->streams;
    session.name = sub->client_name;
    protocol::InputInForce m;
    shared_.locked([&] {
      m.state = shared_.in_force;
      if (first) ++shared_.counters.clients_subscribed;
    });
    session.conn->send(encode_shared(protocol::Message{m}));
    return;
  }
  if (auto* input = std::get_if<protocol::UserInput>(&message)) {
    protocol::UserInputReply reply;
    reply.request_id = input->request_id;
    {
      std::lock_guard lock(shared_.mutex);
      const ScanGeometry g(shared_.sensor_scanner.value_or(ScannerConfig{}));
      if (!shared_.sensor_scanner && input->kind == protocol::UserInputKind::roi_band) {
        reply.reason = "no sensor connected yet: the field of view is unknown";
      } else {
        const SteeringDecision d =
            decide_steering(shared_.accepted_settings, shared_.startup, *input, g);
        reply.accepted = d.accepted;
        reply.reason = d.reason;
        if (d.accepted) {
          shared_.accepted_settings = d.settings;
          shared_.pending.emplace(d.settings, input->request_id);
        }
      }
      ++(reply.accepted ? shared_.counters.inputs_accepted : shared_.counters.inputs_refused);
    }
    session.conn->send(encode_shared(protocol::Message{reply}));
    return;
  }
  shared_.locked([&] { ++shared_.counters.rejected_messages; });  // not a client's message
}

void ClientHub::broadcast(std::uint8_t stream, const std::shared_ptr<const Bytes>& bytes,
                          bool droppable, std::uint64_t tag) {
  if (!bytes) return;
  for (auto& [key, session] : clients_) {
    if (!session.subscribed || (stream != 0 && (session.streams & stream) == 0)) continue;
    Outgoing out;
    out.head = bytes;
    out.droppable = droppable;
    out.tag = tag;
    if (droppable) make_room(session);
    session.conn->send(std::move(out));
  }
}

void ClientHub::make_room(ClientSession& session) {
  while (session.conn->queued_droppable() >= shared_.config.client_queue_frames) {
    const Outgoing dropped = session.conn->drop_oldest_droppable();
    if (!dropped.head && !dropped.tail) break;
    if ((dropped.tag & kSaliencyTag) == 0) {
      ++session.dropped;
      shared_.locked([&] { ++shared_.counters.frames_dropped; });
    }
  }
}

void ClientHub::deliver_frame(const FrameItem& item) {
  std::shared_ptr<protocol::SharedRangeFrame> shared;
  for (auto& [key, session] : clients_) {
    if (!session.subscribed || (session.streams & protocol::kStreamFrames) == 0) continue;
    if (!shared) {
      shared = std::make_shared<protocol::SharedRangeFrame>();
      protocol::RangeFrame m;
      m.frame = item.frame;
      m.input = item.input;
      if (!protocol::encode_range_frame_tail(m, *shared)) return;  // breaks a limit: not sent
    }
    make_room(session);
    Outgoing out;
    out.tail = shared;
    out.prefix = protocol::range_frame_prefix(*shared, session.dropped, steady_ns(item.ready));
    out.droppable = true;
    out.tag = item.frame.number;
    out.ready = item.ready;
    out.on_written = [this](const Outgoing& o) {
      shared_.network_ms.record(ms_between(o.ready, Clock::now()));
      shared_.locked([&] { ++shared_.counters.frames_delivered; });
    };
    shared_.locked([&] { ++shared_.counters.frames_offered; });
    session.conn->send(std::move(out));
  }
}

}  // namespace fovea::runtime::detail
