#include "node/sensor_link.hpp"

#include <chrono>
#include <exception>
#include <type_traits>
#include <variant>

namespace fovea::runtime::detail {

SensorLink::SensorLink(NodeShared& shared, AttentionWorker& attention, ClientHub& clients)
    : shared_(shared),
      attention_(attention),
      clients_(clients),
      reconnect_timer_(io_.io()),
      backoff_s_(shared.config.reconnect_initial_s) {}

void SensorLink::start(int priority) {
  asio::post(io_.io(), [this] { connect(); });
  io_.start([this, priority] { shared_.become_realtime(priority); });
}

std::future<void> SensorLink::shut_down() {
  return io_.run([this] {
    reconnect_timer_.cancel();
    if (conn_) conn_->close("node stopping");
  });
}

void SensorLink::stop() { io_.stop(); }

void SensorLink::post_plans(OutgoingPlans&& plans) {
  asio::post(io_.io(), [this, out = std::move(plans)]() mutable { send_plans(out); });
}

void SensorLink::connect() {
  if (shared_.stopping) return;
  auto resolver = std::make_shared<asio::ip::tcp::resolver>(io_.io());
  resolver->async_resolve(
      shared_.config.sensor.host, std::to_string(shared_.config.sensor.port),
      [this, resolver](boost::system::error_code ec, asio::ip::tcp::resolver::results_type results) {
        if (ec) {
          connect_failed("cannot resolve " + to_string(shared_.config.sensor) + ": " + ec.message());
          return;
        }
        auto socket = std::make_shared<asio::ip::tcp::socket>(io_.io());
        asio::async_connect(*socket, results,
                            [this, socket](boost::system::error_code e, const asio::ip::tcp::endpoint&) {
                              if (e) {
                                connect_failed("cannot connect to sensor at " +
                                               to_string(shared_.config.sensor) + ": " + e.message());
                                return;
                              }
                              connected(std::move(*socket));
                            });
      });
}

void SensorLink::connect_failed(const std::string& why) {
  shared_.locked([&] {
    shared_.status.last_error = why;
    ++shared_.connect_failures;
  });
  shared_.cv.notify_all();
  schedule_reconnect();
}

void SensorLink::schedule_reconnect() {
  if (shared_.stopping || !shared_.config.reconnect) return;
  reconnect_timer_.expires_after(
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff_s_)));
  backoff_s_ = std::min(backoff_s_ * 2.0, shared_.config.reconnect_max_s);
  reconnect_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) connect();
  });
}

void SensorLink::connected(asio::ip::tcp::socket socket) {
  if (shared_.stopping) return;
  ++session_;
  session_streaming_ = false;
  have_sample_clock_ = false;
  pace_points_.clear();
  immediate_sequences_.clear();  // a session gone answers nothing (counted unanswered)
  any_plan_sent_ = false;
  frame_open_ = false;
  conn_ = std::make_shared<Connection>(std::move(socket));
  std::weak_ptr<Connection> weak = conn_;
  Connection::Handlers handlers;
  handlers.on_message = [this, weak](protocol::Message&& m) {
    if (auto c = weak.lock(); c && c == conn_) on_sensor_message(std::move(m));
  };
  handlers.on_decode_error = [this](const protocol::DecodeError& e, bool) {
    shared_.locked([&] {
      ++shared_.counters.rejected_messages;
      shared_.counters.last_rejected = "sensor: " + e.reason;
    });
  };
  handlers.on_close = [this, weak](const std::string& why) {
    auto c = weak.lock();
    if (c && c == conn_) on_sensor_closed(why);
  };
  conn_->start(std::move(handlers));
}

void SensorLink::on_sensor_closed(const std::string& why) {
  if (frame_open_) finish_frame();  // cut short: kept, flagged incomplete
  conn_.reset();
  const bool was_connected = session_streaming_;
  shared_.locked([&] {
    if (was_connected) ++shared_.counters.sensor_disconnects;
    shared_.status.connected = false;
    if (!shared_.status.refused || was_connected) shared_.status.last_error = "sensor link closed: " + why;
  });
  shared_.cv.notify_all();
  if (was_connected) backoff_s_ = shared_.config.reconnect_initial_s;
  schedule_reconnect();
}

void SensorLink::on_sensor_message(protocol::Message&& message) {
  const auto t0 = Clock::now();
  std::visit(
      [&](auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, protocol::SensorHello>) {
          on_hello(m);
        } else if constexpr (std::is_same_v<T, protocol::FrameStart>) {
          on_frame_start(m, t0);
        } else if constexpr (std::is_same_v<T, protocol::SampleBatch>) {
          on_batch(m, t0);
        } else if constexpr (std::is_same_v<T, protocol::FrameEnd>) {
          if (frame_open_ && m.frame == open_frame_) {
            open_receiver_ms_ += ms_between(t0, Clock::now());
            finish_frame();
          }
        } else if constexpr (std::is_same_v<T, protocol::PlanAck>) {
          if (immediate_sequences_.erase(m.sequence) > 0) {
            shared_.locked([&] {
              --shared_.counters.immediate_unanswered;
              ++shared_.counters.immediate_on_time;
            });
            return;
          }
          shared_.locked([&] { ++shared_.counters.plans_acked; });
          if (m.latency_ms >= 0) shared_.plan_latency_ms.record(m.latency_ms);
        } else if constexpr (std::is_same_v<T, protocol::PlanRejected>) {
          if (immediate_sequences_.erase(m.sequence) > 0) {
            shared_.locked([&] {
              --shared_.counters.immediate_unanswered;
              ++shared_.counters.immediate_missed;
            });
            return;
          }
          shared_.locked([&] {
            ++shared_.counters.plans_rejected;
            if (m.code == protocol::PlanRejectReason::late) {
              ++shared_.counters.plans_rejected_late;
              ++shared_.counters.deadline_misses;
            }
          });
        } else if constexpr (std::is_same_v<T, protocol::ControllerRefused>) {
          shared_.locked([&] {
            shared_.status.refused = true;
            shared_.status.last_error = "sensor refused control: " + m.reason;
          });
          shared_.cv.notify_all();
        } else {
          shared_.locked([&] {  // not a sensor's message
            ++shared_.counters.rejected_messages;
            shared_.counters.last_rejected = std::string("sensor: ") +
                                     protocol::to_string(protocol::type_of(message)) +
                                     " does not belong on the sensor link";
          });
        }
      },
      message);
}

void SensorLink::on_hello(const protocol::SensorHello& hello) {
  // The decoder has validated the scanner config (ScanGeometry accepts it); the receiver
  // config was validated with the node's.
  try {
    ScanGeometry g(hello.scanner);
    assembler_.emplace(g, shared_.config.loop.receiver);
    geometry_ = g;
  } catch (const std::exception& e) {
    shared_.locked([&] { shared_.status.last_error = std::string("unusable sensor_hello: ") + e.what(); });
    conn_->close("unusable sensor_hello");
    return;
  }
  speed_ = hello.speed;
  shared_.locked([&] { shared_.sensor_scanner = hello.scanner; });
  conn_->send(
      encode_shared(protocol::Message{protocol::ControllerHello{shared_.config.name}}));
}

void SensorLink::on_frame_start(const protocol::FrameStart& m, Clock::time_point t0) {
  if (!assembler_) {
    shared_.locked([&] {
      ++shared_.counters.rejected_messages;
      shared_.counters.last_rejected = "sensor: frame_start before sensor_hello";
    });
    return;
  }
  if (frame_open_) finish_frame();  // the previous frame's end never came
  if (!session_streaming_) {
    session_streaming_ = true;
    backoff_s_ = shared_.config.reconnect_initial_s;
    shared_.locked([&] {
      shared_.status.connected = true;
      shared_.status.refused = false;
      shared_.status.last_error.clear();
      ++shared_.status.connects;
      ++shared_.counters.sensor_connects;
    });
    shared_.cv.notify_all();
  }
  if (last_frame_started_ && m.info.frame > *last_frame_started_ + 1) {
    // Frames between were started by the sensor but never reached the assembler.
    shared_.locked([&] { shared_.counters.frames_lost += m.info.frame - *last_frame_started_ - 1; });
  }
  last_frame_started_ = m.info.frame;
  assembler_->begin(m.info);
  frame_open_ = true;
  open_frame_ = m.info.frame;
  open_receiver_ms_ = ms_between(t0, Clock::now());
}

void SensorLink::on_batch(const protocol::SampleBatch& m, Clock::time_point t0) {
  if (!m.samples.empty()) {
    // Timestamps outside their frame's slot (by more than a frame period) are kept with the
    // samples but not trusted as the sensor clock: a clock that jumps would make every plan
    // look late (or early) until the next batch.
    const auto outside_slot = [&](const Sample& sample) {
      if (!geometry_) return false;
      const double start = geometry_->frame_start_s(m.frame), period = geometry_->frame_period_s();
      return !(sample.time_s >= start - period && sample.time_s <= start + 2.0 * period);
    };
    if (outside_slot(m.samples.front()) || outside_slot(m.samples.back())) {
      shared_.locked([&] { ++shared_.counters.clock_anomalies; });
    } else {
      have_sample_clock_ = true;
      last_sample_time_s_ = m.samples.back().time_s;
      last_sample_received_ = t0;
    }
  }
  if (!frame_open_ || m.frame != open_frame_) {
    shared_.locked([&] { shared_.counters.stray_samples += m.samples.size(); });
    return;
  }
  assembler_->add(m.samples);
  open_receiver_ms_ += ms_between(t0, Clock::now());
}

/// The sensor's pace in sensor seconds per wall second, over the last few frames: its speed
/// while it keeps its clock; less while it lags it (a simulator slower than its speed starts
/// every slot late, and scans them at the pace its CPU allows). Deviations under 5 % are
/// jitter and read as the speed.
double SensorLink::sensor_pace() const {
  if (pace_points_.size() < 2) return speed_;
  const auto& [t_first, w_first] = pace_points_.front();
  const auto& [t_last, w_last] = pace_points_.back();
  const double wall_s = std::chrono::duration<double>(w_last - w_first).count();
  if (wall_s <= 0.0 || t_last <= t_first) return speed_;
  const double pace = (t_last - t_first) / wall_s;
  return pace > 0.95 * speed_ ? speed_ : pace;
}

void SensorLink::finish_frame() {
  const auto t0 = Clock::now();
  frame_open_ = false;
  if (have_sample_clock_) {
    pace_points_.emplace_back(last_sample_time_s_, last_sample_received_);
    while (pace_points_.size() > 4) pace_points_.pop_front();
  }
  const std::uint64_t rejected = assembler_->rejected_in_frame();
  Frame frame = assembler_->finish();
  const auto ready = Clock::now();
  shared_.receiver_ms.record(open_receiver_ms_ + ms_between(t0, ready));
  shared_.locked([&] {
    ++shared_.counters.frames;
    shared_.counters.stray_samples += rejected;
    if (!frame.complete) {
      ++shared_.counters.incomplete_frames;
      shared_.counters.missing_samples += frame.missing_samples;
    }
    if (frame.kind == FrameKind::uniform) {
      ++shared_.counters.uniform_frames;
    } else {
      ++shared_.counters.zoomed_frames;
      if (frame.plan_fallback) {
        ++shared_.counters.zoomed_fallback;
      } else {
        ++shared_.counters.zoomed_with_plan;
      }
    }
  });
  // The frame goes to the clients before attention can see it, so that a client always gets a
  // uniform frame before its saliency map and region of interest (both posted to the client
  // thread after attention).
  std::optional<AttentionJob> job;
  if (frame.kind == FrameKind::uniform) {
    job.emplace(AttentionJob{frame, *geometry_, session_, last_sample_received_,
                             std::move(last_zoomed_)});
    last_zoomed_.reset();
  } else if (shared_.config.loop.refine.enabled) {
    last_zoomed_ = frame;  // shares the pixels; the assembler gives every frame new buffers
  }
  if (shared_.config.observer && frame.kind != FrameKind::uniform) {
    NodeObservation seen;
    seen.frame = &frame;
    seen.geometry = &*geometry_;
    shared_.observe(seen);
  }
  auto item = std::make_shared<FrameItem>();
  item->frame = std::move(frame);
  item->ready = ready;
  shared_.locked([&] { item->input = shared_.in_force; });
  clients_.post_frame(std::move(item));
  if (job) attention_.submit(std::move(*job));
}

/// Wall time left before the first line of sensor frame `target`, estimated from the sensor
/// clock at the pace the sensor has kept lately (its speed unless it lags its clock).
double SensorLink::remaining_ms(std::uint64_t target, Clock::time_point now) const {
  if (!have_sample_clock_) return 1e9;
  const double pace = sensor_pace();
  const double sensor_now =
      last_sample_time_s_ +
      std::chrono::duration<double>(now - last_sample_received_).count() * pace;
  return (geometry_->line_start_s(target, 0) - sensor_now) / pace * 1000.0;
}

/// On the receiver thread: the deadline test of each plan, then it goes out (or not). The
/// immediate candidate first (its slot comes first), then the pipelined plan.
void SensorLink::send_plans(OutgoingPlans& out) {
  const auto now = Clock::now();
  if (out.session != session_ || !conn_ || !geometry_) {
    shared_.locked([&] { ++shared_.counters.plans_not_sent_unlinked; });
    out.roi->plan_sent = false;
    clients_.post_roi(out.roi);
    return;
  }
  bool immediate_sent = false;
  if (out.immediate) {
    if (remaining_ms(out.immediate_target, now) < shared_.config.plan_margin_ms) {
      shared_.locked([&] { ++shared_.counters.immediate_fell_back; });
    } else {
      conn_->send(encode_shared(
          protocol::Message{protocol::MirrorPlanMessage{out.immediate_target, *out.immediate}}));
      immediate_sequences_.insert(out.immediate->sequence);
      shared_.locked([&] { ++shared_.counters.immediate_unanswered; });
      immediate_sent = true;
    }
  }
  bool sent = false;
  if (remaining_ms(out.target, now) < shared_.config.plan_margin_ms) {
    shared_.locked([&] {
      ++shared_.counters.plans_not_sent_late;
      ++shared_.counters.deadline_misses;
    });
  } else {
    conn_->send(
        encode_shared(protocol::Message{protocol::MirrorPlanMessage{out.target, out.plan}}));
    sent = true;
    shared_.locked([&] { ++shared_.counters.plans_sent; });
  }
  if (sent || immediate_sent) {
    if (any_plan_sent_) shared_.control_cycle_ms.record(ms_between(last_plan_sent_, now));
    any_plan_sent_ = true;
    last_plan_sent_ = now;
    shared_.plan_turnaround_ms.record(ms_between(out.last_sample, now));
  }
  // The clients hear of the plan that steers the nearest slot.
  if (immediate_sent) {
    out.immediate_roi->plan_sent = true;
    clients_.post_roi(out.immediate_roi);
  } else {
    out.roi->plan_sent = sent;
    clients_.post_roi(out.roi);
  }
}

}  // namespace fovea::runtime::detail
