#pragma once
// The node's sensor link: the TCP connection to `fovea sensor` and the receiver thread (an Asio
// I/O thread) that runs it. It connects (again after the sensor goes away, with backoff),
// answers sensor_hello, assembles frames (receiver::FrameAssembler; a frame cut short is
// finished, flagged incomplete and passed on), hands every frame to the client hub and the
// uniform ones to the attention worker, and sends the plans: each judged against its deadline
// from the estimated sensor clock, the immediate candidate counted on time, fell back or
// missed by the sensor's answer.
// post_plans() may be called from any thread; everything else runs on the receiver thread.

#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "fovea/receiver/receiver.hpp"
#include "link/connection.hpp"
#include "link/io_thread.hpp"
#include "node/attention_worker.hpp"
#include "node/client_hub.hpp"
#include "node/node_state.hpp"

namespace fovea::runtime::detail {

class SensorLink {
 public:
  SensorLink(NodeShared& shared, AttentionWorker& attention, ClientHub& clients);

  /// Starts the receiver thread at `priority` (0: ordinary) and the first connection attempt.
  void start(int priority);
  /// Stops reconnecting and closes the link on the receiver thread; the future is ready after.
  std::future<void> shut_down();
  /// Stops and joins the receiver thread.
  void stop();
  /// The plans of one uniform frame, judged and sent on the receiver thread.
  void post_plans(OutgoingPlans&& plans);

 private:
  void connect();
  void connect_failed(const std::string& why);
  void schedule_reconnect();
  void connected(asio::ip::tcp::socket socket);
  void on_sensor_closed(const std::string& why);
  void on_sensor_message(protocol::Message&& message);
  void on_hello(const protocol::SensorHello& hello);
  void on_frame_start(const protocol::FrameStart& m, Clock::time_point t0);
  void on_batch(const protocol::SampleBatch& m, Clock::time_point t0);
  void finish_frame();
  /// The sensor's pace in sensor seconds per wall second over the last few frames.
  double sensor_pace() const;
  /// Wall time left before the first line of sensor frame `target`.
  double remaining_ms(std::uint64_t target, Clock::time_point now) const;
  /// The deadline test of each plan, then it goes out (or not).
  void send_plans(OutgoingPlans& out);

  NodeShared& shared_;
  AttentionWorker& attention_;
  ClientHub& clients_;
  IoThread io_;
  asio::steady_timer reconnect_timer_;
  std::shared_ptr<Connection> conn_;
  std::optional<ScanGeometry> geometry_;
  std::optional<receiver::FrameAssembler> assembler_;
  double speed_ = 1.0;
  bool frame_open_ = false;
  std::uint64_t open_frame_ = 0;
  double open_receiver_ms_ = 0.0;
  bool have_sample_clock_ = false;
  double last_sample_time_s_ = 0.0;
  Clock::time_point last_sample_received_{};
  /// (newest sample time, its arrival) at the end of each of the last few frames: the sensor's
  /// observed pace (see sensor_pace()).
  std::deque<std::pair<double, Clock::time_point>> pace_points_;
  bool any_plan_sent_ = false;
  Clock::time_point last_plan_sent_{};
  double backoff_s_;
  std::uint64_t session_ = 0;  ///< incremented per connection
  std::optional<Frame> last_zoomed_;  ///< zoom refinement: goes with the next uniform frame's job
  std::set<std::uint64_t> immediate_sequences_;  ///< this session's immediate plans, unanswered
  bool session_streaming_ = false;  ///< a frame_start arrived in this session
  /// The newest frame started, over every session (gaps across a reconnection count as lost).
  std::optional<std::uint64_t> last_frame_started_;
};

}  // namespace fovea::runtime::detail
