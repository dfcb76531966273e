#include "fovea/eval/evaluation.hpp"

#include <algorithm>
#include <array>

#include "fovea/core/units.hpp"

namespace fovea::eval {
namespace {

template <typename T, typename F>
Summary summarize_field(const std::vector<T>& items, F field) {
  std::vector<double> values;
  values.reserve(items.size());
  for (const auto& item : items) {
    if (const std::optional<double> v = field(item)) values.push_back(*v);
  }
  return summarize(values);
}

}  // namespace

RunSummary summarize_run(const RunScores& run) {
  RunSummary s;
  s.object_saliency = summarize_field(run.uniform, [](const auto& u) { return u.saliency.object; });
  s.background_saliency =
      summarize_field(run.uniform, [](const auto& u) { return u.saliency.background; });
  s.precision =
      summarize_field(run.uniform, [](const auto& u) { return u.segmentation.precision; });
  s.recall = summarize_field(run.uniform, [](const auto& u) { return u.segmentation.recall; });
  s.iou = summarize_field(run.uniform, [](const auto& u) { return u.segmentation.iou; });
  using Z = ZoomedFrameScore;
  s.increase = summarize_field(run.zoomed, [](const Z& z) { return std::optional(z.increase.achieved); });
  s.max_increase =
      summarize_field(run.zoomed, [](const Z& z) { return std::optional(z.increase.maximum); });
  s.share_of_potential =
      summarize_field(run.zoomed, [](const Z& z) { return std::optional(z.increase.share); });
  s.guaranteed_increase =
      summarize_field(run.zoomed, [](const Z& z) { return std::optional(z.increase.guaranteed); });
  std::vector<double> min_inc, min_share, min_guar;
  std::vector<std::string> names;
  std::vector<std::array<std::vector<double>, 3>> per_object;
  for (const Z& z : run.zoomed) {
    if (z.objects.empty()) continue;
    double a = z.objects.front().increase.achieved, sh = z.objects.front().increase.share;
    double g = z.objects.front().increase.guaranteed;
    for (const ObjectIncrease& o : z.objects) {
      a = std::min(a, o.increase.achieved);
      sh = std::min(sh, o.increase.share);
      g = std::min(g, o.increase.guaranteed);
      auto it = std::find(names.begin(), names.end(), o.name);
      if (it == names.end()) {
        names.push_back(o.name);
        per_object.emplace_back();
        it = names.end() - 1;
      }
      auto& series = per_object[static_cast<std::size_t>(it - names.begin())];
      series[0].push_back(o.increase.achieved);
      series[1].push_back(o.increase.share);
      series[2].push_back(o.increase.guaranteed);
    }
    min_inc.push_back(a);
    min_share.push_back(sh);
    min_guar.push_back(g);
  }
  s.min_object_increase = summarize(min_inc);
  s.min_object_share = summarize(min_share);
  s.min_object_guaranteed = summarize(min_guar);
  for (std::size_t i = 0; i < names.size(); ++i) {
    s.objects.push_back(ObjectSummary{names[i], summarize(per_object[i][0]),
                                      summarize(per_object[i][1]), summarize(per_object[i][2])});
  }
  using U = UnlabelledFrameScore;
  s.salient_share = summarize_field(run.unlabelled, [](const U& u) { return u.salient_share; });
  s.plan_salient = summarize_field(
      run.unlabelled, [](const U& u) { return std::optional(u.plan_salient ? 1.0 : 0.0); });
  s.band_extent_deg = summarize_field(run.unlabelled, [](const U& u) {
    return u.band ? std::optional(rad_to_deg(u.band->extent_rad)) : std::nullopt;
  });
  s.band_lines_per_deg = summarize_field(run.unlabelled, [](const U& u) {
    return u.band ? std::optional(u.band->lines_per_rad * deg_to_rad(1.0)) : std::nullopt;
  });
  s.band_density_gain = summarize_field(run.unlabelled, [](const U& u) {
    return u.band ? std::optional(u.band->density_gain) : std::nullopt;
  });
  std::vector<RecallAtRate> by_rate, by_own;
  std::vector<std::string> recall_names;
  std::vector<std::array<std::vector<double>, 3>> recall_series;
  for (const UniformFrameScore& u : run.uniform) {
    for (const ObjectFrameRecall& o : u.objects) {
      by_rate.push_back({o.range_rate_mps, o.recall.recall});
      by_own.push_back({o.own_range_rate_mps, o.recall.recall});
      auto it = std::find(recall_names.begin(), recall_names.end(), o.name);
      if (it == recall_names.end()) {
        recall_names.push_back(o.name);
        recall_series.emplace_back();
        it = recall_names.end() - 1;
      }
      auto& series = recall_series[static_cast<std::size_t>(it - recall_names.begin())];
      series[0].push_back(o.recall.recall);
      series[1].push_back(o.range_rate_mps);
      series[2].push_back(o.own_range_rate_mps);
    }
  }
  for (std::size_t i = 0; i < recall_names.size(); ++i) {
    s.object_recalls.push_back({recall_names[i], summarize(recall_series[i][0]),
                                summarize(recall_series[i][1]), summarize(recall_series[i][2])});
  }
  s.recall_by_range_rate = direction_recall(by_rate, kLineOfSightMinRateMps);
  s.recall_by_own_motion = direction_recall(by_own, kLineOfSightMinRateMps);
  s.scan_ms = summarize_times(run.times.scan_ms);
  s.receiver_ms = summarize_times(run.times.receiver_ms);
  s.attention_ms = summarize_times(run.times.attention_ms);
  s.planner_ms = summarize_times(run.times.planner_ms);
  return s;
}

}  // namespace fovea::eval
