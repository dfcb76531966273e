// `fovea bench`: the benchmark figures in one run. Every stage's time per frame (median, p99) for
// fovea and, for attention, OpenCV's subtractors on the same frames, the machine, and the
// peers' quality on the built-in scenes' uniform frames with ground truth. One thread
// (cv::setNumThreads(1)). docs/benchmarks.md explains the workload.

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/core/machine.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/peers/peers.hpp"
#include "fovea/peers/workload.hpp"
#include "options.hpp"

namespace fovea::app {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// CPU time of the calling thread, ms (not advanced while the thread is preempted).
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

/// Per-frame times, wall (steady_clock) and the thread's CPU time, milliseconds.
struct Times {
  std::vector<double> wall, cpu;
};

/// Started on construction; stop() appends the elapsed wall and CPU time.
class Stopwatch {
 public:
  Stopwatch() : wall0_(Clock::now()), cpu0_(thread_cpu_ms()) {}
  void stop(Times& t) const {
    t.cpu.push_back(thread_cpu_ms() - cpu0_);
    t.wall.push_back(ms_since(wall0_));
  }

 private:
  Clock::time_point wall0_;
  double cpu0_;
};

struct BenchOptions {
  bool quick = false;
  int repeat = 0;  // 0: 5, or 1 with --quick
  std::string scenes = "0,1,2,3,4";
  std::string json;
};

// "1 min, 5 min" of fovea::load_average().
std::string load_average_1_5() {
  std::istringstream in(load_average());
  std::string one, five;
  in >> one >> five;
  return five.empty() ? std::string("unknown") : one + " (1 min), " + five + " (5 min)";
}

std::string build_type() {
#if defined(FOVEA_BUILD_TYPE)
  if (std::string(FOVEA_BUILD_TYPE).empty()) return "unset";
  return FOVEA_BUILD_TYPE;
#elif defined(NDEBUG)
  return "NDEBUG";
#else
  return "debug (assertions on)";
#endif
}

/// An attention algorithm under test: fovea's or a peer.
struct Algorithm {
  std::string name;
  std::function<std::unique_ptr<attention::Attention>()> make;
};

/// Quality over the scored frames: means of the per-frame indicators.
struct Quality {
  std::vector<double> object, background, precision, recall, iou;
  void add(const cv::Mat1f& saliency, const cv::Mat1b& truth) {
    const auto s = eval::saliency_scores(saliency, truth);
    const auto g = eval::segmentation_scores(saliency, truth);
    if (s.object) object.push_back(*s.object);
    if (s.background) background.push_back(*s.background);
    if (g.precision) precision.push_back(*g.precision);
    if (g.recall) recall.push_back(*g.recall);
    if (g.iou) iou.push_back(*g.iou);
  }
};

std::optional<double> mean(const std::vector<double>& v) { return eval::summarize(v).mean; }

struct Row {
  std::string stage;
  std::string frame;                                  // grid, e.g. "450x80"
  eval::TimeSummary fovea;                            // wall time
  std::optional<double> fovea_cpu_median;             // thread CPU time
  std::vector<std::optional<double>> peer_median_ms;  // per peer, CPU; empty: not applicable
  std::string note;
};

/// Frames of the model's warm-up after a reset: the background model's default history_frames
/// (its learning rate is 1 / min(n, history) until a pixel has learnt that many samples).
constexpr int kSettleFrames = 50;

/// The i-th frame of a list played forward, back, forward, ... (ping-pong), so that a sensor's
/// poses stay continuous however long it is played.
std::size_t ping_pong(std::size_t i, std::size_t n) {
  if (n < 2) return 0;
  const std::size_t p = i % (2 * n - 2);
  return p < n ? p : 2 * n - 2 - p;
}

struct AttentionTimes {
  Times steady;  // after kSettleFrames frames of each scene: what a running loop sees
  Times young;   // the first kSettleFrames frames after each reset
};

/// Times `algorithm` on each frame list (one scene each, reset in between): the list is played
/// ping-pong without reset; its first kSettleFrames frames are timed as `young`, the next
/// `repeat` passes of the list as `steady`. Quality and saliency maps are collected on the
/// first forward pass after `warmup` frames.
AttentionTimes time_attention(const Algorithm& algorithm,
                              const std::vector<const std::vector<Frame>*>& scenes, int repeat,
                              int warmup, Quality* quality, std::vector<SaliencyMap>* maps) {
  AttentionTimes ms;
  auto a = algorithm.make();
  SaliencyMap map;
  for (const auto* frames : scenes) {
    a->reset();
    const std::size_t n = frames->size();
    const std::size_t total = kSettleFrames + static_cast<std::size_t>(repeat) * n;
    for (std::size_t i = 0; i < total; ++i) {
      const Frame& f = (*frames)[ping_pong(i, n)];
      const Stopwatch sw;
      a->process_into(f, map);
      sw.stop(i < kSettleFrames ? ms.young : ms.steady);
      if (i < n) {
        if (quality && static_cast<int>(i) >= warmup && f.has_truth()) {
          quality->add(map.saliency, f.truth);
        }
        if (maps) {
          SaliencyMap copy = map;
          copy.saliency = map.saliency.clone();
          maps->push_back(std::move(copy));
        }
      }
    }
  }
  return ms;
}

std::string fmt(std::optional<double> v, const char* format = "%.3f") {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

nlohmann::json to_json(const eval::TimeSummary& t) {
  nlohmann::json j;
  j["median_ms"] = t.median ? nlohmann::json(*t.median) : nlohmann::json();
  j["p99_ms"] = t.p99 ? nlohmann::json(*t.p99) : nlohmann::json();
  j["max_ms"] = t.max ? nlohmann::json(*t.max) : nlohmann::json();
  return j;
}

nlohmann::json opt_json(std::optional<double> v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

void run_bench(const BenchOptions& o) {
  const int repeat = o.repeat > 0 ? o.repeat : (o.quick ? 1 : 5);
  cv::setNumThreads(1);
  const auto wall0 = Clock::now();
  std::vector<std::string> scenes;
  {
    std::stringstream s(o.quick ? std::string("0") : o.scenes);
    for (std::string item; std::getline(s, item, ',');) {
      if (!item.empty()) scenes.push_back(item);
    }
  }
  if (scenes.empty()) throw ConfigError("--scenes", "no scene given");
  const std::optional<std::uint64_t> frames =
      o.quick ? std::optional<std::uint64_t>(24) : std::nullopt;

  // 1. The shipped loop with ray casting, recording every frame (the workload of the rest).
  std::vector<peers::SceneRecording> rec;
  std::vector<double> loop_cast_ms, scan_ms;
  for (const auto& s : scenes) {
    std::printf("recording %s ...\n", s.c_str());
    std::fflush(stdout);
    rec.push_back(peers::record_scene(s, loop::LoopConfig{}, frames));
    const auto& r = rec.back();
    loop_cast_ms.insert(loop_cast_ms.end(), r.step_ms.begin(), r.step_ms.end());
    scan_ms.insert(scan_ms.end(), r.scan_ms.begin(), r.scan_ms.end());
  }
  const ScanGeometry& geometry = rec.front().geometry;

  std::vector<Algorithm> algorithms;
  for (bool h : {true, false}) {
    algorithms.push_back({h ? "fovea" : "fovea (no heuristics)", [h] {
                            attention::AttentionConfig c;
                            c.background.heuristics = h;
                            return attention::make_attention(c);
                          }});
  }
  const auto peer_list = peers::peer_algorithms();
  for (const auto& p : peer_list) {
    algorithms.push_back({p.name, [name = p.name]() -> std::unique_ptr<attention::Attention> {
                            peers::PeerConfig c;
                            c.algorithm = name;
                            return peers::make_peer(c);
                          }});
  }

  std::vector<Row> rows;
  // 2. Receiver: every recorded frame's samples to images, buffers reused.
  {
    Times ms;
    receiver::FrameAssembler a(geometry);
    Frame f;
    for (int r = 0; r < repeat; ++r) {
      for (const auto& sr : rec) {
        for (const ScannedFrame& s : sr.scanned) {
          const Stopwatch sw;
          a.begin(s.info);
          a.add(s.samples);
          f = a.finish(std::move(f));
          sw.stop(ms);
        }
      }
    }
    rows.push_back(
        {"receiver",
         std::to_string(a.width()) + "x" + std::to_string(geometry.lines_per_frame()),
         eval::summarize_times(ms.wall),
         eval::summarize_times(ms.cpu).median,
         {},
         std::to_string(rec.front().scanned.front().samples.size()) + " samples per frame"});
  }

  // 3. Attention at the sensor's grid on every scene, then upscaled scene-0 frames.
  const int warmup = 5;  // uniform frames = the evaluation's 10 sensor frames
  std::vector<Quality> quality(algorithms.size());
  std::vector<SaliencyMap> fovea_maps;
  struct SizeCase {
    int width = 0, height = 0;  // 0: as received
    std::size_t frames = 0;     // 0: all
  };
  std::vector<SizeCase> sizes = {{0, 0, 0}, {366, 254, 0}};
  if (!o.quick) sizes.push_back({1200, 834, 0});
  std::vector<std::vector<Frame>> upscaled;
  std::vector<double> ns_per_px;  // fovea with heuristics, per size
  for (const SizeCase& sc : sizes) {
    std::vector<const std::vector<Frame>*> lists;
    std::string grid;
    if (sc.width == 0) {
      for (const auto& r : rec) lists.push_back(&r.uniform);
      grid = std::to_string(rec.front().uniform.front().width()) + "x" +
             std::to_string(rec.front().uniform.front().height());
    } else {
      upscaled.emplace_back();
      for (const Frame& f : rec.front().uniform) {
        upscaled.back().push_back(peers::upscale_frame(f, sc.width, sc.height));
      }
      lists.push_back(&upscaled.back());
      grid = std::to_string(sc.width) + "x" + std::to_string(sc.height);
    }
    std::printf("attention at %s ...\n", grid.c_str());
    std::fflush(stdout);
    for (int h = 0; h < 2; ++h) {
      Row row{h == 0 ? "attention, heuristics" : "attention, no heuristics", grid, {}, {}, {}, ""};
      const bool main_grid = sc.width == 0;
      const AttentionTimes times =
          time_attention(algorithms[static_cast<std::size_t>(h)], lists, repeat, warmup,
                         main_grid ? &quality[static_cast<std::size_t>(h)] : nullptr,
                         main_grid && h == 0 ? &fovea_maps : nullptr);
      const Times& t = times.steady;
      row.fovea = eval::summarize_times(t.wall);
      row.fovea_cpu_median = eval::summarize_times(t.cpu).median;
      // The warm-up after a reset, at the sensor's grid: fovea and each peer.
      Row young{
          "attention, heuristics, first " + std::to_string(kSettleFrames) + " frames after a reset",
          grid,
          eval::summarize_times(times.young.wall),
          eval::summarize_times(times.young.cpu).median,
          {},
          ""};
      if (h == 0) {
        const double px = static_cast<double>(lists.front()->front().range_m.total());
        ns_per_px.push_back(*row.fovea_cpu_median * 1e6 / px);
        char note[64];
        std::snprintf(note, sizeof note, "%.2f ns/px", ns_per_px.back());
        row.note = note;
      }
      // Peers once per size, on the heuristics row (they have no heuristics switch).
      if (h == 0) {
        for (std::size_t p = 2; p < algorithms.size(); ++p) {
          const AttentionTimes ms =
              time_attention(algorithms[p], lists, main_grid ? repeat : 1, warmup,
                             main_grid ? &quality[p] : nullptr, nullptr);
          row.peer_median_ms.push_back(eval::summarize_times(ms.steady.cpu).median);
          young.peer_median_ms.push_back(eval::summarize_times(ms.young.cpu).median);
        }
      }
      rows.push_back(row);
      if (h == 0 && main_grid) rows.push_back(young);
    }
  }

  // 4. Planner on fovea's saliency maps.
  {
    auto p = planner::make_planner(planner::PlannerConfig{});
    Times ms;
    std::uint64_t seq = 1;
    for (int r = 0; r < repeat; ++r) {
      for (const SaliencyMap& m : fovea_maps) {
        const Stopwatch sw;
        const planner::PlanResult plan = p->plan(m, geometry, seq++);
        sw.stop(ms);
      }
    }
    rows.push_back({"planner",
                    "80 rows",
                    eval::summarize_times(ms.wall),
                    eval::summarize_times(ms.cpu).median,
                    {},
                    ""});
  }

  // 5. The loop per sensor frame: pre-rendered samples, then with ray casting.
  double replay_fps = 0;
  double replay_cpu_fps = 0;
  for (bool reuse : {true, false}) {
    Times ms;
    double total_ms = 0;
    const double cpu0 = thread_cpu_ms();
    for (int r = 0; r < repeat; ++r) {
      for (const auto& sr : rec) {
        peers::ReplayPipeline pipe(geometry, loop::LoopConfig{}, reuse);
        for (const ScannedFrame& s : sr.scanned) {
          const Stopwatch sw;
          pipe.step(s);
          sw.stop(ms);
          total_ms += ms.wall.back();
        }
      }
    }
    const double cpu_ms = thread_cpu_ms() - cpu0;
    const double frames_done = static_cast<double>(ms.wall.size());
    const double fps = 1000.0 * frames_done / total_ms;
    const double cpu_fps = 1000.0 * frames_done / cpu_ms;
    if (reuse) replay_fps = fps;
    if (reuse) replay_cpu_fps = cpu_fps;
    char note[160];
    std::snprintf(note, sizeof note, "%.0f frames/s wall, %.0f per CPU second%s", fps, cpu_fps,
                  reuse ? "" : " (attention's process() as FoveationLoop::step calls it)");
    rows.push_back({reuse ? "loop, pre-rendered samples" : "loop, pre-rendered, new maps",
                    "per sensor frame",
                    eval::summarize_times(ms.wall),
                    eval::summarize_times(ms.cpu).median,
                    {},
                    note});
  }
  {
    Row row{"loop with ray casting",
            "per sensor frame",
            eval::summarize_times(loop_cast_ms),
            {},
            {},
            ""};
    char note[96];
    std::snprintf(note, sizeof note, "of which ray casting %.2f ms (median)",
                  eval::summarize_times(scan_ms).median.value_or(0));
    row.note = note;
    rows.push_back(row);
  }

  // Print.
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf(
      "\nfovea bench: %s, %u cores, build %s, one thread (cv::setNumThreads(1)), "
      "%d repetition(s), scenes %s%s, load average %s\n"
      "fovea: wall-clock median and p99, and the thread's CPU-time median; peers: CPU-time "
      "median (x: peer / fovea CPU)\n\n",
      cpu_model().c_str(), cores, build_type().c_str(), repeat, o.quick ? "0" : o.scenes.c_str(),
      o.quick ? " (--quick: 24 frames)" : "", load_average_1_5().c_str());
  std::printf("| stage | grid | fovea median ms | fovea p99 ms | fovea CPU median ms |");
  for (const auto& p : peer_list) std::printf(" %s CPU ms (x) |", p.name.c_str());
  std::printf(" note |\n|---|---|---|---|---|");
  for (std::size_t i = 0; i < peer_list.size(); ++i) std::printf("---|");
  std::printf("---|\n");
  for (const Row& r : rows) {
    std::printf("| %s | %s | %s | %s | %s |", r.stage.c_str(), r.frame.c_str(),
                fmt(r.fovea.median).c_str(), fmt(r.fovea.p99).c_str(),
                fmt(r.fovea_cpu_median).c_str());
    for (std::size_t i = 0; i < peer_list.size(); ++i) {
      if (i < r.peer_median_ms.size() && r.peer_median_ms[i] && r.fovea_cpu_median) {
        std::printf(" %.3f (%.1fx) |", *r.peer_median_ms[i],
                    *r.peer_median_ms[i] / *r.fovea_cpu_median);
      } else {
        std::printf(" - |");
      }
    }
    std::printf(" %s |\n", r.note.c_str());
  }

  std::printf(
      "\nQuality on the uniform frames with ground truth (%s grid, scenes %s, after %d "
      "uniform frames of warm-up; means over frames; precision/recall/IoU at 0.5)\n\n",
      rows.size() > 1 ? rows[1].frame.c_str() : "", o.quick ? "0" : o.scenes.c_str(), warmup);
  std::printf(
      "| algorithm | object saliency | background saliency | precision | recall | IoU | "
      "frames |\n|---|---|---|---|---|---|---|\n");
  nlohmann::json jq = nlohmann::json::object();
  for (std::size_t i = 0; i < algorithms.size(); ++i) {
    const Quality& q = quality[i];
    std::printf("| %s | %s | %s | %s | %s | %s | %zu |\n", algorithms[i].name.c_str(),
                fmt(mean(q.object), "%.2f").c_str(), fmt(mean(q.background), "%.3f").c_str(),
                fmt(mean(q.precision), "%.2f").c_str(), fmt(mean(q.recall), "%.2f").c_str(),
                fmt(mean(q.iou), "%.2f").c_str(), q.object.size());
    jq[algorithms[i].name] = {{"object_saliency", opt_json(mean(q.object))},
                              {"background_saliency", opt_json(mean(q.background))},
                              {"precision", opt_json(mean(q.precision))},
                              {"recall", opt_json(mean(q.recall))},
                              {"iou", opt_json(mean(q.iou))},
                              {"frames", q.object.size()}};
  }

  // Targets.
  const Row& att = rows[1];
  const Row& recv = rows[0];
  const Row* plan_row = nullptr;
  for (const Row& r : rows) {
    if (r.stage == "planner") plan_row = &r;
  }
  std::optional<double> mog2_ratio;
  for (std::size_t i = 0; i < peer_list.size(); ++i) {
    if (peer_list[i].name == "mog2" && att.peer_median_ms[i]) {
      mog2_ratio = *att.peer_median_ms[i] / *att.fovea_cpu_median;
    }
  }
  const auto fovea_obj = mean(quality[0].object), fovea_bg = mean(quality[0].background);
  const auto mog2_obj = mean(quality[2].object), mog2_bg = mean(quality[2].background);
  struct Target {
    std::string what;
    bool met;
    std::string measured;
  };
  std::vector<Target> targets;
  // Times: the thread's CPU median (wall median in brackets; equal on a quiet machine).
  auto measured = [](const Row& r) {
    return fmt(r.fovea_cpu_median) + " ms (wall " + fmt(r.fovea.median) + ")";
  };
  targets.push_back({"attention (heuristics) <= 0.3 ms per frame at " + att.frame,
                     *att.fovea_cpu_median <= 0.3, measured(att)});
  targets.push_back({">= 3x faster than MOG2 on the same frames", mog2_ratio && *mog2_ratio >= 3,
                     fmt(mog2_ratio, "%.1fx")});
  targets.push_back({"better than MOG2 on object and background saliency",
                     fovea_obj && mog2_obj && fovea_bg && mog2_bg && *fovea_obj > *mog2_obj &&
                         *fovea_bg < *mog2_bg,
                     "object " + fmt(fovea_obj, "%.2f") + " vs " + fmt(mog2_obj, "%.2f") +
                         ", background " + fmt(fovea_bg, "%.3f") + " vs " + fmt(mog2_bg, "%.3f")});
  targets.push_back({"receiver <= 0.2 ms", *recv.fovea_cpu_median <= 0.2, measured(recv)});
  if (plan_row) {
    targets.push_back(
        {"planner <= 0.05 ms", *plan_row->fovea_cpu_median <= 0.05, measured(*plan_row)});
  }
  targets.push_back({"loop on pre-rendered samples >= 2000 frames/s", replay_cpu_fps >= 2000,
                     fmt(replay_cpu_fps, "%.0f") + " frames per CPU second (wall " +
                         fmt(replay_fps, "%.0f") + " frames/s)"});
  {
    std::string m;
    for (std::size_t i = 0; i < ns_per_px.size(); ++i) {
      m += (i ? ", " : "") + fmt(ns_per_px[i], "%.2f");
    }
    const double growth = ns_per_px.back() / ns_per_px.front();
    targets.push_back({"cost linear in pixels (ns/px per grid; within 25%)",
                       growth <= 1.25 && growth >= 0.75,
                       m + " ns/px (" + fmt(growth, "%.2f") + "x)"});
  }
  std::printf(
      "\nTargets, judged on the thread's CPU time (a loaded shared machine "
      "preempts the wall clock; on a quiet one they agree)\n\n| target | met | "
      "measured |\n|---|---|---|\n");
  nlohmann::json jt = nlohmann::json::array();
  for (const Target& t : targets) {
    std::printf("| %s | %s | %s |\n", t.what.c_str(), t.met ? "yes" : "**no**", t.measured.c_str());
    jt.push_back({{"target", t.what}, {"met", t.met}, {"measured", t.measured}});
  }
  std::printf("\nbench took %.1f s\n", ms_since(wall0) / 1000.0);

  if (!o.json.empty()) {
    nlohmann::json j;
    j["machine"] = {
        {"cpu", cpu_model()}, {"cores", cores}, {"build_type", build_type()}, {"threads", 1}};
    j["repetitions"] = repeat;
    j["quick"] = o.quick;
    nlohmann::json jr = nlohmann::json::array();
    for (const Row& r : rows) {
      nlohmann::json row = {{"stage", r.stage},
                            {"grid", r.frame},
                            {"fovea", to_json(r.fovea)},
                            {"fovea_cpu_median_ms", opt_json(r.fovea_cpu_median)},
                            {"note", r.note}};
      nlohmann::json peers_json = nlohmann::json::object();
      for (std::size_t i = 0; i < r.peer_median_ms.size(); ++i) {
        peers_json[peer_list[i].name] = {{"cpu_median_ms", opt_json(r.peer_median_ms[i])}};
      }
      row["peers"] = peers_json;
      jr.push_back(row);
    }
    j["stages"] = jr;
    j["quality"] = jq;
    j["targets"] = jt;
    write_text_file(o.json, j.dump(2));
    std::printf("wrote %s\n", o.json.c_str());
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand(
      "bench", "time every stage against OpenCV's background subtractors (the benchmark table)");
  cmd->add_flag("--quick", options->quick,
                "scene 0, 24 frames, one repetition, no 1 Mpx size (a smoke test)");
  cmd->add_option("--repeat", options->repeat, "repetitions (default 5, 1 with --quick)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--scenes", options->scenes, "built-in scenes, comma-separated");
  cmd->add_option("--json", options->json, "write the figures as JSON");
  cmd->callback([options] { run_bench(*options); });
}

}  // namespace fovea::app
