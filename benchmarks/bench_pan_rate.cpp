// Fast pans at other rates: the built-in `fast-pan` scene (its yard, pedestrian and robot, its
// noise and exact odometry) with its sensor track replaced by a pan from the same start pose at
// each rate, run through the loop as `fovea eval` runs a scene (method `motion`, warm-up 10
// sensor frames, with heuristics), with immediate steering in a 2 ms flyback window and with
// pipelined steering (the scene's own flyback). Prints, per rate, the share of potential, object and background saliency
// and each object's recall and share, and the machine it ran on. Run in a Release build:
//   build/benchmarks/bench_pan_rate [--rates 0,10,15,20] [--flyback-ms 2] [--frames N]
// docs/benchmarks.md has the table.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "fovea/core/machine.hpp"
#include "fovea/core/units.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/runner.hpp"
#include "fovea/loop/methods.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/sensor/scene.hpp"
#include "fovea/sensor/scenes.hpp"

namespace {

using namespace fovea;

const sensor::Scene& scene_of(const sensor::SceneSpec& spec) {
  const auto* scene = dynamic_cast<const sensor::Scene*>(spec.world.get());
  if (scene == nullptr) throw std::runtime_error("fast-pan is not an analytic scene");
  return *scene;
}

// A pan about the world's vertical from the track's first pose, `rate_deg_s` to the left (0:
// a still sensor), keyed at the start and the end of the scene.
sensor::PoseTrack pan_track(const sensor::Scene& scene, double rate_deg_s) {
  const Pose start = scene.definition().sensor.keys().front().pose;
  if (rate_deg_s == 0.0) return sensor::PoseTrack::constant(start);
  const double duration = scene.duration_s();
  Pose end = start;
  end.linear() =
      Eigen::AngleAxisd(deg_to_rad(rate_deg_s * duration), Eigen::Vector3d::UnitZ()).matrix() *
      start.linear();
  return sensor::PoseTrack({{0.0, start}, {duration, end}}, "pan");
}

// The built-in scene with its sensor track replaced: same objects, noise, odometry, scanner
// (with `flyback_s` when given, as `fovea eval --flyback-ms`).
loop::SourceSpec pan_source(const sensor::SceneSpec& base, double rate_deg_s,
                            std::optional<double> flyback_s) {
  const sensor::Scene& scene = scene_of(base);
  sensor::SceneDefinition d = scene.definition();
  d.sensor = pan_track(scene, rate_deg_s);
  loop::SourceSpec spec;
  char name[64];
  std::snprintf(name, sizeof name, "fast-pan at %g deg/s", rate_deg_s);
  spec.name = name;
  spec.world = std::make_shared<const sensor::Scene>(std::move(d));
  spec.scanner = base.scanner;
  if (flyback_s) spec.scanner.flyback_s = *flyback_s;
  spec.scanner.validate();
  spec.noise = base.noise;
  spec.odometry = base.odometry;
  return spec;
}

// The built-in pan's rate, from its track (a pan about the vertical, keyed at both ends), and a
// check that the sweep's track at that rate is the built-in one: the sweep's row at the
// built-in rate is then `fovea eval fast-pan`.
double builtin_rate_deg_s(const sensor::Scene& scene) {
  const auto& keys = scene.definition().sensor.keys();
  const Pose& a = keys.front().pose;
  const Pose& b = keys.back().pose;
  const Eigen::AngleAxisd turn(b.linear() * a.linear().transpose());
  const double rate = rad_to_deg(turn.angle()) * (turn.axis().z() >= 0.0 ? 1.0 : -1.0) /
                      (keys.back().time_s - keys.front().time_s);
  const sensor::PoseTrack rebuilt = pan_track(scene, std::round(rate * 1e6) / 1e6);
  for (std::uint32_t f = 0; f <= scene.definition().frames; ++f) {
    const double t = f / scene.definition().frame_rate_hz;
    const Pose p = rebuilt.at(t), q = scene.definition().sensor.at(t);
    if (!p.matrix().isApprox(q.matrix(), 1e-9)) {
      throw std::runtime_error("the rebuilt pan differs from fast-pan's track at t = " +
                               std::to_string(t) + " s");
    }
  }
  return rate;
}

std::vector<double> parse_rates(const std::string& text) {
  std::vector<double> rates;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double r = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(r) ||
        std::fabs(r) > 90.0) {
      throw std::invalid_argument("--rates: '" + item + "' is not a rate in [-90, 90] deg/s");
    }
    rates.push_back(r);
  }
  if (rates.empty()) throw std::invalid_argument("--rates: no rate given");
  return rates;
}

std::string pct(const eval::Summary& s) {
  if (!s.mean) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.1f", 100.0 * *s.mean);
  return b;
}

std::string fixed(const eval::Summary& s, int digits) {
  if (!s.mean) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.*f", digits, *s.mean);
  return b;
}

// "name recall / share" for every object of the run, in order of first appearance.
std::string per_object(const eval::RunSummary& s) {
  std::string out;
  for (const auto& r : s.object_recalls) {
    std::string share = "-";
    for (const auto& o : s.objects) {
      if (o.name == r.name) share = pct(o.share_of_potential);
    }
    if (!out.empty()) out += ", ";
    out += r.name + " " + fixed(r.recall, 2) + " / " + share;
  }
  return out.empty() ? "-" : out;
}

}  // namespace

int main(int argc, char** argv) try {
  std::vector<double> rates = {0.0, 10.0, 15.0, 20.0};
  double flyback_ms = 2.0;
  std::optional<std::uint64_t> frames;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--rates" && has_value) {
      rates = parse_rates(argv[++i]);
    } else if (arg == "--flyback-ms" && has_value) {
      flyback_ms = std::strtod(argv[++i], nullptr);
    } else if (arg == "--frames" && has_value) {
      frames = std::strtoull(argv[++i], nullptr, 10);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--rates 0,10,15,20] [--flyback-ms 2] [--frames N]\n"
                   "unknown or incomplete option '%s'\n",
                   argv[0], arg.c_str());
      return 2;
    }
  }
  const sensor::SceneSpec base = sensor::make_builtin_scene("fast-pan");
  const double builtin_rate = builtin_rate_deg_s(scene_of(base));

  std::printf("machine: %s, %u hardware threads; load average %s\n", cpu_model().c_str(),
              std::thread::hardware_concurrency(), load_average().c_str());
  std::printf(
      "fast-pan's yard and objects, the sensor panning left from the same start at each rate "
      "(fast-pan itself: %g deg/s); method motion, warm-up 10 sensor frames, with heuristics.\n"
      "Immediate: --flyback-ms %g (its plans depend on the measured compute time, so on the "
      "load); pipelined: --steering pipelined with the scene's flyback (deterministic).\n"
      "Per object: recall / share of potential, pipelined.\n\n",
      builtin_rate, flyback_ms);
  std::printf(
      "| pan deg/s | %%w immediate | %%w pipelined | Obj.sal imm. / pip. | Bckgr.sal imm. / pip. "
      "| per object (pipelined) |\n|---|---|---|---|---|---|\n");
  for (const double rate : rates) {
    eval::EvalOptions options;
    options.frames = frames;
    const loop::LoopConfig immediate = loop::apply_method("motion", loop::LoopConfig{});
    loop::LoopConfig pipelined = immediate;
    pipelined.steering = loop::Steering::pipelined;
    const eval::RunSummary a = eval::summarize_run(
        eval::run_and_score(pan_source(base, rate, 1e-3 * flyback_ms), immediate, options));
    const eval::RunSummary b = eval::summarize_run(
        eval::run_and_score(pan_source(base, rate, std::nullopt), pipelined, options));
    std::printf("| %g | %s | %s | %s / %s | %s / %s | %s |\n", rate,
                pct(a.share_of_potential).c_str(), pct(b.share_of_potential).c_str(),
                fixed(a.object_saliency, 2).c_str(), fixed(b.object_saliency, 2).c_str(),
                fixed(a.background_saliency, 3).c_str(), fixed(b.background_saliency, 3).c_str(),
                per_object(b).c_str());
    std::fflush(stdout);
  }
  std::printf("\nload average after: %s\n", load_average().c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_pan_rate: %s\n", e.what());
  return 1;
}
