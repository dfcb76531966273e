// The benchmarks: receiver, attention (heuristics on / off) at three sizes, planner, the
// in-process loop with and without ray casting, and OpenCV's subtractors on the same frames.
// Single thread (cv::setNumThreads(1)). Run in a Release build, e.g.
//   build/benchmarks/bench_fovea --benchmark_repetitions=5 --benchmark_report_aggregates_only
// Frames: scene 0 (robot-crossing) recorded once by the shipped loop; docs/benchmarks.md.

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/attention/model_warp.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/peers/peers.hpp"
#include "fovea/peers/workload.hpp"
#include "fovea/protocol/codec.hpp"

namespace {

using namespace fovea;

struct Size {
  int width;
  int height;
};
constexpr Size kSizes[] = {{450, 80}, {366, 254}, {1200, 834}};

const peers::SceneRecording& recording() {
  static const peers::SceneRecording r = [] {
    cv::setNumThreads(1);
    return peers::record_scene("0", loop::LoopConfig{});
  }();
  return r;
}

/// Scene 2's uniform frames (robot-crossing-moving: the sensor on a moving base, odometry).
const std::vector<Frame>& moving_frames() {
  static const std::vector<Frame> frames = [] {
    cv::setNumThreads(1);
    return peers::record_scene("2", loop::LoopConfig{}).uniform;
  }();
  return frames;
}

/// street-traffic's uniform frames (a car-mounted sensor at 8 m/s, 10 Hz, odometry).
const std::vector<Frame>& street_frames() {
  static const std::vector<Frame> frames = [] {
    cv::setNumThreads(1);
    return peers::record_scene("street-traffic", loop::LoopConfig{}).uniform;
  }();
  return frames;
}

/// Scene 0's uniform frames at size index s (0: as received).
const std::vector<Frame>& frames(int s) {
  static std::vector<Frame> cache[3];
  if (cache[s].empty()) {
    for (const Frame& f : recording().uniform) {
      cache[s].push_back(s == 0 ? f : peers::upscale_frame(f, kSizes[s].width, kSizes[s].height));
    }
  }
  return cache[s];
}

/// Ping-pong order over n frames (0 .. n-1 .. 1 ..): the motion reverses at the ends instead
/// of jumping, so a stateful model sees a continuous sequence for ever.
std::size_t ping_pong(std::size_t i, std::size_t n) {
  const std::size_t period = 2 * (n - 1);
  const std::size_t k = i % period;
  return k < n ? k : period - k;
}

void per_pixel_counters(benchmark::State& state, const Frame& f) {
  const double px = static_cast<double>(f.range_m.total());
  state.counters["px"] = px;
  state.counters["s_per_px"] = benchmark::Counter(
      px, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

/// Times `a` (anything with process_into) in the steady state: one pass over `fs` first, then
/// the frames played ping-pong, one per iteration, into one reused map.
template <typename Processor>
void time_steady_state(benchmark::State& state, Processor& a, const std::vector<Frame>& fs) {
  SaliencyMap map;
  for (const Frame& f : fs) a.process_into(f, map);
  std::size_t i = 0;
  for (auto _ : state) {
    a.process_into(fs[ping_pong(i++, fs.size())], map);
    benchmark::DoNotOptimize(map.saliency.data);
  }
  per_pixel_counters(state, fs.front());
}

void BM_Receiver(benchmark::State& state) {
  const auto& r = recording();
  receiver::FrameAssembler a(r.geometry);
  Frame f;
  std::size_t i = 0;
  for (auto _ : state) {
    const ScannedFrame& s = r.scanned[i++ % r.scanned.size()];
    a.begin(s.info);
    a.add(s.samples);
    f = a.finish(std::move(f));
    benchmark::DoNotOptimize(f.range_m.data);
  }
  state.counters["samples"] = static_cast<double>(r.scanned.front().samples.size());
}
BENCHMARK(BM_Receiver)->Unit(benchmark::kMicrosecond);

void BM_Attention(benchmark::State& state) {
  const bool heuristics = state.range(0) != 0;
  const auto& fs = frames(static_cast<int>(state.range(1)));
  attention::AttentionConfig config;
  config.background.heuristics = heuristics;
  auto a = attention::make_attention(config);
  time_steady_state(state, *a, fs);  // warm: model learnt, buffers made
}
BENCHMARK(BM_Attention)
    ->ArgNames({"heuristics", "size"})
    ->ArgsProduct({{1, 0}, {0, 1, 2}})
    ->Unit(benchmark::kMicrosecond);

/// BM_Attention (heuristics on) with each build of the row kernels
/// (BackgroundModelConfig::kernels: 0 AVX-512, 1 AVX2, 2 the SSE2 baseline), to show what each
/// contributes on this CPU; the outputs are identical. A build this CPU lacks is skipped.
void BM_AttentionKernels(benchmark::State& state) {
  constexpr attention::KernelBuild kBuilds[] = {attention::KernelBuild::avx512,
                                                attention::KernelBuild::avx2,
                                                attention::KernelBuild::baseline};
  const attention::KernelBuild build = kBuilds[state.range(0)];
  if (!attention::kernel_build_available(build)) {
    state.SkipWithError("this CPU does not run that build");
    return;
  }
  const auto& fs = frames(static_cast<int>(state.range(1)));
  attention::AttentionConfig config;
  config.background.kernels = build;
  auto a = attention::make_attention(config);
  time_steady_state(state, *a, fs);
  state.SetLabel(std::string(attention::to_string(build)));
}
BENCHMARK(BM_AttentionKernels)
    ->ArgNames({"build", "size"})
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}})
    ->Unit(benchmark::kMicrosecond);

/// Attention with heuristics on a moving sensor (scene 2, 450 x 80): "background" (the paper's
/// per-pixel odometry test and fovea's neighbourhood test) and "background-mc" (the model warped
/// into each new viewpoint first: ModelWarp).
void BM_AttentionMoving(benchmark::State& state, std::string algorithm) {
  const auto& fs = moving_frames();
  attention::AttentionConfig config;
  config.algorithm = algorithm;
  auto a = attention::make_attention(config);
  time_steady_state(state, *a, fs);
}
BENCHMARK_CAPTURE(BM_AttentionMoving, background, std::string("background"))
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AttentionMoving, background_mc, std::string("background-mc"))
    ->Unit(benchmark::kMicrosecond);

/// background-mc on street-traffic (its frame size, traffic both ways, the receding and
/// closing-trend rules at work): the attention step immediate steering must fit in 2 ms.
void BM_AttentionStreet(benchmark::State& state) {
  const auto& fs = street_frames();
  attention::AttentionConfig config;
  config.algorithm = "background-mc";
  auto a = attention::make_attention(config);
  time_steady_state(state, *a, fs);
}
BENCHMARK(BM_AttentionStreet)->Unit(benchmark::kMicrosecond);

/// Motion compensation's warp alone (background-mc's largest step): a model learnt on one
/// uniform frame (mean = its range where valid) carried by the odometry's motion to the next
/// uniform frame's viewpoint; wide: 0 the baseline build, 1 the widest this CPU runs (the label
/// names it); street: 0 robot-crossing-moving (450 x 80), 1 street-traffic (450 x 200, 8 m/s).
void BM_ModelWarp(benchmark::State& state) {
  const auto& fs = state.range(1) != 0 ? street_frames() : moving_frames();
  const Frame& previous = fs.at(fs.size() / 2);
  const Frame& current = fs.at(fs.size() / 2 + 1);
  if (!previous.odometry || !current.odometry) {
    state.SkipWithError("frames without odometry");
    return;
  }
  const Pose motion =
      current.odometry->world_from_sensor.inverse() * previous.odometry->world_from_sensor;
  const std::size_t n = previous.range_m.total();
  std::vector<float> mean(n), variance(n, 0.01f), samples(n);
  std::vector<std::uint8_t> label(n, 0);
  for (int y = 0; y < previous.range_m.rows; ++y) {
    for (int x = 0; x < previous.range_m.cols; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * previous.range_m.cols + x;
      const bool valid = previous.valid(y, x) != 0;
      mean[i] = valid ? previous.range_m(y, x) : 0.0f;
      samples[i] = valid ? 10.0f : 0.0f;
    }
  }
  attention::ModelWarp warp;
  warp.set_grid(previous.row_elevation_rad, previous.col_azimuth_rad);
  if (warp.use_wide_build(state.range(0) != 0) != (state.range(0) != 0)) {
    state.SkipWithError("this CPU has no AVX2");
    return;
  }
  state.SetLabel(warp.build_name());
  attention::ModelWarpCounts counts;
  for (auto _ : state) {
    counts = warp.warp(motion, mean.data(), variance.data(), samples.data(), label.data());
    benchmark::DoNotOptimize(warp.model().data());
  }
  state.counters["px"] = static_cast<double>(n);
  state.counters["reached"] = counts.reached;
  state.counters["s_per_px"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
}
BENCHMARK(BM_ModelWarp)
    ->ArgNames({"wide", "street"})
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

void BM_Peer(benchmark::State& state, std::string name) {
  const auto& fs = frames(static_cast<int>(state.range(0)));
  peers::PeerConfig config;
  config.algorithm = name;
  auto p = peers::make_peer(config);
  time_steady_state(state, *p, fs);
}

void BM_Planner(benchmark::State& state) {
  const auto& fs = frames(0);
  auto a = attention::make_attention(attention::AttentionConfig{});
  std::vector<SaliencyMap> maps;
  for (const Frame& f : fs) maps.push_back(a->process(f));
  auto p = planner::make_planner(planner::PlannerConfig{});
  std::uint64_t seq = 1;
  std::size_t i = 0;
  for (auto _ : state) {
    planner::PlanResult r = p->plan(maps[i++ % maps.size()], recording().geometry, seq++);
    benchmark::DoNotOptimize(r.plan.elevation_rad.data());
  }
}
BENCHMARK(BM_Planner)->Unit(benchmark::kMicrosecond);

/// The node's share of the network interface: a zoomed frame encoded once for every client
/// (range, intensity, validity, line elevations; CRC over the payload).
void BM_EncodeRangeFrame(benchmark::State& state) {
  protocol::RangeFrame m;
  m.frame = frames(0).front();
  protocol::SharedRangeFrame shared;
  for (auto _ : state) {
    if (!protocol::encode_range_frame_tail(m, shared)) state.SkipWithError("encode failed");
    benchmark::DoNotOptimize(shared.tail.data());
  }
  state.counters["bytes"] = static_cast<double>(shared.tail.size());
}
BENCHMARK(BM_EncodeRangeFrame)->Unit(benchmark::kMicrosecond);

/// The client's share: one encoded range frame decoded (CRC checked, images rebuilt).
void BM_DecodeRangeFrame(benchmark::State& state) {
  protocol::RangeFrame m;
  m.frame = frames(0).front();
  const std::vector<std::uint8_t> bytes = protocol::encode(protocol::Message{m});
  for (auto _ : state) {
    protocol::DecodeResult r = protocol::decode(bytes);
    if (!r.message) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(r);
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_DecodeRangeFrame)->Unit(benchmark::kMicrosecond);

/// The sensor's per-line work: one line of samples (450) encoded as a sample_batch message.
void BM_EncodeSampleBatch(benchmark::State& state) {
  const ScannedFrame& s = recording().scanned.front();
  protocol::SampleBatch batch;
  batch.frame = s.info.frame;
  for (const Sample& x : s.samples) {
    if (x.line == 0) batch.samples.push_back(x);
  }
  std::vector<std::uint8_t> bytes;
  for (auto _ : state) {
    bytes.clear();
    if (!protocol::encode(protocol::Message{batch}, bytes)) state.SkipWithError("encode failed");
    benchmark::DoNotOptimize(bytes.data());
  }
  state.counters["samples"] = static_cast<double>(batch.samples.size());
  state.counters["bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_EncodeSampleBatch)->Unit(benchmark::kMicrosecond);

/// Receiver + attention + planner on the recorded samples of every frame (uniform and zoomed);
/// wraps around to frame 0 after the recording's end (one jump per pass).
void BM_LoopReplay(benchmark::State& state) {
  const auto& r = recording();
  loop::LoopConfig config;
  config.attention.background.heuristics = state.range(0) != 0;
  peers::ReplayPipeline p(r.geometry, config, state.range(1) != 0);
  for (const ScannedFrame& s : r.scanned) p.step(s);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.step(r.scanned[i++ % r.scanned.size()]));
  }
  state.SetItemsProcessed(state.iterations());  // items/s = sensor frames per second
}
BENCHMARK(BM_LoopReplay)
    ->ArgNames({"heuristics", "reuse"})
    ->ArgsProduct({{1, 0}, {1, 0}})
    ->Unit(benchmark::kMicrosecond);

/// The shipped loop with the simulator's ray casting (FoveationLoop::step), scene 0.
void BM_LoopRayCasting(benchmark::State& state) {
  const loop::SourceSpec spec = loop::resolve_source("0");
  const std::uint64_t n = spec.world->info().frames;
  auto fl = std::make_unique<loop::FoveationLoop>(loop::make_source(spec), loop::LoopConfig{});
  for (auto _ : state) {
    if (fl->next_frame() == n) {
      state.PauseTiming();
      fl = std::make_unique<loop::FoveationLoop>(loop::make_source(spec), loop::LoopConfig{});
      state.ResumeTiming();
    }
    loop::StepResult step = fl->step();
    fl->recycle(std::move(step.frame));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LoopRayCasting)->Unit(benchmark::kMillisecond);

const bool kPeersRegistered = [] {
  for (const auto& a : peers::peer_algorithms()) {
    benchmark::RegisterBenchmark(("BM_Peer/" + a.name).c_str(), BM_Peer, a.name)
        ->ArgName("size")
        ->DenseRange(0, 2)
        ->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
