#pragma once
// `fovea sensor`: the simulated scanner as a network device (paper Section 6.2: "a sensor
// simulator running on an external computer").
//
// Pacing. Frame f's slot begins at wall time t0 + frame_start_s(f) / speed, where t0 is when
// the first controller was accepted (the sensor clock starts then; with
// wait_for_controller = false, at start()). At the slot's start the sensor picks the plan (see
// below) and scans the whole frame with sensor::SampleSource::scan; it then sends frame_start
// and one sample_batch per line, each at the wall time its line's last sample was measured
// (never earlier: lines leave as a real scanner's packets do), then frame_end. A scan that takes
// longer than the time to its first line's end delays the first lines, never their timestamps;
// the pacing catches up (lag is reported).
//
// Plans. A mirror_plan for zoomed frame T is accepted (plan_ack) when T is a zoomed slot that
// has not begun, no more than plan_horizon_frames ahead, and check_plan() accepts the plan;
// otherwise it is answered with plan_rejected (late, not_zoomed_slot, too_early,
// invalid_plan). A zoomed slot is scanned with the accepted plan for it with the highest
// sequence; with none, uniform (ScanInfo::plan_fallback) and counted as a deadline miss when it
// comes after the first slot the controller has had a plan accepted for (before it: a start-up
// fallback, no plan could exist yet).
//
// Control. One node controls the sensor at a time: the first connection to send
// controller_hello. A second gets controller_refused naming the controller and is closed. A
// connection that sends no controller_hello within hello_timeout_s is closed. Frames are
// streamed only while a controller is connected; without one the clock runs on and slots pass
// unscanned.
//
// Threads: one I/O thread (Asio: accept, read plans, write) and one scanner thread (pacing,
// scanning, encoding; niced by scanner_nice). Outgoing data waits in a queue bounded by
// max_send_queue_bytes; when a slow node lets it fill, whole messages are dropped and counted
// (the node sees missing samples). Thread safety: all public functions may be called from any
// thread.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "fovea/runtime/endpoint.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "fovea/runtime/stats.hpp"
#include "fovea/sensor/scanner.hpp"

namespace fovea::runtime {

struct SensorServerConfig {
  Endpoint listen{"127.0.0.1", 0};  ///< port 0: ephemeral (see SensorServer::port())
  std::string name = "fovea-sensor";
  double speed = 1.0;                      ///< sensor seconds per wall second, (0, 1000]
  std::optional<std::uint64_t> frames;     ///< stop after this many slots; default: the source's
                                           ///< length, endless for an endless source
  bool wait_for_controller = true;         ///< start the clock at the first controller
  double hello_timeout_s = 2.0;            ///< (0, 60]
  std::uint64_t plan_horizon_frames = 16;  ///< [1, 1000]
  std::size_t max_send_queue_bytes = 64u << 20;  ///< [1 MiB, 1 GiB]
  /// Niceness added to the scanner thread's (its ray casting must not delay the I/O threads on
  /// a shared machine), [0, 19]; 0 leaves its priority alone. A raised niceness starves the
  /// simulator on a machine busy with normal-priority work (it then lags its clock and catches
  /// up), so tests that share a loaded machine use 0.
  int scanner_nice = 10;
  /// SCHED_FIFO priority of the I/O thread (plans in, samples out), [0, kMaxRealtimePriority];
  /// 0: ordinary scheduling. The scanner thread (the simulator, standing in for hardware)
  /// keeps ordinary scheduling. When refused the sensor runs on and says why
  /// (SensorServerStats::realtime_error). fovea/runtime/scheduling.hpp.
  int realtime_priority = 0;
  /// Testing aid, 0 by default: every n-th sample_batch is not sent (a lossy link), [0, 1e6].
  std::uint32_t drop_every_nth_batch = 0;
  /// Testing aid, 0 by default: in every n-th sample_batch one payload byte is flipped after
  /// encoding (a corrupted packet: the node must resynchronise), [0, 1e6].
  std::uint32_t corrupt_every_nth_batch = 0;
  /// Throws ConfigError naming "sensor_server.<field>" and its allowed range.
  void validate() const;
};

struct SensorServerStats {
  std::uint64_t slots = 0;            ///< frame slots begun
  std::uint64_t frames_streamed = 0;  ///< scanned and sent to a controller
  std::uint64_t samples_sent = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t zoomed_with_plan = 0;   ///< zoomed slots scanned with a node's plan
  std::uint64_t deadline_misses = 0;    ///< zoomed slots without a plan after the first planned one
  std::uint64_t startup_fallbacks = 0;  ///< zoomed slots without a plan before it
  std::uint64_t plans_received = 0;
  std::uint64_t plans_accepted = 0;
  std::uint64_t plans_late = 0;      ///< rejected because their slot had begun
  std::uint64_t plans_rejected = 0;  ///< all rejections, late ones included
  std::uint64_t controllers_accepted = 0;
  std::uint64_t controllers_refused = 0;
  std::uint64_t rejected_messages = 0;       ///< undecodable input from nodes
  std::uint64_t dropped_messages = 0;        ///< outgoing messages dropped (queue full)
  std::uint64_t dropped_batches_test = 0;    ///< batches left out by drop_every_nth_batch
  std::uint64_t corrupted_batches_test = 0;  ///< batches corrupted by corrupt_every_nth_batch
  double max_lag_ms = 0.0;                   ///< worst delay of a line behind its wall time
  double elapsed_s = 0.0;           ///< wall time from the clock's start to the last frame_end
  DurationSummary scan_ms;          ///< simulator time per frame (not the paper's loop)
  DurationSummary plan_latency_ms;  ///< last sample of the source uniform frame sent ->
                                    ///< plan received (one clock: the sensor's)
  bool finished = false;            ///< every slot of `frames` has been streamed
  bool realtime = false;            ///< the I/O thread got SCHED_FIFO (realtime_priority > 0)
  std::string realtime_error;       ///< why it did not ("" when granted or not asked for)
};

class SensorServer {
 public:
  /// Binds the listener (throws std::runtime_error naming the address when it cannot:
  /// a bad address, a port in use) and validates the config (ConfigError). Does not start.
  SensorServer(std::unique_ptr<sensor::SampleSource> source, const SensorServerConfig& config);
  ~SensorServer();  ///< stops
  SensorServer(const SensorServer&) = delete;
  SensorServer& operator=(const SensorServer&) = delete;

  /// The bound port (the ephemeral one when config.listen.port was 0).
  std::uint16_t port() const noexcept;
  const ScanGeometry& geometry() const noexcept;
  /// Starts the I/O and scanner threads.
  void start();
  /// Stops streaming, closes every connection and joins the threads. Idempotent.
  void stop();
  /// Waits until every slot has been streamed (false on timeout; true at once after stop()).
  bool wait_finished(std::chrono::milliseconds timeout);
  SensorServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-paragraph and JSON renderings of the stats (keys: docs/protocol.md, "Statistics").
std::string format_stats(const SensorServerStats& stats);
std::string to_json(const SensorServerStats& stats);

}  // namespace fovea::runtime
