#include "fovea/runtime/node.hpp"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <future>
#include <map>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/loop/foveation_step.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "fovea/runtime/user_input.hpp"
#include "link.hpp"
#include "stats_json.hpp"

namespace fovea::runtime {

using detail::Clock;
using detail::Connection;

void NodeConfig::validate() const {
  if (sensor.port == 0) throw ConfigError("node.sensor", "a sensor port is required");
  if (sensor.host.empty()) throw ConfigError("node.sensor", "a sensor host is required");
  require_in_range("node.plan_margin_ms", plan_margin_ms, 0.0, 1000.0);
  require_in_range("node.client_queue_frames", static_cast<double>(client_queue_frames), 1.0,
                   1024.0);
  require_in_range("node.attention_queue_frames", static_cast<double>(attention_queue_frames), 1.0,
                   64.0);
  require_in_half_open("node.reconnect_initial_s", reconnect_initial_s, 0.0, 60.0);
  require_in_range("node.reconnect_max_s", reconnect_max_s, reconnect_initial_s, 600.0);
  require_in_range("node.realtime_priority", static_cast<double>(realtime_priority), 0.0,
                   static_cast<double>(kMaxRealtimePriority));
  loop.validate();
}

namespace {

constexpr std::uint64_t kSaliencyTag = std::uint64_t{1} << 63;

/// A uniform frame waiting for attention.
struct AttentionJob {
  Frame frame;
  ScanGeometry geometry;
  std::uint64_t session = 0;
  Clock::time_point last_sample_received{};
  /// Zoom refinement (loop.refine.enabled): the zoomed frame received last before this one.
  std::optional<Frame> zoomed;
};

/// The plans of one uniform frame on their way to the sensor.
struct OutgoingPlans {
  std::uint64_t session = 0;
  Clock::time_point last_sample{};
  std::uint64_t target = 0;  ///< the pipelined plan (the fallback with immediate steering)
  MirrorPlan plan;
  std::shared_ptr<protocol::RegionOfInterest> roi;
  std::optional<MirrorPlan> immediate;  ///< immediate steering: the candidate for target u + 1
  std::uint64_t immediate_target = 0;
  std::shared_ptr<protocol::RegionOfInterest> immediate_roi;
};

/// A frame on its way to the clients.
struct FrameItem {
  Frame frame;
  Clock::time_point ready{};
  protocol::InputState input;
};

protocol::InputState input_state_of(const SteeringSettings& s, std::uint32_t id,
                                    std::uint64_t since) {
  protocol::InputState state;
  state.input_id = id;
  state.attention = s.attention.algorithm;
  state.heuristics = s.attention.background.heuristics;
  state.roi_active = s.roi_active;
  state.roi = s.roi;
  state.roi_frames_left = s.roi_frames;
  state.since_frame = since;
  return state;
}

}  // namespace

struct FoveationNode::Impl {
  explicit Impl(const NodeConfig& cfg)
      : config((cfg.validate(), cfg)),
        acceptor(
            detail::make_acceptor(client_io.io(), config.listen.host, config.listen.port, "node")),
        reconnect_timer(sensor_io.io()),
        backoff_s(config.reconnect_initial_s) {
    startup.attention = config.loop.attention;
    startup.planner = config.loop.planner;
    accepted_settings = startup;
    in_use = startup;
    in_force = input_state_of(startup, 0, 0);
  }

  NodeConfig config;
  detail::IoThread sensor_io;  ///< the receiver thread
  detail::IoThread client_io;  ///< the client-serving thread
  asio::ip::tcp::acceptor acceptor;
  std::thread attention_thread;
  bool started = false;
  std::atomic<bool> stopping{false};

  // ---------------------------------------------- receiver thread (sensor_io) state only
  asio::steady_timer reconnect_timer;
  std::shared_ptr<Connection> sensor_conn;
  std::optional<ScanGeometry> geometry;
  std::optional<receiver::FrameAssembler> assembler;
  double speed = 1.0;
  bool frame_open = false;
  std::uint64_t open_frame = 0;
  double open_receiver_ms = 0.0;
  bool have_sample_clock = false;
  double last_sample_time_s = 0.0;
  Clock::time_point last_sample_received{};
  /// (newest sample time, its arrival) at the end of each of the last few frames: the sensor's
  /// observed pace (see sensor_pace()).
  std::deque<std::pair<double, Clock::time_point>> pace_points;
  bool any_plan_sent = false;
  Clock::time_point last_plan_sent{};
  double backoff_s;
  std::uint64_t link_session = 0;  ///< incremented per connection
  std::optional<Frame> last_zoomed;  ///< zoom refinement: goes with the next uniform frame's job
  std::set<std::uint64_t> immediate_sequences;  ///< this session's immediate plans, unanswered
  bool session_streaming = false;  ///< a frame_start arrived in this session
  /// The newest frame started, over every session (gaps across a reconnection count as lost).
  std::optional<std::uint64_t> last_frame_started;

  // --------------------------------------------------- shared state under `mutex`
  mutable std::mutex mutex;
  std::condition_variable cv;
  NodeStats counters;
  SensorLinkStatus status;
  std::uint64_t connect_failures = 0;
  std::optional<ScannerConfig> sensor_scanner;
  DurationRecorder receiver_ms, attention_ms, planner_ms, control_cycle_ms, plan_latency_ms,
      plan_turnaround_ms, network_ms;
  int realtime_threads_asked = 0;
  std::atomic<std::uint64_t> current_session{0};

  // steering, under `mutex`
  SteeringSettings startup;
  SteeringSettings accepted_settings;  ///< after every accepted input (what the next will edit)
  std::optional<std::pair<SteeringSettings, std::uint32_t>> pending;
  SteeringSettings in_use;  ///< attention thread's copy (also under mutex for reads)
  protocol::InputState in_force;

  // attention queue
  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  std::deque<AttentionJob> queue;
  bool queue_closed = false;

  // ------------------------------------------------ client thread (client_io) state only
  struct ClientSession {
    std::shared_ptr<Connection> conn;
    std::string name;
    bool subscribed = false;
    std::uint8_t streams = 0;
    std::uint64_t dropped = 0;
  };
  std::map<Connection*, ClientSession> clients;

  template <class F>
  void locked(F&& f) {
    std::lock_guard lock(mutex);
    f();
  }

  // ============================================================== receiver thread

  void connect() {
    if (stopping) return;
    auto resolver = std::make_shared<asio::ip::tcp::resolver>(sensor_io.io());
    resolver->async_resolve(
        config.sensor.host, std::to_string(config.sensor.port),
        [this, resolver](std::error_code ec, asio::ip::tcp::resolver::results_type results) {
          if (ec) {
            connect_failed("cannot resolve " + to_string(config.sensor) + ": " + ec.message());
            return;
          }
          auto socket = std::make_shared<asio::ip::tcp::socket>(sensor_io.io());
          asio::async_connect(*socket, results,
                              [this, socket](std::error_code e, const asio::ip::tcp::endpoint&) {
                                if (e) {
                                  connect_failed("cannot connect to sensor at " +
                                                 to_string(config.sensor) + ": " + e.message());
                                  return;
                                }
                                connected(std::move(*socket));
                              });
        });
  }

  void connect_failed(const std::string& why) {
    locked([&] {
      status.last_error = why;
      ++connect_failures;
    });
    cv.notify_all();
    schedule_reconnect();
  }

  void schedule_reconnect() {
    if (stopping || !config.reconnect) return;
    reconnect_timer.expires_after(
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff_s)));
    backoff_s = std::min(backoff_s * 2.0, config.reconnect_max_s);
    reconnect_timer.async_wait([this](std::error_code ec) {
      if (!ec) connect();
    });
  }

  void connected(asio::ip::tcp::socket socket) {
    if (stopping) return;
    ++link_session;
    current_session = link_session;
    session_streaming = false;
    have_sample_clock = false;
    pace_points.clear();
    immediate_sequences.clear();  // a session gone answers nothing (counted unanswered)
    any_plan_sent = false;
    frame_open = false;
    sensor_conn = std::make_shared<Connection>(std::move(socket));
    std::weak_ptr<Connection> weak = sensor_conn;
    Connection::Handlers handlers;
    handlers.on_message = [this, weak](protocol::Message&& m) {
      if (auto c = weak.lock(); c && c == sensor_conn) on_sensor_message(std::move(m));
    };
    handlers.on_decode_error = [this](const protocol::DecodeError& e, bool) {
      locked([&] {
        ++counters.rejected_messages;
        counters.last_rejected = "sensor: " + e.reason;
      });
    };
    handlers.on_close = [this, weak](const std::string& why) {
      auto c = weak.lock();
      if (c && c == sensor_conn) on_sensor_closed(why);
    };
    sensor_conn->start(std::move(handlers));
  }

  void on_sensor_closed(const std::string& why) {
    if (frame_open) finish_frame();  // cut short: kept, flagged incomplete
    sensor_conn.reset();
    const bool was_connected = session_streaming;
    locked([&] {
      if (was_connected) ++counters.sensor_disconnects;
      status.connected = false;
      if (!status.refused || was_connected) status.last_error = "sensor link closed: " + why;
    });
    cv.notify_all();
    if (was_connected) backoff_s = config.reconnect_initial_s;
    schedule_reconnect();
  }

  void on_sensor_message(protocol::Message&& message) {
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
            if (frame_open && m.frame == open_frame) {
              open_receiver_ms += detail::ms_between(t0, Clock::now());
              finish_frame();
            }
          } else if constexpr (std::is_same_v<T, protocol::PlanAck>) {
            if (immediate_sequences.erase(m.sequence) > 0) {
              locked([&] {
                --counters.immediate_unanswered;
                ++counters.immediate_on_time;
              });
              return;
            }
            locked([&] { ++counters.plans_acked; });
            if (m.latency_ms >= 0) plan_latency_ms.record(m.latency_ms);
          } else if constexpr (std::is_same_v<T, protocol::PlanRejected>) {
            if (immediate_sequences.erase(m.sequence) > 0) {
              locked([&] {
                --counters.immediate_unanswered;
                ++counters.immediate_missed;
              });
              return;
            }
            locked([&] {
              ++counters.plans_rejected;
              if (m.code == protocol::PlanRejectReason::late) {
                ++counters.plans_rejected_late;
                ++counters.deadline_misses;
              }
            });
          } else if constexpr (std::is_same_v<T, protocol::ControllerRefused>) {
            locked([&] {
              status.refused = true;
              status.last_error = "sensor refused control: " + m.reason;
            });
            cv.notify_all();
          } else {
            locked([&] {  // not a sensor's message
              ++counters.rejected_messages;
              counters.last_rejected = std::string("sensor: ") +
                                       protocol::to_string(protocol::type_of(message)) +
                                       " does not belong on the sensor link";
            });
          }
        },
        message);
  }

  void on_hello(const protocol::SensorHello& hello) {
    // The decoder has validated the scanner config (ScanGeometry accepts it); the receiver
    // config was validated with the node's.
    try {
      ScanGeometry g(hello.scanner);
      assembler.emplace(g, config.loop.receiver);
      geometry = g;
    } catch (const std::exception& e) {
      locked([&] { status.last_error = std::string("unusable sensor_hello: ") + e.what(); });
      sensor_conn->close("unusable sensor_hello");
      return;
    }
    speed = hello.speed;
    locked([&] { sensor_scanner = hello.scanner; });
    sensor_conn->send(
        detail::encode_shared(protocol::Message{protocol::ControllerHello{config.name}}));
  }

  void on_frame_start(const protocol::FrameStart& m, Clock::time_point t0) {
    if (!assembler) {
      locked([&] {
        ++counters.rejected_messages;
        counters.last_rejected = "sensor: frame_start before sensor_hello";
      });
      return;
    }
    if (frame_open) finish_frame();  // the previous frame's end never came
    if (!session_streaming) {
      session_streaming = true;
      backoff_s = config.reconnect_initial_s;
      locked([&] {
        status.connected = true;
        status.refused = false;
        status.last_error.clear();
        ++status.connects;
        ++counters.sensor_connects;
      });
      cv.notify_all();
    }
    if (last_frame_started && m.info.frame > *last_frame_started + 1) {
      // Frames between were started by the sensor but never reached the assembler.
      locked([&] { counters.frames_lost += m.info.frame - *last_frame_started - 1; });
    }
    last_frame_started = m.info.frame;
    assembler->begin(m.info);
    frame_open = true;
    open_frame = m.info.frame;
    open_receiver_ms = detail::ms_between(t0, Clock::now());
  }

  void on_batch(const protocol::SampleBatch& m, Clock::time_point t0) {
    if (!m.samples.empty()) {
      // Timestamps outside their frame's slot (by more than a frame period) are kept with the
      // samples but not trusted as the sensor clock: a clock that jumps would make every plan
      // look late (or early) until the next batch.
      const auto outside_slot = [&](const Sample& sample) {
        if (!geometry) return false;
        const double start = geometry->frame_start_s(m.frame), period = geometry->frame_period_s();
        return !(sample.time_s >= start - period && sample.time_s <= start + 2.0 * period);
      };
      if (outside_slot(m.samples.front()) || outside_slot(m.samples.back())) {
        locked([&] { ++counters.clock_anomalies; });
      } else {
        have_sample_clock = true;
        last_sample_time_s = m.samples.back().time_s;
        last_sample_received = t0;
      }
    }
    if (!frame_open || m.frame != open_frame) {
      locked([&] { counters.stray_samples += m.samples.size(); });
      return;
    }
    assembler->add(m.samples);
    open_receiver_ms += detail::ms_between(t0, Clock::now());
  }

  /// The sensor's pace in sensor seconds per wall second, over the last few frames: its speed
  /// while it keeps its clock; less while it lags it (a simulator slower than its speed starts
  /// every slot late, and scans them at the pace its CPU allows). Deviations under 5 % are
  /// jitter and read as the speed.
  double sensor_pace() const {
    if (pace_points.size() < 2) return speed;
    const auto& [t_first, w_first] = pace_points.front();
    const auto& [t_last, w_last] = pace_points.back();
    const double wall_s = std::chrono::duration<double>(w_last - w_first).count();
    if (wall_s <= 0.0 || t_last <= t_first) return speed;
    const double pace = (t_last - t_first) / wall_s;
    return pace > 0.95 * speed ? speed : pace;
  }

  void finish_frame() {
    const auto t0 = Clock::now();
    frame_open = false;
    if (have_sample_clock) {
      pace_points.emplace_back(last_sample_time_s, last_sample_received);
      while (pace_points.size() > 4) pace_points.pop_front();
    }
    const std::uint64_t rejected = assembler->rejected_in_frame();
    Frame frame = assembler->finish();
    const auto ready = Clock::now();
    receiver_ms.record(open_receiver_ms + detail::ms_between(t0, ready));
    locked([&] {
      ++counters.frames;
      counters.stray_samples += rejected;
      if (!frame.complete) {
        ++counters.incomplete_frames;
        counters.missing_samples += frame.missing_samples;
      }
      if (frame.kind == FrameKind::uniform) {
        ++counters.uniform_frames;
      } else {
        ++counters.zoomed_frames;
        if (frame.plan_fallback) {
          ++counters.zoomed_fallback;
        } else {
          ++counters.zoomed_with_plan;
        }
      }
    });
    // The frame goes to the clients before attention can see it, so that a client always gets a
    // uniform frame before its saliency map and region of interest (both posted to the client
    // thread after attention).
    std::optional<AttentionJob> job;
    if (frame.kind == FrameKind::uniform) {
      job.emplace(AttentionJob{frame, *geometry, link_session, last_sample_received,
                               std::move(last_zoomed)});
      last_zoomed.reset();
    } else if (config.loop.refine.enabled) {
      last_zoomed = frame;  // shares the pixels; the assembler gives every frame new buffers
    }
    if (config.observer && frame.kind != FrameKind::uniform) {
      NodeObservation seen;
      seen.frame = &frame;
      seen.geometry = &*geometry;
      observe(seen);
    }
    auto item = std::make_shared<FrameItem>();
    item->frame = std::move(frame);
    item->ready = ready;
    locked([&] { item->input = in_force; });
    asio::post(client_io.io(), [this, item] { deliver_frame(*item); });
    if (job) {
      bool dropped = false;
      {
        std::lock_guard lock(queue_mutex);
        if (queue.size() >= config.attention_queue_frames) {
          queue.pop_front();
          dropped = true;
        }
        queue.push_back(std::move(*job));
      }
      queue_cv.notify_one();
      if (dropped) {
        locked([&] {
          ++counters.attention_drops;
          ++counters.deadline_misses;
        });
      }
    }
  }

  /// Wall time left before the first line of sensor frame `target`, estimated from the sensor
  /// clock at the pace the sensor has kept lately (its speed unless it lags its clock).
  double remaining_ms(std::uint64_t target, Clock::time_point now) const {
    if (!have_sample_clock) return 1e9;
    const double pace = sensor_pace();
    const double sensor_now =
        last_sample_time_s +
        std::chrono::duration<double>(now - last_sample_received).count() * pace;
    return (geometry->line_start_s(target, 0) - sensor_now) / pace * 1000.0;
  }

  /// On the receiver thread: the deadline test of each plan, then it goes out (or not). The
  /// immediate candidate first (its slot comes first), then the pipelined plan.
  void send_plans(OutgoingPlans& out) {
    const auto now = Clock::now();
    if (out.session != link_session || !sensor_conn || !geometry) {
      locked([&] { ++counters.plans_not_sent_unlinked; });
      out.roi->plan_sent = false;
      broadcast_roi(out.roi);
      return;
    }
    bool immediate_sent = false;
    if (out.immediate) {
      if (remaining_ms(out.immediate_target, now) < config.plan_margin_ms) {
        locked([&] { ++counters.immediate_fell_back; });
      } else {
        sensor_conn->send(detail::encode_shared(
            protocol::Message{protocol::MirrorPlanMessage{out.immediate_target, *out.immediate}}));
        immediate_sequences.insert(out.immediate->sequence);
        locked([&] { ++counters.immediate_unanswered; });
        immediate_sent = true;
      }
    }
    bool sent = false;
    if (remaining_ms(out.target, now) < config.plan_margin_ms) {
      locked([&] {
        ++counters.plans_not_sent_late;
        ++counters.deadline_misses;
      });
    } else {
      sensor_conn->send(
          detail::encode_shared(protocol::Message{protocol::MirrorPlanMessage{out.target, out.plan}}));
      sent = true;
      locked([&] { ++counters.plans_sent; });
    }
    if (sent || immediate_sent) {
      if (any_plan_sent) control_cycle_ms.record(detail::ms_between(last_plan_sent, now));
      any_plan_sent = true;
      last_plan_sent = now;
      plan_turnaround_ms.record(detail::ms_between(out.last_sample, now));
    }
    // The clients hear of the plan that steers the nearest slot.
    if (immediate_sent) {
      out.immediate_roi->plan_sent = true;
      broadcast_roi(out.immediate_roi);
    } else {
      out.roi->plan_sent = sent;
      broadcast_roi(out.roi);
    }
  }

  void broadcast_roi(const std::shared_ptr<protocol::RegionOfInterest>& roi) {
    asio::post(client_io.io(), [this, roi] {
      broadcast(protocol::kStreamRoi, detail::encode_shared(protocol::Message{*roi}), false, 0);
    });
  }

  // ============================================================= attention thread

  void observe(const NodeObservation& seen) noexcept {
    try {
      config.observer(seen);
    } catch (...) {
      // an observer's failure must not stop the loop (see NodeConfig::observer)
    }
  }

  /// Called first on each of the node's threads (NodeConfig::realtime_priority).
  void become_realtime(int priority) {
    if (priority == 0) return;
    const std::string why = make_current_thread_realtime(priority);
    locked([&] {
      if (++realtime_threads_asked == 1) counters.realtime = true;
      if (!why.empty()) {
        counters.realtime = false;
        if (counters.realtime_error.empty()) counters.realtime_error = why;
      }
    });
  }

  void run_attention() {
    SteeringSettings settings;
    {
      std::lock_guard lock(mutex);
      settings = in_use;
    }
    std::optional<loop::FoveationStep> step;
    try {
      step.emplace(config.loop);
    } catch (const std::exception&) {
      return;  // validated at construction; cannot happen
    }
    std::uint64_t step_session = 0;
    SaliencyMap map;
    for (;;) {
      AttentionJob job;
      {
        std::unique_lock lock(queue_mutex);
        queue_cv.wait(lock, [this] { return queue_closed || !queue.empty(); });
        if (queue_closed) return;
        job = std::move(queue.front());
        queue.pop_front();
      }
      const std::uint64_t frame_number = job.frame.number;
      // User input accepted since the last uniform frame applies from this one.
      std::optional<std::pair<SteeringSettings, std::uint32_t>> change;
      {
        std::lock_guard lock(mutex);
        change.swap(pending);
      }
      bool input_changed = false;
      if (change) {
        const SteeringSettings& next = change->first;
        try {
          step->reconfigure(next.attention, next.planner);
          if (next.roi_active) {
            step->set_user_band(next.roi, next.roi_frames);
          } else {
            step->clear_user_band();
          }
          settings = next;
          std::lock_guard lock(mutex);
          in_use = settings;
          in_force = input_state_of(settings, change->second, frame_number);
          input_changed = true;
        } catch (const std::exception&) {
          // decide_steering validated it; keep the current settings if construction fails
        }
      }
      if (job.session != step_session) {  // a new sensor session numbers frames anew
        step->restart_refinement();
        step->restart_ego_motion();
        step_session = job.session;
      }
      if (job.zoomed) step->observe_zoomed(*job.zoomed);
      loop::StepPlans plans = step->plan_uniform(job.frame, job.geometry, map);
      attention_ms.record(plans.attention_ms);
      planner_ms.record(plans.planner_ms);
      if (plans.user_band) {
        if (plans.band_ended) {
          settings.roi_active = false;  // the band has run its course
          settings.roi_frames = 0;
          std::lock_guard lock(mutex);
          in_use = settings;
          accepted_settings.roi_active = false;
          in_force.roi_active = false;
          in_force.roi_frames_left = 0;
          input_changed = true;
        } else if (step->user_band() && step->user_band()->frames_left > 0) {
          settings.roi_frames = step->user_band()->frames_left;
          std::lock_guard lock(mutex);
          in_force.roi_frames_left = settings.roi_frames;
        }
      }
      if (plans.plan.refined_ends > 0) locked([&] { ++counters.plans_refined; });
      if (config.observer) {
        NodeObservation seen;
        seen.frame = &job.frame;
        seen.geometry = &job.geometry;
        seen.saliency = &map;
        seen.plan = &plans.plan;
        seen.plan_target = plans.target;
        seen.attention_ms = plans.attention_ms;
        seen.planner_ms = plans.planner_ms;
        observe(seen);
      }
      locked([&] { ++counters.plans_computed; });

      const auto region_of = [&](const planner::PlanResult& p, std::uint64_t target) {
        auto roi = std::make_shared<protocol::RegionOfInterest>();
        roi->uniform_frame = frame_number;
        roi->target_frame = target;
        roi->plan_sequence = p.plan.sequence;
        roi->source = plans.user_band ? protocol::RoiSource::user : protocol::RoiSource::attention;
        roi->salient = p.salient;
        roi->regions = p.regions;
        return roi;
      };
      OutgoingPlans out;
      out.session = job.session;
      out.last_sample = job.last_sample_received;
      out.target = plans.target;
      out.roi = region_of(plans.plan, plans.target);
      out.plan = std::move(plans.plan.plan);
      if (plans.immediate) {
        out.immediate_target = plans.immediate_target;
        out.immediate_roi = region_of(*plans.immediate, plans.immediate_target);
        out.immediate = std::move(plans.immediate->plan);
      }
      asio::post(sensor_io.io(), [this, out = std::move(out)]() mutable { send_plans(out); });
      auto saliency = std::make_shared<const detail::Bytes>();
      {
        auto bytes = detail::encode_shared(protocol::Message{protocol::SaliencyMessage{map}});
        if (bytes) saliency = bytes;
      }
      std::shared_ptr<const detail::Bytes> input_bytes;
      if (input_changed) {
        protocol::InputInForce m;
        {
          std::lock_guard lock(mutex);
          m.state = in_force;
        }
        input_bytes = detail::encode_shared(protocol::Message{m});
      }
      asio::post(client_io.io(), [this, saliency, input_bytes, frame_number] {
        if (input_bytes) broadcast(0, input_bytes, false, 0);
        if (!saliency->empty())
          broadcast(protocol::kStreamSaliency, saliency, true, kSaliencyTag | frame_number);
      });
    }
  }

  // =============================================================== client thread

  void accept() {
    acceptor.async_accept([this](std::error_code ec, asio::ip::tcp::socket socket) {
      if (ec) {
        if (ec != asio::error::operation_aborted && !stopping) accept();
        return;
      }
      auto conn = std::make_shared<Connection>(std::move(socket));
      ClientSession& session = clients[conn.get()];
      session.conn = conn;
      protocol::NodeHello hello;
      hello.node_name = config.name;
      locked([&] {
        ++counters.clients_total;
        ++counters.clients_connected;
        hello.sensor_connected = status.connected;
        hello.scanner = sensor_scanner.value_or(ScannerConfig{});
      });
      conn->send(detail::encode_shared(protocol::Message{hello}));
      Connection* key = conn.get();
      Connection::Handlers handlers;
      handlers.on_message = [this, key](protocol::Message&& m) {
        on_client_message(key, std::move(m));
      };
      handlers.on_decode_error = [this, peer = conn->peer()](const protocol::DecodeError& e, bool) {
        locked([&] {
          ++counters.rejected_messages;
          counters.last_rejected = "client " + peer + ": " + e.reason;
        });
      };
      handlers.on_close = [this, key](const std::string&) { on_client_closed(key); };
      conn->start(std::move(handlers));
      accept();
    });
  }

  void on_client_closed(Connection* key) {
    auto it = clients.find(key);
    if (it == clients.end()) return;
    std::uint64_t discarded = 0;
    for (const std::uint64_t tag : it->second.conn->droppable_tags()) {
      if ((tag & kSaliencyTag) == 0) ++discarded;
    }
    const bool subscribed = it->second.subscribed;
    locked([&] {
      --counters.clients_connected;
      if (subscribed) --counters.clients_subscribed;
      counters.frames_discarded += discarded;
    });
    clients.erase(it);
  }

  void on_client_message(Connection* key, protocol::Message&& message) {
    auto it = clients.find(key);
    if (it == clients.end()) return;
    ClientSession& session = it->second;
    if (auto* sub = std::get_if<protocol::Subscribe>(&message)) {
      const bool first = !session.subscribed;
      session.subscribed = true;
      session.streams = sub->streams;
      session.name = sub->client_name;
      protocol::InputInForce m;
      locked([&] {
        m.state = in_force;
        if (first) ++counters.clients_subscribed;
      });
      session.conn->send(detail::encode_shared(protocol::Message{m}));
      return;
    }
    if (auto* input = std::get_if<protocol::UserInput>(&message)) {
      protocol::UserInputReply reply;
      reply.request_id = input->request_id;
      {
        std::lock_guard lock(mutex);
        const ScanGeometry g(sensor_scanner.value_or(ScannerConfig{}));
        if (!sensor_scanner && input->kind == protocol::UserInputKind::roi_band) {
          reply.reason = "no sensor connected yet: the field of view is unknown";
        } else {
          const SteeringDecision d = decide_steering(accepted_settings, startup, *input, g);
          reply.accepted = d.accepted;
          reply.reason = d.reason;
          if (d.accepted) {
            accepted_settings = d.settings;
            pending.emplace(d.settings, input->request_id);
          }
        }
        ++(reply.accepted ? counters.inputs_accepted : counters.inputs_refused);
      }
      session.conn->send(detail::encode_shared(protocol::Message{reply}));
      return;
    }
    locked([&] { ++counters.rejected_messages; });  // not a client's message
  }

  /// Sends to every subscribed client with `stream` (0: every subscribed client).
  void broadcast(std::uint8_t stream, const std::shared_ptr<const detail::Bytes>& bytes,
                 bool droppable, std::uint64_t tag) {
    if (!bytes) return;
    for (auto& [key, session] : clients) {
      if (!session.subscribed || (stream != 0 && (session.streams & stream) == 0)) continue;
      detail::Outgoing out;
      out.head = bytes;
      out.droppable = droppable;
      out.tag = tag;
      if (droppable) make_room(session);
      session.conn->send(std::move(out));
    }
  }

  /// Latest wins: drops the oldest queued droppable messages until one more fits.
  void make_room(ClientSession& session) {
    while (session.conn->queued_droppable() >= config.client_queue_frames) {
      const detail::Outgoing dropped = session.conn->drop_oldest_droppable();
      if (!dropped.head && !dropped.tail) break;
      if ((dropped.tag & kSaliencyTag) == 0) {
        ++session.dropped;
        locked([&] { ++counters.frames_dropped; });
      }
    }
  }

  void deliver_frame(const FrameItem& item) {
    std::shared_ptr<protocol::SharedRangeFrame> shared;
    for (auto& [key, session] : clients) {
      if (!session.subscribed || (session.streams & protocol::kStreamFrames) == 0) continue;
      if (!shared) {
        shared = std::make_shared<protocol::SharedRangeFrame>();
        protocol::RangeFrame m;
        m.frame = item.frame;
        m.input = item.input;
        if (!protocol::encode_range_frame_tail(m, *shared)) return;  // breaks a limit: not sent
      }
      make_room(session);
      detail::Outgoing out;
      out.tail = shared;
      out.prefix =
          protocol::range_frame_prefix(*shared, session.dropped, detail::steady_ns(item.ready));
      out.droppable = true;
      out.tag = item.frame.number;
      out.ready = item.ready;
      out.on_written = [this](const detail::Outgoing& o) {
        network_ms.record(detail::ms_between(o.ready, Clock::now()));
        locked([&] { ++counters.frames_delivered; });
      };
      locked([&] { ++counters.frames_offered; });
      session.conn->send(std::move(out));
    }
  }
};

FoveationNode::FoveationNode(const NodeConfig& config) : impl_(std::make_unique<Impl>(config)) {}

FoveationNode::~FoveationNode() { stop(); }

std::uint16_t FoveationNode::port() const noexcept {
  std::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

void FoveationNode::start() {
  if (impl_->started) return;
  impl_->started = true;
  const int p = impl_->config.realtime_priority;
  impl_->attention_thread = std::thread([this, p] {
    impl_->become_realtime(p);
    impl_->run_attention();
  });
  asio::post(impl_->client_io.io(), [this] { impl_->accept(); });
  asio::post(impl_->sensor_io.io(), [this] { impl_->connect(); });
  impl_->client_io.start([this, p] { impl_->become_realtime(p > 0 ? std::max(1, p - 1) : 0); });
  impl_->sensor_io.start([this, p] { impl_->become_realtime(p); });
}

void FoveationNode::stop() {
  if (!impl_ || impl_->stopping.exchange(true)) return;
  {
    std::lock_guard lock(impl_->queue_mutex);
    impl_->queue_closed = true;
  }
  impl_->queue_cv.notify_all();
  if (impl_->attention_thread.joinable()) impl_->attention_thread.join();
  if (impl_->started) {
    auto sensor_done = std::make_shared<std::promise<void>>();
    auto client_done = std::make_shared<std::promise<void>>();
    auto f1 = sensor_done->get_future();
    auto f2 = client_done->get_future();
    asio::post(impl_->sensor_io.io(), [this, sensor_done] {
      impl_->reconnect_timer.cancel();
      if (impl_->sensor_conn) impl_->sensor_conn->close("node stopping");
      sensor_done->set_value();
    });
    asio::post(impl_->client_io.io(), [this, client_done] {
      std::error_code ec;
      impl_->acceptor.close(ec);
      std::vector<std::shared_ptr<Connection>> conns;
      for (auto& [key, session] : impl_->clients) conns.push_back(session.conn);
      for (auto& c : conns) c->close("node stopping");
      client_done->set_value();
    });
    f1.wait_for(std::chrono::seconds(2));
    f2.wait_for(std::chrono::seconds(2));
  }
  impl_->sensor_io.stop();
  impl_->client_io.stop();
  impl_->cv.notify_all();
}

bool FoveationNode::wait_connected(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  impl_->cv.wait_for(lock, timeout, [this] {
    return impl_->status.connected || impl_->status.refused ||
           (impl_->status.connects == 0 && impl_->connect_failures > 0) || impl_->stopping;
  });
  return impl_->status.connected;
}

SensorLinkStatus FoveationNode::sensor_status() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

NodeStats FoveationNode::stats() const {
  NodeStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s = impl_->counters;
    s.sensor = impl_->status;
  }
  s.receiver_ms = impl_->receiver_ms.summary();
  s.attention_ms = impl_->attention_ms.summary();
  s.planner_ms = impl_->planner_ms.summary();
  s.control_cycle_ms = impl_->control_cycle_ms.summary();
  s.plan_latency_ms = impl_->plan_latency_ms.summary();
  s.plan_turnaround_ms = impl_->plan_turnaround_ms.summary();
  s.network_ms = impl_->network_ms.summary();
  return s;
}

std::string format_stats(const NodeStats& s) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "node: %llu frames (%llu uniform, %llu zoomed: %llu with plan, %llu fallback), %llu "
      "incomplete; plans %llu computed / %llu sent / %llu acked / %llu rejected / %llu for a "
      "lost link; deadline misses %llu (not sent %llu, late %llu, attention drops %llu); clients "
      "%llu now (%llu subscribed) / %llu total, frames "
      "%llu offered / %llu delivered / %llu dropped / %llu discarded; rejected messages %llu; "
      "sensor %s, %llu connects",
      static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.uniform_frames),
      static_cast<unsigned long long>(s.zoomed_frames),
      static_cast<unsigned long long>(s.zoomed_with_plan),
      static_cast<unsigned long long>(s.zoomed_fallback),
      static_cast<unsigned long long>(s.incomplete_frames),
      static_cast<unsigned long long>(s.plans_computed),
      static_cast<unsigned long long>(s.plans_sent), static_cast<unsigned long long>(s.plans_acked),
      static_cast<unsigned long long>(s.plans_rejected),
      static_cast<unsigned long long>(s.plans_not_sent_unlinked),
      static_cast<unsigned long long>(s.deadline_misses),
      static_cast<unsigned long long>(s.plans_not_sent_late),
      static_cast<unsigned long long>(s.plans_rejected_late),
      static_cast<unsigned long long>(s.attention_drops),
      static_cast<unsigned long long>(s.clients_connected),
      static_cast<unsigned long long>(s.clients_subscribed),
      static_cast<unsigned long long>(s.clients_total),
      static_cast<unsigned long long>(s.frames_offered),
      static_cast<unsigned long long>(s.frames_delivered),
      static_cast<unsigned long long>(s.frames_dropped),
      static_cast<unsigned long long>(s.frames_discarded),
      static_cast<unsigned long long>(s.rejected_messages),
      s.sensor.connected ? "connected" : "not connected",
      static_cast<unsigned long long>(s.sensor.connects));
  std::string lost;
  if (s.frames_lost > 0) lost = "; " + std::to_string(s.frames_lost) + " frames lost";
  if (s.clock_anomalies > 0) {
    lost +=
        "; " + std::to_string(s.clock_anomalies) + " batches with timestamps outside their slot";
  }
  if (s.immediate_on_time + s.immediate_fell_back + s.immediate_missed +
          s.immediate_unanswered > 0) {
    lost += "; immediate steering: " + std::to_string(s.immediate_on_time) + " on time / " +
            std::to_string(s.immediate_fell_back) + " fell back / " +
            std::to_string(s.immediate_missed) + " missed";
    if (s.immediate_unanswered > 0) {
      lost += " / " + std::to_string(s.immediate_unanswered) + " unanswered";
    }
  }
  if (!s.last_rejected.empty()) lost += "; last rejected: " + s.last_rejected;
  if (!s.realtime_error.empty()) lost += "; real-time scheduling refused: " + s.realtime_error;
  return std::string(buf) + lost + "\n  data receiver     " + format_summary(s.receiver_ms) +
         "\n  attention         " + format_summary(s.attention_ms) + "\n  planner           " +
         format_summary(s.planner_ms) + "\n  sensor control    " +
         format_summary(s.control_cycle_ms) + "\n  plan latency      " +
         format_summary(s.plan_latency_ms) + "\n  plan turnaround   " +
         format_summary(s.plan_turnaround_ms) + "\n  network interface " +
         format_summary(s.network_ms);
}

std::string to_json(const NodeStats& s) {
  using detail::summary_json;
  nlohmann::json j;
  j["frames"] = {{"total", s.frames},
                 {"uniform", s.uniform_frames},
                 {"zoomed", s.zoomed_frames},
                 {"zoomed_with_plan", s.zoomed_with_plan},
                 {"zoomed_fallback", s.zoomed_fallback},
                 {"incomplete", s.incomplete_frames},
                 {"missing_samples", s.missing_samples}};
  j["plans"] = {{"computed", s.plans_computed},
                {"sent", s.plans_sent},
                {"not_sent_unlinked", s.plans_not_sent_unlinked},
                {"refined", s.plans_refined},
                {"acked", s.plans_acked},
                {"rejected", s.plans_rejected}};
  j["deadline_misses"] = {{"total", s.deadline_misses},
                          {"not_sent_late", s.plans_not_sent_late},
                          {"rejected_late", s.plans_rejected_late},
                          {"attention_drops", s.attention_drops}};
  j["immediate"] = {{"on_time", s.immediate_on_time},
                    {"fell_back", s.immediate_fell_back},
                    {"missed", s.immediate_missed},
                    {"unanswered", s.immediate_unanswered}};
  j["clients"] = {{"connected", s.clients_connected},
                  {"subscribed", s.clients_subscribed},
                  {"total", s.clients_total},
                  {"frames_offered", s.frames_offered},
                  {"frames_delivered", s.frames_delivered},
                  {"frames_dropped", s.frames_dropped},
                  {"frames_discarded", s.frames_discarded},
                  {"inputs_accepted", s.inputs_accepted},
                  {"inputs_refused", s.inputs_refused}};
  j["sensor"] = {{"connected", s.sensor.connected},
                 {"connects", s.sensor_connects},
                 {"disconnects", s.sensor_disconnects},
                 {"last_error", s.sensor.last_error}};
  j["rejected_messages"] = s.rejected_messages;
  j["stray_samples"] = s.stray_samples;
  j["frames_lost"] = s.frames_lost;
  j["clock_anomalies"] = s.clock_anomalies;
  j["last_rejected"] = s.last_rejected;
  j["realtime"] = s.realtime;
  j["realtime_error"] = s.realtime_error;
  j["timing_ms"] = {{"data_receiver", summary_json(s.receiver_ms)},
                    {"attention", summary_json(s.attention_ms)},
                    {"planner", summary_json(s.planner_ms)},
                    {"sensor_control_cycle", summary_json(s.control_cycle_ms)},
                    {"plan_latency", summary_json(s.plan_latency_ms)},
                    {"plan_turnaround", summary_json(s.plan_turnaround_ms)},
                    {"network_interface", summary_json(s.network_ms)}};
  return j.dump(2);
}

}  // namespace fovea::runtime
