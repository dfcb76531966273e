// Issue 21's numbers: the cost per frame of serialising and publishing the fovea topics to
// Foxglove (foxglove::Publisher on a foxglove::Server: PointCloud2 CDR, RawImage / SceneUpdate /
// FrameTransform JSON, then the copy handed to the I/O thread), with 0, 1 and 4 clients
// connected over loopback and subscribed to every channel, each reading as fast as it can on
// its own thread. Median and p99 over all iterations are reported as counters (ms), of the
// wall time and of the publishing thread's CPU time.
// Frames: 40 steps of scene 2 (robot-crossing-moving: odometry, so /tf is published too).
//   build/benchmarks/bench_foxglove --benchmark_min_time=3

#include <benchmark/benchmark.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include <time.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "fovea/foxglove/publisher.hpp"
#include "fovea/foxglove/server.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/ros/frame_publisher.hpp"

namespace {

using namespace fovea;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

/// This thread's CPU time, ms: on a loaded machine the wall time also counts waiting for a core.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

const std::vector<loop::StepResult>& steps() {
  static const std::vector<loop::StepResult> s = [] {
    cv::setNumThreads(1);
    const loop::SourceSpec spec = loop::resolve_source("2");
    loop::FoveationLoop fl(loop::make_source(spec), loop::LoopConfig{});
    std::vector<loop::StepResult> out;
    for (int i = 0; i < 40; ++i) {
      out.push_back(fl.step());
      out.back().frame = deep_copy(out.back().frame);
    }
    return out;
  }();
  return s;
}

/// A client on its own thread: subscribes to every channel, then reads until the server closes.
class ReadingClient {
 public:
  explicit ReadingClient(int port) {
    thread_ = std::thread([this, port] {
      try {
        asio::io_context ioc;
        websocket::stream<beast::tcp_stream> ws(ioc);
        beast::get_lowest_layer(ws).connect(
            {asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
        ws.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
          req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1");
        }));
        ws.handshake("127.0.0.1:" + std::to_string(port), "/");
        beast::flat_buffer b;
        std::uint32_t sub = 1;
        for (;;) {
          ws.read(b);
          if (ws.got_text()) {
            const auto j = nlohmann::json::parse(beast::buffers_to_string(b.data()));
            if (j["op"] == "advertise") {
              nlohmann::json s = {{"op", "subscribe"}, {"subscriptions", nlohmann::json::array()}};
              for (const auto& c : j["channels"]) {
                s["subscriptions"].push_back({{"id", sub++}, {"channelId", c["id"]}});
              }
              ws.text(true);
              ws.write(asio::buffer(s.dump()));
              subscribed_ = true;
            }
          } else {
            ++messages_;
          }
          b.consume(b.size());
        }
      } catch (const std::exception&) {
        // the server closed: done
      }
    });
  }
  ~ReadingClient() { thread_.join(); }
  bool subscribed() const { return subscribed_; }
  std::uint64_t messages() const { return messages_; }

 private:
  std::atomic<bool> subscribed_{false};
  std::atomic<std::uint64_t> messages_{0};
  std::thread thread_;
};

void BM_FoxglovePublish(benchmark::State& state) {
  const auto& s = steps();
  const int clients = static_cast<int>(state.range(0));
  std::vector<double> ms, cpu_ms;
  std::uint64_t received = 0;
  foxglove::ServerStats stats;
  {
    foxglove::ServerConfig config;
    config.port = 0;
    auto server = std::make_unique<foxglove::Server>(config);
    foxglove::Publisher publisher(*server, {},
                                  [&](ros::ChannelId id) { return server->has_subscribers(id); });
    std::vector<std::unique_ptr<ReadingClient>> readers;
    for (int i = 0; i < clients; ++i) readers.push_back(std::make_unique<ReadingClient>(server->port()));
    for (int i = 0; i < 500 && !std::all_of(readers.begin(), readers.end(),
                                            [](const auto& r) { return r->subscribed(); });
         ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the subscriptions land
    const ScanGeometry geometry = loop::make_source(loop::resolve_source("2"))->geometry();
    std::size_t i = 0;
    for (auto _ : state) {
      const loop::StepResult& step = s[i++ % s.size()];
      const ros::FrameEvent event{&step.frame, &geometry,
                                  step.saliency ? &*step.saliency : nullptr,
                                  step.plan ? &*step.plan : nullptr, step.plan_target.value_or(0)};
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      publisher.publish(event, ros::wall_time_ns());
      cpu_ms.push_back(thread_cpu_ms() - c0);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                       .count());
    }
    stats = server->stats();
    server.reset();  // closes the clients
    for (const auto& r : readers) received += r->messages();
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  const auto p99 = [](const std::vector<double>& v) { return v[std::min(v.size() - 1, v.size() * 99 / 100)]; };
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = p99(ms);
  state.counters["cpu_median_ms"] = cpu_ms[cpu_ms.size() / 2];
  state.counters["cpu_p99_ms"] = p99(cpu_ms);
  state.counters["received_per_frame"] = static_cast<double>(received) / ms.size();
  state.counters["dropped_slow_client"] = static_cast<double>(stats.dropped_slow_client);
  state.counters["dropped_pending"] = static_cast<double>(stats.dropped_pending);
}
BENCHMARK(BM_FoxglovePublish)->Arg(0)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
