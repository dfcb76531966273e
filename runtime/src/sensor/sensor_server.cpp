#include "fovea/runtime/sensor_server.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <future>
#include <map>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "link/connection.hpp"
#include "link/io_thread.hpp"
#include "stats_json.hpp"

namespace fovea::runtime {

using detail::Clock;
using detail::Connection;

void SensorServerConfig::validate() const {
  require_in_half_open("sensor_server.speed", speed, 0.0, 1000.0);
  require_in_half_open("sensor_server.hello_timeout_s", hello_timeout_s, 0.0, 60.0);
  require_in_range("sensor_server.plan_horizon_frames", static_cast<double>(plan_horizon_frames),
                   1.0, 1000.0);
  require_in_range("sensor_server.max_send_queue_bytes", static_cast<double>(max_send_queue_bytes),
                   1024.0 * 1024.0, 1024.0 * 1024.0 * 1024.0);
  require_in_range("sensor_server.drop_every_nth_batch", drop_every_nth_batch, 0.0, 1e6);
  require_in_range("sensor_server.corrupt_every_nth_batch", corrupt_every_nth_batch, 0.0, 1e6);
  require_in_range("sensor_server.scanner_nice", scanner_nice, 0.0, 19.0);
  require_in_range("sensor_server.realtime_priority", static_cast<double>(realtime_priority), 0.0,
                   static_cast<double>(kMaxRealtimePriority));
  if (frames && *frames == 0) {
    throw ConfigError("sensor_server.frames", "= 0: must be at least 1 when given");
  }
}

struct SensorServer::Impl {
  Impl(std::unique_ptr<sensor::SampleSource> src, const SensorServerConfig& cfg)
      : config((cfg.validate(), cfg)),
        source(std::move(src)),
        geometry(source->geometry()),
        acceptor(detail::make_acceptor(io.io(), config.listen.host, config.listen.port, "sensor")) {
    if (config.frames) {
      total_frames = *config.frames;
    } else if (source->frames()) {
      total_frames = *source->frames();
    }
  }

  // --- configuration and the scanner (scanner thread only, after construction) ---
  SensorServerConfig config;
  std::unique_ptr<sensor::SampleSource> source;
  ScanGeometry geometry;
  std::optional<std::uint64_t> total_frames;  ///< nullopt: endless
  detail::IoThread io;
  asio::ip::tcp::acceptor acceptor;
  std::thread scanner;
  bool started = false;

  // --- shared state, guarded by mutex ---
  mutable std::mutex mutex;
  std::condition_variable cv;
  bool stopping = false;
  bool finished = false;
  bool clock_started = false;
  Clock::time_point t0{};
  std::int64_t current_slot = -1;  ///< the newest slot that has begun
  std::uint64_t session = 0;       ///< controller session number (0 = none yet)
  bool controller_present = false;
  /// Smallest target of the plans accepted from the current controller: zoomed slots before it
  /// are start-up fallbacks (no plan could exist for them yet), later ones deadline misses.
  std::optional<std::uint64_t> first_plan_target;
  std::string controller_label;
  std::map<std::uint64_t, MirrorPlan> plans;  ///< target zoomed frame -> newest accepted plan
  std::map<std::uint64_t, Clock::time_point> last_sample_sent;  ///< uniform frame -> wall time
  SensorServerStats counters;
  DurationRecorder scan_ms;
  DurationRecorder plan_latency_ms;
  std::uint64_t batch_counter = 0;

  // --- I/O thread only ---
  std::shared_ptr<Connection> controller;
  std::set<std::shared_ptr<Connection>> connections;

  Clock::time_point wall_of(double sensor_time_s) const {
    return t0 + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(sensor_time_s / config.speed));
  }

  // ------------------------------------------------------------------------- I/O thread

  void accept() {
    acceptor.async_accept([this](boost::system::error_code ec, asio::ip::tcp::socket socket) {
      if (ec) {
        if (ec == asio::error::operation_aborted) return;
        accept();
        return;
      }
      auto conn = std::make_shared<Connection>(std::move(socket));
      connections.insert(conn);
      protocol::SensorHello hello;
      {
        std::lock_guard lock(mutex);
        hello.next_frame = static_cast<std::uint64_t>(current_slot + 1);
      }
      hello.sensor_name = config.name;
      hello.scanner = geometry.config();
      hello.speed = config.speed;
      hello.has_truth = source->has_truth();
      hello.frames = total_frames.value_or(0);
      conn->send(detail::encode_shared(protocol::Message{hello}));
      std::weak_ptr<Connection> weak = conn;
      Connection::Handlers handlers;
      handlers.on_message = [this, weak](protocol::Message&& m) {
        if (auto c = weak.lock()) on_message(c, std::move(m));
      };
      handlers.on_decode_error = [this](const protocol::DecodeError&, bool) {
        std::lock_guard lock(mutex);
        ++counters.rejected_messages;
      };
      handlers.on_close = [this, weak](const std::string&) {
        if (auto c = weak.lock()) on_close(c);
      };
      conn->start(std::move(handlers));
      // A connection that does not claim control in time is closed.
      auto timer = std::make_shared<asio::steady_timer>(io.io());
      timer->expires_after(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(config.hello_timeout_s)));
      timer->async_wait([this, weak, timer](boost::system::error_code e) {
        if (e) return;
        auto c = weak.lock();
        if (c && c != controller && !c->closed()) {
          c->close("no controller_hello within the hello timeout");
        }
      });
      accept();
    });
  }

  void on_close(const std::shared_ptr<Connection>& conn) {
    connections.erase(conn);
    if (conn == controller) {
      controller.reset();
      std::lock_guard lock(mutex);
      controller_present = false;
      plans.clear();
    }
  }

  void on_message(const std::shared_ptr<Connection>& conn, protocol::Message&& message) {
    if (auto* hello = std::get_if<protocol::ControllerHello>(&message)) {
      if (controller && controller != conn) {
        std::string reason;
        {
          std::lock_guard lock(mutex);
          ++counters.controllers_refused;
          reason = "sensor " + config.name + " is already controlled by " + controller_label +
                   "; one node controls it at a time";
        }
        conn->send(detail::encode_shared(protocol::Message{protocol::ControllerRefused{reason}}));
        conn->close_after_flush("refused: " + reason);
        return;
      }
      if (controller == conn) return;  // a repeated hello
      controller = conn;
      {
        std::lock_guard lock(mutex);
        ++counters.controllers_accepted;
        ++session;
        controller_present = true;
        first_plan_target.reset();
        plans.clear();
        controller_label = "\"" + hello->node_name + "\" at " + conn->peer();
      }
      cv.notify_all();
      return;
    }
    if (auto* plan = std::get_if<protocol::MirrorPlanMessage>(&message)) {
      on_plan(conn, *plan);
      return;
    }
    std::lock_guard lock(mutex);
    ++counters.rejected_messages;  // a message a node must not send
  }

  void on_plan(const std::shared_ptr<Connection>& conn, const protocol::MirrorPlanMessage& m) {
    const auto now = Clock::now();
    protocol::PlanRejected reject;
    reject.sequence = m.plan.sequence;
    reject.target_frame = m.target_frame;
    protocol::PlanAck ack;
    bool accepted = false;
    {
      std::lock_guard lock(mutex);
      ++counters.plans_received;
      const std::uint64_t t = m.target_frame;
      const std::uint64_t begun = current_slot < 0 ? 0 : static_cast<std::uint64_t>(current_slot);
      if (conn != controller) {
        reject.code = protocol::PlanRejectReason::not_controller;
        reject.reason = "send controller_hello first";
      } else if (kind_of_frame(t) != FrameKind::zoomed) {
        reject.code = protocol::PlanRejectReason::not_zoomed_slot;
        reject.reason = "frame " + std::to_string(t) + " is a uniform slot";
      } else if (clock_started && static_cast<std::int64_t>(t) <= current_slot) {
        reject.code = protocol::PlanRejectReason::late;
        reject.reason =
            "frame " + std::to_string(t) + " began " +
            std::to_string(detail::ms_between(wall_of(geometry.line_start_s(t, 0)), now)) +
            " ms before the plan arrived";
        ++counters.plans_late;
      } else if (t > begun + config.plan_horizon_frames) {
        reject.code = protocol::PlanRejectReason::too_early;
        reject.reason = "frame " + std::to_string(t) + " is more than " +
                        std::to_string(config.plan_horizon_frames) + " frames ahead of frame " +
                        std::to_string(begun);
      } else if (const auto why = check_plan(m.plan, geometry)) {
        reject.code = protocol::PlanRejectReason::invalid_plan;
        reject.reason = *why;
      } else {
        accepted = true;
        auto it = plans.find(t);
        if (it == plans.end() || it->second.sequence <= m.plan.sequence) plans[t] = m.plan;
        if (!first_plan_target || t < *first_plan_target) first_plan_target = t;
        ++counters.plans_accepted;
        ack.sequence = m.plan.sequence;
        ack.target_frame = t;
        if (m.plan.source_uniform_frame >= 0) {
          const auto sent =
              last_sample_sent.find(static_cast<std::uint64_t>(m.plan.source_uniform_frame));
          if (sent != last_sample_sent.end()) {
            ack.latency_ms = detail::ms_between(sent->second, now);
            plan_latency_ms.record(ack.latency_ms);
          }
        }
        ack.slack_ms =
            clock_started ? detail::ms_between(now, wall_of(geometry.line_start_s(t, 0))) : 0.0;
      }
      if (!accepted) ++counters.plans_rejected;
    }
    conn->send(
        detail::encode_shared(accepted ? protocol::Message{ack} : protocol::Message{reject}));
  }

  /// Called on the I/O thread for data of controller session `s`.
  /// `last_of_uniform`: the frame whose last sample this is (plan latency starts here), or -1.
  void send_data(std::uint64_t s, std::shared_ptr<const detail::Bytes> bytes,
                 std::int64_t last_of_uniform) {
    if (!controller || !bytes) return;
    {
      std::lock_guard lock(mutex);
      if (s != session) return;
      if (last_of_uniform >= 0) {
        last_sample_sent[static_cast<std::uint64_t>(last_of_uniform)] = Clock::now();
      }
      if (controller->queued_bytes() + bytes->size() > config.max_send_queue_bytes) {
        ++counters.dropped_messages;
        return;
      }
      counters.bytes_sent += bytes->size();
    }
    controller->send(std::move(bytes));
  }

  // --------------------------------------------------------------------- scanner thread

  /// Sleeps until `t` or stop; false when stopping.
  bool sleep_until(Clock::time_point t) {
    std::unique_lock lock(mutex);
    cv.wait_until(lock, t, [this] { return stopping; });
    return !stopping;
  }

  void post(std::uint64_t s, std::shared_ptr<const detail::Bytes> bytes,
            std::int64_t last_of_uniform = -1) {
    asio::post(io.io(), [this, s, bytes = std::move(bytes), last_of_uniform]() mutable {
      send_data(s, std::move(bytes), last_of_uniform);
    });
  }

  void run_scanner() {
    // The simulator's ray casting stands in for the scanner hardware; on a shared machine it
    // must not delay the I/O threads (plans in, samples out), so it runs at a lower priority
    // (niceness + scanner_nice for this thread only; raising niceness needs no privilege).
    if (config.scanner_nice > 0) {
      const auto tid = static_cast<id_t>(::gettid());
      errno = 0;
      const int current = getpriority(PRIO_PROCESS, tid);
      if (errno == 0) setpriority(PRIO_PROCESS, tid, std::min(19, current + config.scanner_nice));
    }
    {
      std::unique_lock lock(mutex);
      cv.wait(lock,
              [this] { return stopping || !config.wait_for_controller || controller_present; });
      if (stopping) return;
      clock_started = true;
      t0 = Clock::now();
    }
    std::vector<std::uint8_t> scratch;
    protocol::SampleBatch batch;
    for (std::uint64_t f = 0; !total_frames || f < *total_frames; ++f) {
      // A plan is taken until the slot's first line, after the flyback: the window of
      // immediate steering.
      if (!sleep_until(wall_of(geometry.line_start_s(f, 0)))) return;
      const MirrorPlan* plan = nullptr;
      MirrorPlan chosen;
      bool stream = false;
      std::uint64_t s = 0;
      {
        std::lock_guard lock(mutex);
        current_slot = static_cast<std::int64_t>(f);
        ++counters.slots;
        if (kind_of_frame(f) == FrameKind::zoomed) {
          if (auto it = plans.find(f); it != plans.end()) {
            chosen = it->second;
            plan = &chosen;
          }
        }
        plans.erase(plans.begin(), plans.upper_bound(f));
        while (last_sample_sent.size() > 64) last_sample_sent.erase(last_sample_sent.begin());
        stream = controller_present;
        s = session;
      }
      if (!stream) continue;  // nobody listens: the slot passes unscanned

      const auto scan_start = Clock::now();
      const ScannedFrame scanned = source->scan(f, plan);
      scan_ms.record(detail::ms_between(scan_start, Clock::now()));
      post(s, detail::encode_shared(protocol::Message{protocol::FrameStart{scanned.info}}));

      std::size_t i = 0;
      const auto& samples = scanned.samples;
      std::uint64_t sent_samples = 0;
      while (i < samples.size()) {
        const std::uint16_t line = samples[i].line;
        std::size_t j = i;
        while (j < samples.size() && samples[j].line == line) ++j;
        const auto due = wall_of(geometry.line_start_s(f, line) + geometry.line_period_s());
        if (!sleep_until(due)) return;
        const double lag = detail::ms_between(due, Clock::now());
        batch.frame = f;
        batch.samples.assign(samples.begin() + static_cast<std::ptrdiff_t>(i),
                             samples.begin() + static_cast<std::ptrdiff_t>(j));
        bool drop = false, corrupt = false;
        {
          std::lock_guard lock(mutex);
          counters.max_lag_ms = std::max(counters.max_lag_ms, lag);
          ++batch_counter;
          if (config.drop_every_nth_batch > 0 && batch_counter % config.drop_every_nth_batch == 0) {
            drop = true;
            ++counters.dropped_batches_test;
          } else if (config.corrupt_every_nth_batch > 0 &&
                     batch_counter % config.corrupt_every_nth_batch == 0) {
            corrupt = true;
            ++counters.corrupted_batches_test;
          }
        }
        if (!drop) {
          auto bytes = detail::encode_shared(protocol::Message{batch});
          if (corrupt && bytes && bytes->size() > protocol::kHeaderBytes + 40) {
            auto copy = std::make_shared<detail::Bytes>(*bytes);
            (*copy)[protocol::kHeaderBytes + 37] ^= 0x20;  // inside the second sample
            bytes = copy;
          }
          const bool last_of_uniform =
              j == samples.size() && scanned.info.kind == FrameKind::uniform;
          post(s, std::move(bytes), last_of_uniform ? static_cast<std::int64_t>(f) : -1);
          sent_samples += j - i;
        }
        i = j;
      }
      protocol::FrameEnd end;
      end.frame = f;
      end.sample_count = static_cast<std::uint32_t>(samples.size());
      end.end_time_s = samples.empty() ? scanned.info.start_time_s : samples.back().time_s;
      post(s, detail::encode_shared(protocol::Message{end}));
      {
        std::lock_guard lock(mutex);
        counters.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
        ++counters.frames_streamed;
        counters.samples_sent += sent_samples;
        if (scanned.info.kind == FrameKind::zoomed) {
          if (!scanned.info.plan_fallback) {
            ++counters.zoomed_with_plan;
          } else if (first_plan_target && f > *first_plan_target) {
            ++counters.deadline_misses;
          } else {
            ++counters.startup_fallbacks;
          }
        }
      }
    }
    std::lock_guard lock(mutex);
    finished = true;
    cv.notify_all();
  }
};

SensorServer::SensorServer(std::unique_ptr<sensor::SampleSource> source,
                           const SensorServerConfig& config) {
  if (!source) throw std::invalid_argument("SensorServer: source is null");
  impl_ = std::make_unique<Impl>(std::move(source), config);
}

SensorServer::~SensorServer() { stop(); }

std::uint16_t SensorServer::port() const noexcept {
  boost::system::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

const ScanGeometry& SensorServer::geometry() const noexcept { return impl_->geometry; }

void SensorServer::start() {
  if (impl_->started) return;
  impl_->started = true;
  asio::post(impl_->io.io(), [this] { impl_->accept(); });
  impl_->io.start([this] {
    const int p = impl_->config.realtime_priority;
    if (p == 0) return;
    const std::string why = make_current_thread_realtime(p);
    std::lock_guard lock(impl_->mutex);
    impl_->counters.realtime = why.empty();
    impl_->counters.realtime_error = why;
  });
  impl_->scanner = std::thread([this] { impl_->run_scanner(); });
}

void SensorServer::stop() {
  if (!impl_) return;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopping && !impl_->scanner.joinable()) return;
    impl_->stopping = true;
  }
  impl_->cv.notify_all();
  if (impl_->scanner.joinable()) impl_->scanner.join();
  // Close everything on the I/O thread after writing what is queued (a stream that has just
  // finished still has its last frames' batches in the queue: cut, the node would see them
  // incomplete), waiting at most 2 s for a slow reader, then close hard and stop the thread.
  const auto on_io = [this](auto&& work) {
    auto promise = std::make_shared<std::promise<bool>>();
    auto future = promise->get_future();
    asio::post(impl_->io.io(), [promise, work] { promise->set_value(work()); });
    return future.wait_for(std::chrono::seconds(2)) == std::future_status::ready && future.get();
  };
  if (impl_->started) {
    on_io([this] {
      boost::system::error_code ec;
      impl_->acceptor.close(ec);
      auto connections = impl_->connections;
      for (const auto& c : connections) c->close_after_flush("sensor stopping");
      return true;
    });
    const auto flushed = [this] {
      for (const auto& c : impl_->connections) {
        if (!c->closed()) return false;
      }
      return true;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (!on_io(flushed) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    on_io([this] {
      auto connections = impl_->connections;
      for (const auto& c : connections) c->close("sensor stopping");
      return true;
    });
  }
  impl_->io.stop();
  {
    std::lock_guard lock(impl_->mutex);
    impl_->finished = true;
  }
  impl_->cv.notify_all();
}

bool SensorServer::wait_finished(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  return impl_->cv.wait_for(lock, timeout, [this] { return impl_->finished; });
}

SensorServerStats SensorServer::stats() const {
  SensorServerStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s = impl_->counters;
    s.finished = impl_->finished;
  }
  s.scan_ms = impl_->scan_ms.summary();
  s.plan_latency_ms = impl_->plan_latency_ms.summary();
  return s;
}

std::string format_stats(const SensorServerStats& s) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "sensor: %llu slots, %llu frames streamed, %llu samples; zoomed with plan %llu, "
                "deadline misses %llu (start-up %llu); plans %llu accepted / %llu rejected "
                "(%llu late); controllers %llu accepted / %llu refused; dropped %llu; rejected "
                "messages %llu; max lag %.2f ms",
                static_cast<unsigned long long>(s.slots),
                static_cast<unsigned long long>(s.frames_streamed),
                static_cast<unsigned long long>(s.samples_sent),
                static_cast<unsigned long long>(s.zoomed_with_plan),
                static_cast<unsigned long long>(s.deadline_misses),
                static_cast<unsigned long long>(s.startup_fallbacks),
                static_cast<unsigned long long>(s.plans_accepted),
                static_cast<unsigned long long>(s.plans_rejected),
                static_cast<unsigned long long>(s.plans_late),
                static_cast<unsigned long long>(s.controllers_accepted),
                static_cast<unsigned long long>(s.controllers_refused),
                static_cast<unsigned long long>(s.dropped_messages),
                static_cast<unsigned long long>(s.rejected_messages), s.max_lag_ms);
  std::string rt;
  if (s.realtime) rt = "\n  real-time (SCHED_FIFO) I/O thread";
  if (!s.realtime_error.empty()) rt = "\n  real-time scheduling refused: " + s.realtime_error;
  return std::string(buf) + "\n  scan " + format_summary(s.scan_ms) + "\n  plan latency " +
         format_summary(s.plan_latency_ms) + rt;
}

std::string to_json(const SensorServerStats& s) {
  nlohmann::json j;
  j["slots"] = s.slots;
  j["realtime"] = s.realtime;
  j["realtime_error"] = s.realtime_error;
  j["frames_streamed"] = s.frames_streamed;
  j["samples_sent"] = s.samples_sent;
  j["bytes_sent"] = s.bytes_sent;
  j["zoomed_with_plan"] = s.zoomed_with_plan;
  j["deadline_misses"] = s.deadline_misses;
  j["startup_fallbacks"] = s.startup_fallbacks;
  j["plans"] = {{"received", s.plans_received},
                {"accepted", s.plans_accepted},
                {"rejected", s.plans_rejected},
                {"late", s.plans_late}};
  j["controllers"] = {{"accepted", s.controllers_accepted}, {"refused", s.controllers_refused}};
  j["rejected_messages"] = s.rejected_messages;
  j["dropped_messages"] = s.dropped_messages;
  j["max_lag_ms"] = s.max_lag_ms;
  j["elapsed_s"] = s.elapsed_s;
  j["scan_ms"] = detail::summary_json(s.scan_ms);
  j["plan_latency_ms"] = detail::summary_json(s.plan_latency_ms);
  j["finished"] = s.finished;
  return j.dump(2);
}

}  // namespace fovea::runtime
