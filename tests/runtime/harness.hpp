#pragma once
// The three engines in one process on ephemeral loopback ports, for the runtime tests.
//
// Robust under load by construction (CI runs the suite on 2 cores next to other test binaries):
// - nothing waits a fixed time for something to happen: every wait is on a condition, bounded by
//   a generous timeout that only a failure reaches;
// - queues that a test expects never to overflow are sized to hold the whole run;
// - timing is never asserted: deadline misses are counted, and their accounting is checked slot
//   by slot on both sides (audit_plans); how often deadlines are met is the benchmark's
//   business (benchmarks/runtime.sh). The one timing-dependent check left, that the loop closes
//   at all, asks for half the plans with a budget of two simulator scans each (the simulator,
//   at its normal priority here, is the slowest stage by far, so that budget scales with load;
//   under ThreadSanitizer it is not, and the sensor's pace is capped: kMaxTestSpeed).

#include <gtest/gtest.h>

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/loop/foveation_step.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/planner/planner.hpp"
#include "fovea/protocol/codec.hpp"
#include "fovea/runtime/client.hpp"
#include "fovea/runtime/node.hpp"
#include "fovea/runtime/sensor_server.hpp"

namespace fovea::runtime::test {

namespace asio = boost::asio;

using namespace std::chrono_literals;

/// The paper's static scene 0, as the sensor streams it.
inline std::unique_ptr<sensor::SampleSource> scene_source() {
  return loop::make_source(loop::resolve_source("0"));
}

/// The sensor's fastest pace in this build. Under ThreadSanitizer the node's stages run 50-100x
/// slower than in Release (attention 17-30 ms, the receiver 15-28 ms a frame) while the
/// simulator, built without instrumentation, scans a frame in ~50 ms on a shared 2-core machine.
/// At speed 4 (10 ms slots) the sensor then lags and scans back to back, and the node's work
/// competes with it for the same cores: two scans no longer cover a plan's way (CI saw 6 of 32
/// plans on time where Release gets them all). At 0.5 (80 ms slots) the sensor idles between
/// scans and the budget is 160 ms of wall time, as long as the lagging run took anyway.
#if defined(__SANITIZE_THREAD__)
#define FOVEA_TEST_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define FOVEA_TEST_UNDER_TSAN 1
#endif
#endif
#if defined(FOVEA_TEST_UNDER_TSAN)
inline constexpr double kMaxTestSpeed = 0.5;
#else
inline constexpr double kMaxTestSpeed = 1000.0;
#endif

/// A sensor of `frames` slots at `speed`, capped at kMaxTestSpeed.
inline SensorServerConfig sensor_config(double speed, std::uint64_t frames) {
  SensorServerConfig c;
  c.speed = std::min(speed, kMaxTestSpeed);
  c.frames = frames;
  // The simulator needs ~12 ms of CPU per frame of scene 0: at speed 4 (10 ms slots) it is the
  // bottleneck, and niced it would crawl behind other tests' normal-priority work.
  c.scanner_nice = 0;
  return c;
}

inline NodeConfig node_config(std::uint16_t sensor_port) {
  NodeConfig c;
  c.sensor = {"127.0.0.1", sensor_port};
  c.client_queue_frames = 64;
  c.plan_margin_ms = 0.5;
  c.reconnect_initial_s = 0.02;
  c.reconnect_max_s = 0.2;
  return c;
}

inline ClientConfig client_config(std::uint16_t node_port) {
  ClientConfig c;
  c.node = {"127.0.0.1", node_port};
  return c;
}

/// Polls `predicate` every 5 ms until true or `timeout`; returns its last value. The default
/// timeout is far beyond what any condition needs on a loaded machine: only a failure waits it.
template <class F>
bool eventually(F&& predicate, std::chrono::milliseconds timeout = 20000ms) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (predicate()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return predicate();
}

/// Messages a client received, in order (copied on the client's thread).
template <class T>
struct Log {
  std::mutex mutex;
  std::vector<T> items;
  std::function<void(const T&)> callback() {
    return [this](const T& item) {
      std::lock_guard lock(mutex);
      items.push_back(item);
    };
  }
  std::vector<T> snapshot() {
    std::lock_guard lock(mutex);
    return items;
  }
  std::size_t size() {
    std::lock_guard lock(mutex);
    return items.size();
  }
};
using FrameLog = Log<protocol::RangeFrame>;
using RegionLog = Log<protocol::RegionOfInterest>;

/// A client config that logs frames and regions of interest.
inline ClientConfig logging_client_config(std::uint16_t node_port, FrameLog& frames,
                                          RegionLog& regions) {
  ClientConfig c = client_config(node_port);
  c.on_frame = frames.callback();
  c.on_region = regions.callback();
  return c;
}

/// True once the node has finished with everything a sensor of `frames` slots sent: every frame
/// assembled and offered to the clients, attention done with every uniform frame, every plan
/// sent answered by the sensor.
inline bool node_settled(const NodeStats& s, std::uint64_t frames) {
  return s.frames == frames && s.uniform_frames == (frames + 1) / 2 &&
         s.plans_computed + s.attention_drops == s.uniform_frames &&
         s.plans_sent + s.plans_not_sent_late + s.plans_not_sent_unlinked == s.plans_computed &&
         s.plans_acked + s.plans_rejected == s.plans_sent;
}

/// Slot-by-slot audit of one sensor session of `frames` slots (pipeline depth 1: the plan from
/// uniform frame u steers zoomed frame u + 3), from the frames and regions of interest of a client
/// that received every frame, against the node's and the sensor's books. Checks that:
///   - every zoomed frame scanned with a plan was scanned with the plan the node made for it,
///     line by line, and that plan is what attention and the planner make when replayed on the
///     uniform frames the node's attention processed (those with a region of interest);
///   - every zoomed frame scanned uniform is one no plan could exist for (frame 1), or one whose
///     plan missed its deadline: dropped before attention, not sent (would be late), or sent and
///     rejected late by the sensor;
///   - the node's misses by cause and the sensor's misses and start-up fallbacks count exactly
///     those slots (the node also counts misses for targets beyond the last slot).
/// Returns the number of zoomed frames scanned with the node's plan.
inline std::uint64_t audit_plans(const std::vector<protocol::RangeFrame>& log,
                                 const std::vector<protocol::RegionOfInterest>& regions,
                                 const NodeStats& ns, const SensorServerStats& ss,
                                 const NodeConfig& nc, const ScanGeometry& geometry,
                                 std::uint64_t frames) {
  EXPECT_EQ(nc.loop.pipeline_depth, 1);
  EXPECT_EQ(log.size(), frames) << "the audit needs every frame";
  if (log.size() != frames) return 0;
  std::map<std::uint64_t, protocol::RegionOfInterest> by_target;
  std::map<std::uint64_t, std::uint64_t> target_of_uniform;
  std::uint64_t not_sent = 0;
  for (std::size_t i = 0; i < regions.size(); ++i) {
    const auto& r = regions[i];
    EXPECT_EQ(r.plan_sequence, i + 1) << "plans are numbered in the order they are made";
    EXPECT_EQ(r.uniform_frame % 2, 0u);
    EXPECT_EQ(r.target_frame, r.uniform_frame + 3);
    EXPECT_TRUE(by_target.emplace(r.target_frame, r).second) << "two plans for one slot";
    target_of_uniform[r.uniform_frame] = r.target_frame;
    if (!r.plan_sent) ++not_sent;
  }
  EXPECT_EQ(regions.size(), ns.plans_computed);
  EXPECT_EQ(ns.plans_not_sent_unlinked, 0u) << "one session: every plan had a live link";
  EXPECT_EQ(not_sent, ns.plans_not_sent_late);

  // The node's foveation step, replayed: each planned uniform frame's zoomed predecessor
  // measured, then the uniform frame itself planned from.
  loop::FoveationStep step(nc.loop);
  SaliencyMap map;
  std::uint64_t replayed_refined = 0;
  std::map<std::uint64_t, MirrorPlan> expected;  // zoomed frame -> the replayed plan
  std::uint64_t dropped_before_attention = 0, missed_beyond_end = 0, missed_in_run = 0;
  std::uint64_t with_plan = 0, sent_but_fallback = 0, fallback_frames = 0;
  std::optional<std::uint64_t> first_with_plan;
  std::vector<std::uint64_t> fallback_numbers;
  for (std::uint64_t n = 0; n < frames; ++n) {
    const protocol::RangeFrame& m = log[n];
    const Frame& f = m.frame;
    EXPECT_EQ(f.number, n) << "frames arrive in order, none missing";
    EXPECT_EQ(f.kind, kind_of_frame(n));
    EXPECT_EQ(f.height(), geometry.lines_per_frame());
    if (f.kind == FrameKind::uniform) {
      const auto r = target_of_uniform.find(n);
      if (r == target_of_uniform.end()) {
        ++dropped_before_attention;
        if (n + 3 >= frames) ++missed_beyond_end;
        continue;
      }
      const protocol::RegionOfInterest& roi = by_target.at(r->second);
      if (n > 0) step.observe_zoomed(log[n - 1].frame);
      const loop::StepPlans plans = step.plan_uniform(f, geometry, map);
      const planner::PlanResult& replayed = plans.plan;
      EXPECT_EQ(plans.target, r->second) << "uniform frame " << n;
      EXPECT_EQ(replayed.plan.sequence, roi.plan_sequence) << "uniform frame " << n;
      if (replayed.refined_ends > 0) ++replayed_refined;
      EXPECT_EQ(roi.salient, replayed.salient) << "uniform frame " << n;
      EXPECT_EQ(roi.regions.size(), replayed.regions.size()) << "uniform frame " << n;
      expected[r->second] = replayed.plan;
      if (!roi.plan_sent && r->second >= frames) ++missed_beyond_end;
      continue;
    }
    if (f.plan_fallback) {
      ++fallback_frames;
      fallback_numbers.push_back(n);
      if (n < 3) continue;  // no uniform frame before it could steer it: start-up
      ++missed_in_run;
      const auto r = by_target.find(n);
      if (r != by_target.end() && r->second.plan_sent) ++sent_but_fallback;  // rejected late
      continue;
    }
    ++with_plan;
    if (!first_with_plan) first_with_plan = n;
    const auto r = by_target.find(n);
    const auto e = expected.find(n);
    if (r == by_target.end() || e == expected.end()) {
      ADD_FAILURE() << "zoomed frame " << n << " scanned with a plan the node never made";
      continue;
    }
    EXPECT_TRUE(r->second.plan_sent) << "zoomed frame " << n;
    EXPECT_EQ(f.plan.sequence, r->second.plan_sequence) << "zoomed frame " << n;
    EXPECT_EQ(f.plan.source_uniform_frame, static_cast<std::int64_t>(n) - 3);
    if (f.plan.elevation_rad.size() != e->second.elevation_rad.size() ||
        f.row_elevation_rad.size() != e->second.elevation_rad.size()) {
      ADD_FAILURE() << "zoomed frame " << n << ": " << f.plan.elevation_rad.size() << " lines, "
                    << e->second.elevation_rad.size() << " planned";
      continue;
    }
    for (std::size_t l = 0; l < f.plan.elevation_rad.size(); ++l) {
      EXPECT_NEAR(f.plan.elevation_rad[l], e->second.elevation_rad[l], 1e-12);
      EXPECT_NEAR(f.row_elevation_rad[l], e->second.elevation_rad[l], 1e-6);
    }
  }
  EXPECT_EQ(ns.plans_refined, replayed_refined);
  // Node: misses by cause, for the slots of this run and beyond it.
  EXPECT_EQ(ns.attention_drops, dropped_before_attention);
  EXPECT_EQ(ns.plans_rejected_late, sent_but_fallback);
  EXPECT_EQ(ns.deadline_misses,
            ns.plans_not_sent_late + ns.plans_rejected_late + ns.attention_drops);
  EXPECT_EQ(ns.deadline_misses, missed_in_run + missed_beyond_end);
  EXPECT_EQ(ns.zoomed_with_plan, with_plan);
  EXPECT_EQ(ns.zoomed_fallback, fallback_frames);
  // Sensor: the same slots. Slots before the first one scanned with a plan count as start-up
  // fallbacks there (the sensor cannot tell a late first plan from none), later ones as misses.
  std::uint64_t before_first = 0, after_first = 0;
  for (const std::uint64_t n : fallback_numbers) {
    ++(first_with_plan && n > *first_with_plan ? after_first : before_first);
  }
  EXPECT_EQ(ss.zoomed_with_plan, with_plan);
  EXPECT_EQ(ss.plans_late, sent_but_fallback);
  EXPECT_EQ(ss.plans_rejected, ss.plans_late) << "a plan was refused for another reason";
  EXPECT_EQ(ss.deadline_misses, after_first);
  EXPECT_EQ(ss.startup_fallbacks, before_first);
  EXPECT_EQ(ss.zoomed_with_plan + ss.deadline_misses + ss.startup_fallbacks, frames / 2);
  return with_plan;
}

/// Raw loopback socket (a misbehaving peer). Every read is bounded in time.
struct RawPeer {
  asio::io_context io;
  asio::ip::tcp::socket socket{io};
  RawPeer() = default;
  explicit RawPeer(std::uint16_t port) {
    socket.connect({asio::ip::make_address("127.0.0.1"), port});
  }
  void send(const std::vector<std::uint8_t>& bytes) { asio::write(socket, asio::buffer(bytes)); }
  void send(const protocol::Message& message) { send(protocol::encode(message)); }

  /// Runs the pending operation until it completes or `timeout` passes (then cancels it).
  bool run(const bool& done, std::chrono::milliseconds timeout) {
    io.restart();
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done && std::chrono::steady_clock::now() < end) io.run_one_for(10ms);
    if (!done) {
      boost::system::error_code ec;
      socket.cancel(ec);
      io.restart();
      io.run_for(1s);  // lets the cancelled handler finish
    }
    return done;
  }

  /// Reads exactly `n` bytes; false on timeout or error.
  bool read_exactly(std::size_t n, std::chrono::milliseconds timeout = 20000ms) {
    std::vector<std::uint8_t> buffer(n);
    bool done = false;
    boost::system::error_code result;
    asio::async_read(socket, asio::buffer(buffer), [&](boost::system::error_code ec, std::size_t) {
      result = ec;
      done = true;
    });
    return run(done, timeout) && !result;
  }

  /// Reads until the peer closes; returns what ended it (eof, reset) or timed_out.
  boost::system::error_code read_until_closed(std::chrono::milliseconds timeout = 20000ms) {
    std::vector<std::uint8_t> sink(1 << 16);
    bool done = false;
    boost::system::error_code result;
    std::function<void()> next = [&] {
      socket.async_read_some(asio::buffer(sink), [&](boost::system::error_code ec, std::size_t) {
        if (ec) {
          result = ec;
          done = true;
        } else {
          next();
        }
      });
    };
    next();
    if (!run(done, timeout)) return asio::error::timed_out;
    return result;
  }

  /// Reads the next message (skipping none); nullopt on timeout, error or a decode error.
  std::optional<protocol::Message> read_message(std::chrono::milliseconds timeout = 20000ms) {
    for (;;) {
      auto event = decoder.next();
      using Kind = protocol::StreamDecoder::Event::Kind;
      if (event.kind == Kind::message) return std::move(event.message);
      if (event.kind != Kind::need_more) return std::nullopt;
      std::array<std::uint8_t, 4096> chunk{};
      bool done = false;
      boost::system::error_code result;
      std::size_t got = 0;
      socket.async_read_some(asio::buffer(chunk), [&](boost::system::error_code ec, std::size_t n) {
        result = ec;
        got = n;
        done = true;
      });
      if (!run(done, timeout) || result) return std::nullopt;
      decoder.feed(std::span<const std::uint8_t>(chunk.data(), got));
    }
  }

  protocol::StreamDecoder decoder;
};

/// A listening socket for a hand-written sensor (RawPeer once accepted).
struct RawListener {
  RawPeer peer;
  asio::ip::tcp::acceptor acceptor{peer.io,
                                   {asio::ip::make_address("127.0.0.1"), std::uint16_t{0}}};
  std::uint16_t port() const { return acceptor.local_endpoint().port(); }
  bool accept(std::chrono::milliseconds timeout = 20000ms) {
    bool done = false;
    boost::system::error_code result;
    acceptor.async_accept(peer.socket, [&](boost::system::error_code ec) {
      result = ec;
      done = true;
    });
    peer.io.restart();
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done && std::chrono::steady_clock::now() < end) peer.io.run_one_for(10ms);
    if (!done) {
      boost::system::error_code ec;
      acceptor.cancel(ec);
      peer.io.restart();
      peer.io.run_for(1s);
    }
    return done && !result;
  }
};

}  // namespace fovea::runtime::test
