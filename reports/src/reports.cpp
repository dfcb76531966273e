#include "fovea/reports/reports.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fovea/core/units.hpp"

extern char** environ;

namespace fovea::reports {

using eval::ObjectIncrease;
using eval::ObjectSummary;
using eval::RunSummary;
using eval::Summary;
using eval::TimeSummary;
using eval::UnlabelledFrameScore;
using eval::summarize_run;

namespace {

std::string fixed(std::optional<double> v, int digits) {
  if (!v) return "-";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << *v;
  return out.str();
}

std::string mean_sd(const Summary& s, int digits) {
  if (!s.mean) return "-";
  return fixed(s.mean, digits) + " (" + fixed(s.sd, digits) + ")";
}

std::string percent(const Summary& s) {
  return s.mean ? fixed(100.0 * *s.mean, 0) : std::string("-");
}

nlohmann::json stat_json(const Summary& s) {
  nlohmann::json j;
  j["mean"] = s.mean ? nlohmann::json(*s.mean) : nlohmann::json(nullptr);
  j["sd"] = s.sd ? nlohmann::json(*s.sd) : nlohmann::json(nullptr);
  j["count"] = s.count;
  return j;
}

nlohmann::json time_json(const TimeSummary& t) {
  auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  return {{"median", opt(t.median)}, {"p99", opt(t.p99)}, {"max", opt(t.max)}};
}

nlohmann::json run_json(const RunScores& run, bool has_truth) {
  const RunSummary s = summarize_run(run);
  nlohmann::json j;
  auto metric = [&](const char* key, const Summary& value) {
    j[key] = has_truth ? stat_json(value) : nlohmann::json(nullptr);
  };
  metric("object_saliency", s.object_saliency);
  metric("background_saliency", s.background_saliency);
  metric("precision", s.precision);
  metric("recall", s.recall);
  metric("iou", s.iou);
  metric("increase", s.increase);
  metric("max_increase", s.max_increase);
  metric("share_of_potential", s.share_of_potential);
  metric("guaranteed_increase", s.guaranteed_increase);
  metric("min_object_increase", s.min_object_increase);
  metric("min_object_share", s.min_object_share);
  metric("min_object_guaranteed", s.min_object_guaranteed);
  nlohmann::json objects = nlohmann::json::array();
  for (const ObjectSummary& o : s.objects) {
    objects.push_back({{"name", o.name},
                       {"increase", stat_json(o.increase)},
                       {"share_of_potential", stat_json(o.share_of_potential)},
                       {"guaranteed_increase", stat_json(o.guaranteed_increase)}});
  }
  j["objects"] = has_truth ? objects : nlohmann::json::array();
  const auto directions = [&](const eval::DirectionRecall& d) {
    return nlohmann::json{{"receding", stat_json(d.receding)},
                          {"approaching", stat_json(d.approaching)},
                          {"crossing", stat_json(d.crossing)}};
  };
  const bool per_object = std::any_of(run.uniform.begin(), run.uniform.end(),
                                      [](const auto& u) { return !u.objects.empty(); });
  nlohmann::json recalls = nlohmann::json::array();
  for (const auto& o : s.object_recalls) {
    recalls.push_back({{"name", o.name},
                       {"recall", stat_json(o.recall)},
                       {"range_rate_mps", stat_json(o.range_rate_mps)},
                       {"own_range_rate_mps", stat_json(o.own_range_rate_mps)}});
  }
  j["recall_by_direction"] =
      has_truth && per_object
          ? nlohmann::json{{"min_range_rate_mps", eval::kLineOfSightMinRateMps},
                           {"range_rate", directions(s.recall_by_range_rate)},
                           {"own_motion", directions(s.recall_by_own_motion)},
                           {"objects", recalls}}
          : nlohmann::json(nullptr);
  j["unlabelled"] = {{"salient_share", stat_json(s.salient_share)},
                     {"plan_salient", stat_json(s.plan_salient)},
                     {"band_extent_deg", stat_json(s.band_extent_deg)},
                     {"band_lines_per_deg", stat_json(s.band_lines_per_deg)},
                     {"band_density_gain", stat_json(s.band_density_gain)}};
  j["immediate_plans"] = run.immediate_plans;
  j["late_plans"] = run.late_plans;
  j["scored_uniform_frames"] = run.uniform.size();
  j["scored_zoomed_frames"] = run.zoomed.size();
  j["zoomed_frames_after_warmup"] = run.zoomed_frames_total;
  j["plan_fallbacks"] = run.fallbacks;
  j["time_ms"] = {{"scan", time_json(s.scan_ms)},
                  {"receiver", time_json(s.receiver_ms)},
                  {"attention", time_json(s.attention_ms)},
                  {"planner", time_json(s.planner_ms)}};
  nlohmann::json per_zoomed = nlohmann::json::array();
  for (const auto& z : run.zoomed) {
    per_zoomed.push_back({{"frame", z.frame},
                          {"fallback", z.plan_fallback},
                          {"achieved", z.increase.achieved},
                          {"maximum", z.increase.maximum},
                          {"share", z.increase.share},
                          {"guaranteed", z.increase.guaranteed}});
    if (!z.objects.empty()) {
      nlohmann::json objs = nlohmann::json::array();
      for (const ObjectIncrease& o : z.objects) {
        objs.push_back({{"name", o.name},
                        {"achieved", o.increase.achieved},
                        {"share", o.increase.share},
                        {"guaranteed", o.increase.guaranteed}});
      }
      per_zoomed.back()["objects"] = objs;
    }
  }
  j["zoomed"] = per_zoomed;
  return j;
}

std::string quote_gnuplot(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += "''";
    else out += c;
  }
  return out + "'";
}

}  // namespace

std::string table2_markdown(const std::vector<SourceEvaluation>& sources) {
  std::ostringstream out;
  out << "| Seq. | Obj.sal | Bckgr.sal | Fr.r.incr | Max | %w | %wo | IoU w | IoU wo | Guar.incr |\n"
      << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& src : sources) {
    const RunSummary w = summarize_run(src.with_heuristics);
    const RunSummary wo = summarize_run(src.without_heuristics);
    out << "| " << src.name << " | " << mean_sd(w.object_saliency, 2) << " | "
        << mean_sd(w.background_saliency, 3) << " | " << mean_sd(w.increase, 1) << " | "
        << fixed(w.max_increase.mean, 1) << " | " << percent(w.share_of_potential) << " | "
        << percent(wo.share_of_potential) << " | " << fixed(w.iou.mean, 2) << " | "
        << fixed(wo.iou.mean, 2) << " | " << mean_sd(w.guaranteed_increase, 1) << " |\n";
  }
  return out.str();
}

std::string unlabelled_markdown(const std::vector<SourceEvaluation>& sources) {
  std::ostringstream out;
  out << "| Seq. | Truth | Salient share | Plans salient % | Band deg | Lines/deg on band "
         "| Density gain | Fallbacks | Salient share wo | Plans salient % wo |\n"
      << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& src : sources) {
    const RunSummary w = summarize_run(src.with_heuristics);
    const RunSummary wo = summarize_run(src.without_heuristics);
    out << "| " << src.name << " | " << (src.has_truth ? "yes" : "no") << " | "
        << mean_sd(w.salient_share, 3) << " | " << percent(w.plan_salient) << " | "
        << mean_sd(w.band_extent_deg, 1) << " | " << mean_sd(w.band_lines_per_deg, 1) << " | "
        << mean_sd(w.band_density_gain, 1) << " | " << src.with_heuristics.fallbacks << " | "
        << mean_sd(wo.salient_share, 3) << " | " << percent(wo.plan_salient) << " |\n";
  }
  return out.str();
}

std::string direction_markdown(const std::vector<SourceEvaluation>& sources) {
  std::ostringstream out;
  out << "| Seq. | Receding | Approaching | Crossing | Own motion away | Own motion towards "
         "| Own motion across |\n|---|---|---|---|---|---|---|\n";
  const auto cell = [](const Summary& s) {
    return s.mean ? fixed(s.mean, 2) + " (n " + std::to_string(s.count) + ")" : std::string("-");
  };
  for (const auto& src : sources) {
    const RunSummary w = summarize_run(src.with_heuristics);
    const auto& r = w.recall_by_range_rate;
    const auto& o = w.recall_by_own_motion;
    out << "| " << src.name << " | " << cell(r.receding) << " | " << cell(r.approaching) << " | "
        << cell(r.crossing) << " | " << cell(o.receding) << " | " << cell(o.approaching) << " | "
        << cell(o.crossing) << " |\n";
  }
  return out.str();
}

std::string timing_markdown(const std::vector<SourceEvaluation>& sources) {
  std::ostringstream out;
  out << "| Seq. | Receiver ms (med / p99) | Attention ms (med / p99) | Planner ms (med / p99) "
         "| Simulator ms (med) |\n|---|---|---|---|---|\n";
  for (const auto& src : sources) {
    const RunSummary w = summarize_run(src.with_heuristics);
    out << "| " << src.name << " | " << fixed(w.receiver_ms.median, 3) << " / "
        << fixed(w.receiver_ms.p99, 3) << " | " << fixed(w.attention_ms.median, 3) << " / "
        << fixed(w.attention_ms.p99, 3) << " | " << fixed(w.planner_ms.median, 3) << " / "
        << fixed(w.planner_ms.p99, 3) << " | " << fixed(w.scan_ms.median, 2) << " |\n";
  }
  return out.str();
}

nlohmann::json to_json(const SourceEvaluation& source) {
  return {{"name", source.name},
          {"frames", source.frames},
          {"warmup_frames", source.warmup_frames},
          {"has_truth", source.has_truth},
          {"attention", source.attention},
          {"planner", source.planner},
          {"with_heuristics", run_json(source.with_heuristics, source.has_truth)},
          {"without_heuristics", run_json(source.without_heuristics, source.has_truth)}};
}

void run_gnuplot(const std::filesystem::path& script) {
  const std::string script_path = script.string();
  char* argv[] = {const_cast<char*>("gnuplot"), const_cast<char*>(script_path.c_str()), nullptr};
  pid_t pid = 0;
  if (posix_spawnp(&pid, "gnuplot", nullptr, nullptr, argv, environ) != 0) {
    throw FigureError("cannot start gnuplot for " + script_path +
                      " (install Debian's gnuplot-nox)");
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw FigureError("gnuplot failed on " + script_path);
  }
}

void write_figure5(const std::filesystem::path& png, const RunScores& run,
                   const std::string& title) {
  std::filesystem::path data = png;
  data.replace_extension(".dat");
  {
    std::ofstream out(data);
    out << "# frame maximum achieved guaranteed\n";
    for (const auto& z : run.zoomed) {
      out << z.frame << ' ' << z.increase.maximum << ' ' << z.increase.achieved << ' '
          << z.increase.guaranteed << '\n';
    }
    if (!out) throw FigureError("cannot write " + data.string());
  }
  // The salient plans' bands, by the uniform frame they were planned from.
  std::filesystem::path bands = png;
  bands.replace_extension(".bands.dat");
  {
    std::ofstream out(bands);
    out << "# uniform_frame density_gain band_extent_deg\n";
    for (const auto& u : run.unlabelled) {
      if (u.band) {
        out << u.frame << ' ' << u.band->density_gain << ' ' << rad_to_deg(u.band->extent_rad)
            << '\n';
      }
    }
    if (!out) throw FigureError("cannot write " + bands.string());
  }
  std::filesystem::path script = png;
  script.replace_extension(".gp");
  {
    std::ofstream out(script);
    out << "set terminal pngcairo size 900,500 font 'sans,11'\n"
        << "set output " << quote_gnuplot(png.string()) << "\n"
        << "set title " << quote_gnuplot(title) << "\n"
        << "set xlabel 'sensor frame'\nset ylabel 'frame-rate increase'\n"
        << "set yrange [0:*]\nset grid\nset key bottom right opaque box\n";
    const bool any_band =
        std::any_of(run.unlabelled.begin(), run.unlabelled.end(),
                    [](const UnlabelledFrameScore& u) { return u.band.has_value(); });
    if (run.zoomed.empty() && any_band) {
      // No labels: the planned line-density gain on each band and the band's extent.
      out << "set ylabel 'line-density gain on the band'\nset y2label 'band extent (deg)'\n"
          << "set y2range [0:*]\nset ytics nomirror\nset y2tics\n"
          << "plot " << quote_gnuplot(bands.string())
          << " using 1:2 with linespoints lc rgb '#00a000' pt 7 ps 0.6 "
             "title 'density gain (planned)', \\\n"
          << "     '' using 1:3 axes x1y2 with lines lc rgb '#6060ff' dt 2 "
             "title 'band extent'\n";
    } else if (run.zoomed.empty()) {
      // Fixed ranges: gnuplot cannot autoscale a plot without points.
      out << "set label 1 'no zoomed frame showed a moving object and no plan found a region' "
             "at graph 0.5,0.5 center\nset yrange [0:1]\n"
          << "plot [0:1] NaN notitle\n";
    } else {
      out << "plot " << quote_gnuplot(data.string())
          << " using 1:2 with linespoints lc rgb 'red' pt 7 ps 0.6 title 'maximum possible', \\\n"
          << "     '' using 1:3 with linespoints lc rgb '#00a000' pt 7 ps 0.6 title 'achieved', \\\n"
          << "     '' using 1:4 with lines lc rgb '#6060ff' dt 2 title 'guaranteed (worst gap)'\n";
    }
    if (!out) throw FigureError("cannot write " + script.string());
  }
  run_gnuplot(script);
}

void write_plan_plot(const std::filesystem::path& png, const MirrorPlan& plan,
                     const ScanGeometry& geometry, const std::string& title) {
  std::filesystem::path data = png;
  data.replace_extension(".dat");
  {
    std::ofstream out(data);
    out << "# time_ms elevation_deg (the mirror holds each line for one line period)\n";
    for (std::size_t l = 0; l < plan.elevation_rad.size(); ++l) {
      const double t0 = 1e3 * (geometry.line_start_s(0, static_cast<int>(l)));
      const double el = rad_to_deg(plan.elevation_rad[l]);
      out << t0 << ' ' << el << '\n' << t0 + 1e3 * geometry.line_period_s() << ' ' << el << '\n';
    }
    if (!out) throw FigureError("cannot write " + data.string());
  }
  std::filesystem::path script = png;
  script.replace_extension(".gp");
  {
    std::ofstream out(script);
    const double top = rad_to_deg(geometry.field_band().top_rad);
    const double bottom = rad_to_deg(geometry.field_band().bottom_rad);
    out << "set terminal pngcairo size 420,300 font 'sans,9'\n"
        << "set output " << quote_gnuplot(png.string()) << "\n"
        << "set title " << quote_gnuplot(title) << "\n"
        << "set xlabel 'time in frame (ms)'\nset ylabel 'elevation (deg)'\n"
        << "set yrange [" << bottom << ":" << top << "]\nset xrange [0:"
        << 1e3 * geometry.frame_period_s() << "]\nset grid\n"
        << "plot " << quote_gnuplot(data.string())
        << " using 1:2 with lines lc rgb '#0060c0' lw 1.5 notitle\n";
    if (!out) throw FigureError("cannot write " + script.string());
  }
  run_gnuplot(script);
}

}  // namespace fovea::reports
