#include "fovea/eval/evaluation.hpp"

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
  s.scan_ms = summarize_times(run.times.scan_ms);
  s.receiver_ms = summarize_times(run.times.receiver_ms);
  s.attention_ms = summarize_times(run.times.attention_ms);
  s.planner_ms = summarize_times(run.times.planner_ms);
  return s;
}

}  // namespace fovea::eval
