// MCAP recording throughput (docs/mcap.md): the frame events of 40 sensor frames of scene 0
// (20 uniform with saliency and plan, 20 zoomed) encoded by ros::FramePublisher and written by
// mcap::McapWriter, per compression. One iteration writes all 40 frames into a fresh file and
// closes it (the writer thread drained), so the time includes encoding, compression and disk.
// Counters: frames_per_s, raw_MB_per_s (message bytes before chunking), file_MB_per_min and
// raw_MB_per_min at the sensor's 25 Hz, compression ratio.
#include <filesystem>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/mcap/writer.hpp"
#include "fovea/ros/frame_publisher.hpp"

namespace fovea {
namespace {

struct Steps {
  ScanGeometry geometry;
  std::vector<loop::StepResult> steps;
};

const Steps& steps() {
  static const Steps s = [] {
    const loop::SourceSpec spec = loop::resolve_source("0");
    loop::FoveationLoop fl(loop::make_source(spec), loop::LoopConfig{});
    Steps out{fl.geometry(), {}};
    for (int f = 0; f < 40; ++f) {
      loop::StepResult r = fl.step();
      r.frame = deep_copy(r.frame);
      out.steps.push_back(std::move(r));
    }
    return out;
  }();
  return s;
}

void publish_all(ros::FramePublisher& pub, const Steps& s) {
  std::uint64_t t = 1;
  for (const loop::StepResult& r : s.steps) {
    pub.publish({&r.frame, &s.geometry, r.saliency ? &*r.saliency : nullptr,
                 r.plan ? &*r.plan : nullptr, r.plan_target.value_or(0)},
                t++);
  }
}

struct CountingSink : ros::ChannelSink {
  std::uint64_t bytes = 0;
  ros::ChannelId advertise(const ros::Channel&) override { return 0; }
  void publish(ros::ChannelId, std::uint64_t, std::uint64_t,
               std::span<const std::uint8_t> d) override {
    bytes += d.size();
  }
};

void BM_Record(benchmark::State& state) {
  const auto compression = static_cast<mcap::Compression>(state.range(0));
  const Steps& s = steps();
  CountingSink raw;
  {
    ros::FramePublisher pub(raw, {});
    publish_all(pub, s);
  }
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("fovea_bench_" + std::to_string(::getpid()) + ".mcap");
  std::uint64_t file_bytes = 0;
  for (auto _ : state) {
    mcap::WriterConfig config;
    config.compression = compression;
    mcap::McapWriter writer(path, config);
    ros::FramePublisher pub(writer, {});
    publish_all(pub, s);
    writer.close();
    file_bytes = writer.stats().bytes;
    if (writer.stats().dropped != 0) state.SkipWithError("the writer dropped messages");
  }
  std::filesystem::remove(path);
  const double frames = static_cast<double>(s.steps.size());
  const double per_min = 25.0 * 60.0 / frames;  // the sensor's frame rate
  state.counters["frames_per_s"] =
      benchmark::Counter(frames * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["raw_MB_per_s"] = benchmark::Counter(
      raw.bytes / 1e6 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["raw_MB_per_min"] = raw.bytes / 1e6 * per_min;
  state.counters["file_MB_per_min"] = file_bytes / 1e6 * per_min;
  state.counters["ratio"] = static_cast<double>(raw.bytes) / static_cast<double>(file_bytes);
  state.SetLabel(mcap::to_string(compression)[0] ? mcap::to_string(compression) : "none");
}
BENCHMARK(BM_Record)
    ->ArgName("compression")
    ->Arg(static_cast<int>(mcap::Compression::none))
    ->Arg(static_cast<int>(mcap::Compression::zstd))
    ->Arg(static_cast<int>(mcap::Compression::lz4))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Encoding alone (FramePublisher into a sink that only counts): the cost on the publishing
/// thread per frame.
void BM_EncodeFrameEvents(benchmark::State& state) {
  const Steps& s = steps();
  CountingSink sink;
  ros::FramePublisher pub(sink, {});
  for (auto _ : state) publish_all(pub, s);
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(s.steps.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeFrameEvents)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fovea

BENCHMARK_MAIN();
