#include "fovea/runtime/client.hpp"

#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <future>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/io/range_sequence.hpp"
#include "link/connection.hpp"
#include "link/io_thread.hpp"
#include "stats_json.hpp"

namespace fovea::runtime {

using detail::Clock;
using detail::Connection;

void ClientConfig::validate() const {
  if (node.port == 0) throw ConfigError("client.node", "a node port is required");
  if (streams == 0 || (streams & ~protocol::kStreamAll)) {
    throw ConfigError("client.streams", "must be a non-empty combination of bits 0..2");
  }
  if (save_ply && !save_dir) throw ConfigError("client.save_ply", "needs a save folder");
  for (const auto& input : inputs) {
    if (input.kind == protocol::UserInputKind::roi_band &&
        !(input.band.top_rad > input.band.bottom_rad)) {
      throw ConfigError("client.roi", "top must be above bottom");
    }
  }
}

namespace {

/// Binary little-endian PLY of the frame's valid cells: x y z (metres, sensor axes) intensity.
void write_ply(const std::filesystem::path& path, const Frame& frame) {
  const std::vector<Eigen::Vector3f> points = frame_points(frame);
  std::vector<float> intensity;
  intensity.reserve(points.size());
  for (int r = 0; r < frame.height(); ++r) {
    for (int c = 0; c < frame.width(); ++c) {
      if (frame.valid(r, c)) intensity.push_back(frame.intensity(r, c));
    }
  }
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment fovea frame " << frame.number << " ("
      << to_string(frame.kind) << ")\nelement vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n"
         "end_header\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float v[4] = {points[i].x(), points[i].y(), points[i].z(),
                        i < intensity.size() ? intensity[i] : 0.0f};
    out.write(reinterpret_cast<const char*>(v), sizeof v);  // x86/ARM hosts are little-endian
  }
  if (!out) throw FormatError(path.string(), "cannot be written");
}

}  // namespace

struct RobotClient::Impl {
  explicit Impl(const ClientConfig& cfg) : config((cfg.validate(), cfg)) {
    if (config.save_dir && !config.overwrite &&
        std::filesystem::exists(*config.save_dir / "sequence.json")) {
      throw FormatError(config.save_dir->string(),
                        "already holds a range sequence (use --overwrite to replace it)");
    }
  }

  ClientConfig config;
  detail::IoThread io;
  std::shared_ptr<Connection> conn;
  bool started = false;
  bool stopped = false;
  std::uint32_t next_request = 1;

  // io thread only
  std::optional<ScannerConfig> scanner;
  std::unique_ptr<io::RangeSequenceWriter> writer;
  bool poses = false;
  std::optional<std::uint64_t> last_number;
  Clock::time_point first_frame{}, last_frame{};

  mutable std::mutex mutex;
  std::condition_variable cv;
  ClientStats counters;
  DurationRecorder latency_ms;

  void on_message(protocol::Message&& message) {
    std::visit(
        [&](auto& m) {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, protocol::NodeHello>) {
            scanner = m.scanner;
            if (config.on_hello) config.on_hello(m);
          } else if constexpr (std::is_same_v<T, protocol::RangeFrame>) {
            on_frame(m);
          } else if constexpr (std::is_same_v<T, protocol::SaliencyMessage>) {
            std::lock_guard lock(mutex);
            ++counters.saliency_maps;
          } else if constexpr (std::is_same_v<T, protocol::RegionOfInterest>) {
            {
              std::lock_guard lock(mutex);
              ++counters.regions;
              if (m.plan_sent && m.target_frame == m.uniform_frame + 1) {
                ++counters.regions_immediate;
              }
            }
            if (config.on_region) config.on_region(m);
          } else if constexpr (std::is_same_v<T, protocol::UserInputReply>) {
            {
              std::lock_guard lock(mutex);
              counters.replies.push_back(m);
            }
            cv.notify_all();
          } else if constexpr (std::is_same_v<T, protocol::InputInForce>) {
            std::lock_guard lock(mutex);
            counters.input = m.state;
          } else {
            std::lock_guard lock(mutex);
            ++counters.rejected_messages;  // not a node's message
          }
        },
        message);
  }

  void on_frame(const protocol::RangeFrame& m) {
    const auto now = Clock::now();
    const double latency =
        (static_cast<double>(detail::steady_ns(now)) - static_cast<double>(m.ready_ns)) / 1e6;
    latency_ms.record(latency);
    const Frame& f = m.frame;
    {
      std::lock_guard lock(mutex);
      ++counters.frames;
      ++(f.kind == FrameKind::uniform ? counters.uniform_frames : counters.zoomed_frames);
      if (f.kind == FrameKind::zoomed && !f.plan_fallback) ++counters.zoomed_with_plan;
      if (!f.complete) ++counters.incomplete_frames;
      counters.dropped_by_node = m.dropped_for_client;
      if (last_number && f.number > *last_number + 1) {
        counters.frame_number_gaps += f.number - *last_number - 1;
      }
      counters.input = m.input;
      if (counters.frames == 1) first_frame = now;
      last_frame = now;
      const double span = std::chrono::duration<double>(last_frame - first_frame).count();
      counters.frame_rate_hz = span > 0 ? static_cast<double>(counters.frames - 1) / span : 0.0;
    }
    last_number = f.number;
    if (config.on_frame) config.on_frame(m);
    if (config.save_dir) save(f);
    cv.notify_all();
  }

  void save(const Frame& f) {
    try {
      if (!writer) {
        const ScannerConfig sc = scanner.value_or(ScannerConfig{});
        io::SequenceMeta meta;
        meta.name = "fovea-client";
        meta.width = f.width();
        meta.height = f.height();
        meta.frame_rate_hz = sc.frame_rate_hz;
        meta.range_unit_m = 0.001;
        meta.max_range_m = 65.535;
        meta.projection = io::Projection::spherical;
        meta.fov_h_deg = sc.fov_h_deg;
        meta.fov_v_deg = sc.fov_v_deg;
        meta.description = "received by fovea client \"" + config.name +
                           "\": uniform and zoomed frames (zoomed rows in lines/)";
        io::WriterOptions options;
        options.overwrite = config.overwrite;
        writer = std::make_unique<io::RangeSequenceWriter>(*config.save_dir, meta, options);
        poses = f.odometry.has_value();
        if (config.save_ply) std::filesystem::create_directories(*config.save_dir / "ply");
      }
      io::SequenceFrame out;
      out.range_m = f.range_m;
      out.intensity = f.intensity;
      out.truth = f.truth;
      if (poses) out.pose = f.odometry;
      // Rows at the uniform formula need no lines/ file; every other layout is written out.
      const ScanGeometry g(scanner.value_or(ScannerConfig{}));
      bool uniform_rows = f.kind == FrameKind::uniform;
      for (int r = 0; uniform_rows && r < f.height(); ++r) {
        uniform_rows = std::abs(f.row_elevation_rad[static_cast<std::size_t>(r)] -
                                g.uniform_elevation_rad(r, f.height())) < 1e-9;
      }
      if (!uniform_rows) out.row_elevation_rad = f.row_elevation_rad;
      const std::uint32_t index = writer->written();
      writer->write(out);
      if (config.save_ply) {
        char name[32];
        std::snprintf(name, sizeof name, "%06u.ply", index);
        write_ply(*config.save_dir / "ply" / name, f);
      }
      std::lock_guard lock(mutex);
      ++counters.saved_frames;
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex);
      ++counters.save_errors;
      counters.last_error = std::string("saving: ") + e.what();
    }
  }

  void finish_saving() {
    if (writer && writer->written() > 0) {
      try {
        writer->finish();
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        ++counters.save_errors;
        counters.last_error = std::string("saving: ") + e.what();
      }
    }
    writer.reset();
  }
};

RobotClient::RobotClient(const ClientConfig& config) : impl_(std::make_unique<Impl>(config)) {}

RobotClient::~RobotClient() { stop(); }

void RobotClient::start() {
  if (impl_->started) return;
  Impl& d = *impl_;
  asio::ip::tcp::resolver resolver(d.io.io());
  boost::system::error_code ec;
  const auto results = resolver.resolve(d.config.node.host, std::to_string(d.config.node.port), ec);
  if (ec) {
    throw std::runtime_error("cannot resolve node " + to_string(d.config.node) + ": " +
                             ec.message());
  }
  asio::ip::tcp::socket socket(d.io.io());
  asio::connect(socket, results, ec);
  if (ec) {
    throw std::runtime_error("cannot connect to node at " + to_string(d.config.node) + ": " +
                             ec.message());
  }
  d.started = true;
  d.conn = std::make_shared<Connection>(std::move(socket));
  {
    std::lock_guard lock(d.mutex);
    d.counters.connected = true;
  }
  Connection::Handlers handlers;
  handlers.on_message = [&d](protocol::Message&& m) { d.on_message(std::move(m)); };
  handlers.on_decode_error = [&d](const protocol::DecodeError& e, bool) {
    std::lock_guard lock(d.mutex);
    ++d.counters.rejected_messages;
    d.counters.last_error = e.reason;
  };
  handlers.on_close = [&d](const std::string& why) {
    {
      std::lock_guard lock(d.mutex);
      d.counters.connected = false;
      if (d.counters.last_error.empty()) d.counters.last_error = why;
    }
    d.cv.notify_all();
  };
  std::vector<protocol::UserInput> inputs = d.config.inputs;
  for (auto& input : inputs) input.request_id = d.next_request++;
  asio::post(d.io.io(), [&d, handlers = std::move(handlers), inputs]() mutable {
    d.conn->send(detail::encode_shared(
        protocol::Message{protocol::Subscribe{d.config.name, d.config.streams}}));
    for (const auto& input : inputs) d.conn->send(detail::encode_shared(protocol::Message{input}));
    d.conn->start(std::move(handlers), d.config.stall_after_bytes);
  });
  d.io.start();
}

std::uint32_t RobotClient::send_input(protocol::UserInput input) {
  Impl& d = *impl_;
  std::uint32_t id = 0;
  {
    std::lock_guard lock(d.mutex);
    id = d.next_request++;
  }
  input.request_id = id;
  asio::post(d.io.io(), [&d, input] {
    if (d.conn) d.conn->send(detail::encode_shared(protocol::Message{input}));
  });
  return id;
}

void RobotClient::stop() {
  if (!impl_ || impl_->stopped) return;
  Impl& d = *impl_;
  d.stopped = true;
  if (d.started) {
    auto done = std::make_shared<std::promise<void>>();
    auto f = done->get_future();
    asio::post(d.io.io(), [&d, done] {
      if (d.conn) d.conn->close("client stopping");
      done->set_value();
    });
    f.wait_for(std::chrono::seconds(2));
  }
  d.io.stop();
  d.finish_saving();
  d.cv.notify_all();
}

bool RobotClient::wait_frames(std::uint64_t frames, std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  return impl_->cv.wait_for(lock, timeout, [&] {
    return impl_->counters.frames >= frames || !impl_->counters.connected;
  }) && impl_->counters.frames >= frames;
}

ClientStats RobotClient::stats() const {
  ClientStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s = impl_->counters;
  }
  s.latency_ms = impl_->latency_ms.summary();
  return s;
}

std::string format_stats(const ClientStats& s) {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "client: %llu frames (%llu uniform, %llu zoomed, %llu with plan), %.2f Hz; %llu "
      "incomplete; dropped by node %llu, frame-number gaps %llu; saliency %llu, regions "
      "%llu (%llu immediate); rejected messages %llu; saved %llu (errors %llu); input in force #%u (%s%s)",
      static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.uniform_frames),
      static_cast<unsigned long long>(s.zoomed_frames),
      static_cast<unsigned long long>(s.zoomed_with_plan), s.frame_rate_hz,
      static_cast<unsigned long long>(s.incomplete_frames),
      static_cast<unsigned long long>(s.dropped_by_node),
      static_cast<unsigned long long>(s.frame_number_gaps),
      static_cast<unsigned long long>(s.saliency_maps), static_cast<unsigned long long>(s.regions),
      static_cast<unsigned long long>(s.regions_immediate),
      static_cast<unsigned long long>(s.rejected_messages),
      static_cast<unsigned long long>(s.saved_frames),
      static_cast<unsigned long long>(s.save_errors), s.input.input_id, s.input.attention.c_str(),
      s.input.roi_active ? ", band" : "");
  return std::string(buf) + "\n  latency " + format_summary(s.latency_ms);
}

std::string to_json(const ClientStats& s) {
  nlohmann::json j;
  j["frames"] = {{"total", s.frames},
                 {"uniform", s.uniform_frames},
                 {"zoomed", s.zoomed_frames},
                 {"zoomed_with_plan", s.zoomed_with_plan},
                 {"incomplete", s.incomplete_frames}};
  j["frame_rate_hz"] = s.frame_rate_hz;
  j["dropped_by_node"] = s.dropped_by_node;
  j["frame_number_gaps"] = s.frame_number_gaps;
  j["saliency_maps"] = s.saliency_maps;
  j["regions"] = s.regions;
  j["regions_immediate"] = s.regions_immediate;
  j["rejected_messages"] = s.rejected_messages;
  j["saved_frames"] = s.saved_frames;
  j["save_errors"] = s.save_errors;
  j["latency_ms"] = detail::summary_json(s.latency_ms);
  nlohmann::json replies = nlohmann::json::array();
  for (const auto& r : s.replies) {
    replies.push_back(
        {{"request_id", r.request_id}, {"accepted", r.accepted}, {"reason", r.reason}});
  }
  j["replies"] = replies;
  j["input_in_force"] = {{"input_id", s.input.input_id},
                         {"attention", s.input.attention},
                         {"heuristics", s.input.heuristics},
                         {"roi_active", s.input.roi_active},
                         {"roi_top_rad", s.input.roi.top_rad},
                         {"roi_bottom_rad", s.input.roi.bottom_rad},
                         {"roi_frames_left", s.input.roi_frames_left},
                         {"since_frame", s.input.since_frame}};
  j["last_error"] = s.last_error;
  return j.dump(2);
}

}  // namespace fovea::runtime
