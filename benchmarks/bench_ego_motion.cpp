// Ego-motion from the scans (odometry::EgoMotionEstimator): relative pose error per uniform
// frame against the true sensor pose on the moving built-in scenes (the uniform frames the loop
// registers: the simulated scanner's, with its noise and rolling shutter), printed first, then
// the time per uniform frame on one thread. Run in a Release build:
//   build/benchmarks/bench_ego_motion [--steps] [--scene NAME] [--replay FOLDER] [--flyback-ms MS]
//       [--set NAME=VALUE] --benchmark_repetitions=5 --benchmark_report_aggregates_only
// docs/ego-motion.md has the method and the table.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ego/ego_frames.hpp"
#include "fovea/odometry/ego_motion.hpp"

namespace {

using namespace fovea;

// --set NAME=VALUE overrides of the odometry configuration (EgoMotionConfig::params()).
odometry::EgoMotionConfig& base_config() {
  static odometry::EgoMotionConfig config;
  return config;
}

// --flyback-ms MS: the scanner's vertical flyback, as `fovea eval --flyback-ms` (< 0: the scene's).
double& flyback_s() {
  static double value = -1.0;
  return value;
}

const bench::PosedFrames& scene_frames(const std::string& scene) {
  static std::map<std::string, bench::PosedFrames> cache;
  auto it = cache.find(scene);
  if (it == cache.end())
    it = cache.emplace(scene, bench::uniform_frames(scene, true, flyback_s())).first;
  return it->second;
}

// One pass over a scene: RPE of the estimate (and of the scene's odometry) per uniform step.
void report_accuracy(const std::string& scene, odometry::EgoMotionMode mode, bool steps) {
  const bench::PosedFrames& data = scene_frames(scene);
  odometry::EgoMotionConfig config = base_config();
  config.mode = mode;
  odometry::EgoMotionEstimator estimator(config);
  std::vector<double> t_mm, r_deg, odo_t_mm, odo_r_deg, iterations, axis_deg[3];
  std::optional<Pose> previous;
  std::size_t rejected = 0;
  for (std::size_t i = 0; i < data.frames.size(); ++i) {
    const Frame& f = data.frames[i];
    std::optional<Pose> prior;
    if (mode == odometry::EgoMotionMode::refine && f.odometry)
      prior = f.odometry->world_from_sensor;
    const odometry::EgoMotionEstimate e = estimator.register_frame(f, prior);
    if (!e.pose) ++rejected;
    bench::StepError err{-1.0, -1.0};
    if (e.pose && previous && i > 0) {
      err = bench::relative_pose_error(data.truth[i - 1], data.truth[i], *previous,
                                       e.pose->world_from_sensor);
      t_mm.push_back(err.translation_mm);
      r_deg.push_back(err.rotation_deg);
      for (int a = 0; a < 3; ++a) axis_deg[a].push_back(err.axes_deg(a));
      iterations.push_back(e.quality.iterations);
    }
    if (steps) {
      const odometry::RegistrationQuality& q = e.quality;
      std::printf(
          "  step %2zu %-14s points %5zu inliers %5zu iter %2d sigma %.4f ratio %.4f residual "
          "%.4f ref %.4f | RPE mm %7.2f deg %.4f\n",
          i, odometry::to_string(e.status), q.points, q.inliers, q.iterations, q.threshold_m,
          q.constraint_ratio, q.residual_m, q.reference_residual_m, err.translation_mm,
          err.rotation_deg);
    }
    if (i > 0 && f.odometry && data.frames[i - 1].odometry) {
      const bench::StepError err = bench::relative_pose_error(
          data.truth[i - 1], data.truth[i], data.frames[i - 1].odometry->world_from_sensor,
          f.odometry->world_from_sensor);
      odo_t_mm.push_back(err.translation_mm);
      odo_r_deg.push_back(err.rotation_deg);
    }
    previous = e.pose ? std::optional<Pose>(e.pose->world_from_sensor) : std::nullopt;
  }
  const bench::Summary t = bench::summarise(t_mm), r = bench::summarise(r_deg),
                       it = bench::summarise(iterations), ot = bench::summarise(odo_t_mm),
                       orr = bench::summarise(odo_r_deg);
  std::printf(
      "%-22s %-6s steps %3zu rejected %zu | RPE mm mean %.2f rms %.2f max %.2f | deg mean "
      "%.4f rms %.4f max %.4f | iter %.1f | recovered %llu reseeds %llu | odometry mm rms %.2f deg "
      "rms %.4f\n",
      scene.c_str(), odometry::to_string(mode), t.n, rejected, t.mean, t.rms, t.max, r.mean, r.rms,
      r.max, it.mean, static_cast<unsigned long long>(estimator.stats().recovered),
      static_cast<unsigned long long>(estimator.stats().reseeds), ot.rms, orr.rms);
  // The rotation error per sensor axis: mean (a bias) and rms.
  std::printf("%-22s %-6s rotation deg mean / rms: roll %+.4f / %.4f pitch %+.4f / %.4f yaw %+.4f / %.4f\n",
              scene.c_str(), odometry::to_string(mode), bench::summarise(axis_deg[0]).mean,
              bench::summarise(axis_deg[0]).rms, bench::summarise(axis_deg[1]).mean,
              bench::summarise(axis_deg[1]).rms, bench::summarise(axis_deg[2]).mean,
              bench::summarise(axis_deg[2]).rms);
}

// A sequence without poses (a replayed recording): what scan mode registers and the speed it
// estimates between uniform frames.
void report_speed(const std::string& folder, bool steps) {
  const bench::PosedFrames data = bench::uniform_frames(folder, false, flyback_s());
  odometry::EgoMotionConfig config = base_config();
  config.mode = odometry::EgoMotionMode::scan;
  odometry::EgoMotionEstimator estimator(config);
  std::vector<double> speed;
  std::optional<StampedPose> previous;
  std::size_t rejected = 0;
  for (std::size_t i = 0; i < data.frames.size(); ++i) {
    const odometry::EgoMotionEstimate e = estimator.register_frame(data.frames[i]);
    if (!e.pose) ++rejected;
    if (e.pose && previous && e.pose->time_s > previous->time_s) {
      speed.push_back(
          (previous->world_from_sensor.inverse() * e.pose->world_from_sensor).translation().norm() /
          (e.pose->time_s - previous->time_s));
    }
    if (steps) {
      std::printf("  frame %2zu %-14s points %5zu inliers %5zu iter %2d voxel %.3f sigma %.3f%s",
                  i, odometry::to_string(e.status), e.quality.points, e.quality.inliers,
                  e.quality.iterations, e.quality.voxel_size_m, e.quality.threshold_m,
                  speed.empty() || !e.pose || !previous ? "\n" : "");
      if (!speed.empty() && e.pose && previous) std::printf(" speed %.2f m/s\n", speed.back());
    }
    previous = e.pose;
  }
  const bench::Summary s = bench::summarise(speed);
  const double lo = speed.empty() ? 0.0 : *std::min_element(speed.begin(), speed.end());
  std::printf(
      "%s scan: uniform frames %zu rejected %zu scale range %.1f m | speed m/s mean %.2f min %.2f "
      "max %.2f\n",
      folder.c_str(), data.frames.size(), rejected, estimator.scale_range_m(), s.mean, lo, s.max);
}

// The steady state: frames after the first two (the first registration, which tries several
// starts, is BM_EgoMotionStart's); at the sequence's end the estimator restarts, untimed.
void BM_EgoMotion(benchmark::State& state, std::string scene, odometry::EgoMotionMode mode) {
  const bench::PosedFrames& data = scene_frames(scene);
  odometry::EgoMotionConfig config = base_config();
  config.mode = mode;
  odometry::EgoMotionEstimator estimator(config);
  const auto prior_of = [&](const Frame& f) {
    std::optional<Pose> prior;
    if (mode == odometry::EgoMotionMode::refine && f.odometry)
      prior = f.odometry->world_from_sensor;
    return prior;
  };
  std::size_t i = data.frames.size();
  double iterations = 0.0, points = 0.0;
  for (auto _ : state) {
    if (i == data.frames.size()) {
      state.PauseTiming();
      estimator.reset();
      for (i = 0; i < 2 && i < data.frames.size(); ++i)
        estimator.register_frame(data.frames[i], prior_of(data.frames[i]));
      state.ResumeTiming();
    }
    const Frame& f = data.frames[i++];
    const odometry::EgoMotionEstimate e = estimator.register_frame(f, prior_of(f));
    iterations += e.quality.iterations;
    points += static_cast<double>(e.quality.points);
    benchmark::DoNotOptimize(e);
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["points"] = benchmark::Counter(points, benchmark::Counter::kAvgIterations);
}

// The start: the first frame (the map starts) and the first registration (no motion known).
void BM_EgoMotionStart(benchmark::State& state, std::string scene) {
  const bench::PosedFrames& data = scene_frames(scene);
  odometry::EgoMotionConfig config = base_config();
  config.mode = odometry::EgoMotionMode::scan;
  odometry::EgoMotionEstimator estimator(config);
  for (auto _ : state) {
    state.PauseTiming();
    estimator.reset();
    state.ResumeTiming();
    for (std::size_t i = 0; i < 2 && i < data.frames.size(); ++i)
      benchmark::DoNotOptimize(estimator.register_frame(data.frames[i]));
  }
}
BENCHMARK_CAPTURE(BM_EgoMotionStart, crossing_moving, std::string("robot-crossing-moving"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotionStart, street_traffic, std::string("street-traffic"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, crossing_moving_scan, std::string("robot-crossing-moving"),
                  odometry::EgoMotionMode::scan)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, approach_moving_scan, std::string("robot-approach-moving"),
                  odometry::EgoMotionMode::scan)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, crossing_moving_refine, std::string("robot-crossing-moving"),
                  odometry::EgoMotionMode::refine)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, odometry_withheld_scan, std::string("odometry-withheld"),
                  odometry::EgoMotionMode::scan)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, shaky_moving_base_scan, std::string("shaky-moving-base"),
                  odometry::EgoMotionMode::scan)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EgoMotion, street_traffic_scan, std::string("street-traffic"),
                  odometry::EgoMotionMode::scan)
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // --steps: one line per uniform frame (status, points, inliers, sigma, error) before each row;
  // --replay FOLDER: also a range sequence without poses (the speed scan mode estimates).
  // --scene NAME: the accuracy pass on these scenes only (repeatable; default: the moving ones);
  // --flyback-ms MS: every source scanned with that flyback.
  bool steps = false;
  std::vector<std::string> replays, scenes;
  for (int a = 1; a < argc;) {
    const std::string arg = argv[a];
    int used = 0;
    if (arg == "--steps") {
      steps = true;
      used = 1;
    } else if (arg == "--set" && a + 1 < argc) {
      const std::string item = argv[a + 1];
      const auto eq = item.find('=');
      const std::string why =
          eq == std::string::npos
              ? "is not NAME=VALUE"
              : set_by_name(odometry::EgoMotionConfig::params(), base_config(), item.substr(0, eq),
                            std::atof(item.c_str() + eq + 1));
      if (!why.empty()) {
        std::fprintf(stderr, "--set %s: %s\n", item.c_str(), why.c_str());
        return 1;
      }
      used = 2;
    } else if (arg == "--replay" && a + 1 < argc) {
      replays.emplace_back(argv[a + 1]);
      used = 2;
    } else if (arg == "--scene" && a + 1 < argc) {
      scenes.emplace_back(argv[a + 1]);
      used = 2;
    } else if (arg == "--flyback-ms" && a + 1 < argc) {
      flyback_s() = 1e-3 * std::atof(argv[a + 1]);
      used = 2;
    }
    if (used == 0) {
      ++a;
      continue;
    }
    for (int b = a; b + used < argc; ++b) argv[b] = argv[b + used];
    argc -= used;
  }
  // The moving scenes; refine where the scene reports odometry.
  if (scenes.empty()) {
    scenes = {"robot-crossing-moving", "robot-approach-moving", "odometry-withheld",
              "shaky-moving-base", "street-traffic"};
  }
  for (const std::string& scene : scenes) {
    report_accuracy(scene, odometry::EgoMotionMode::scan, steps);
    if (!scene_frames(scene).frames.empty() && scene_frames(scene).frames.front().odometry)
      report_accuracy(scene, odometry::EgoMotionMode::refine, steps);
  }
  for (const std::string& folder : replays) report_speed(folder, steps);
  std::fflush(stdout);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
