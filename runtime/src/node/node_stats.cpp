// NodeStats rendered: the one-paragraph summary `fovea node` prints and the JSON of --stats-json
// (docs/protocol.md, "Statistics").

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "fovea/runtime/node.hpp"
#include "stats_json.hpp"

namespace fovea::runtime {

std::string format_stats(const NodeStats& s) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "node: %llu frames (%llu uniform, %llu zoomed: %llu with plan, %llu fallback), %llu "
      "incomplete; plans %llu computed / %llu sent / %llu acked / %llu rejected / %llu for a "
      "lost link; deadline misses %llu (not sent %llu, late %llu, attention drops %llu); clients "
      "%llu now (%llu subscribed) / %llu total, frames "
      "%llu offered / %llu delivered / %llu dropped / %llu discarded; rejected messages %llu; "
      "sensor %s, %llu connects",
      static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.uniform_frames),
      static_cast<unsigned long long>(s.zoomed_frames),
      static_cast<unsigned long long>(s.zoomed_with_plan),
      static_cast<unsigned long long>(s.zoomed_fallback),
      static_cast<unsigned long long>(s.incomplete_frames),
      static_cast<unsigned long long>(s.plans_computed),
      static_cast<unsigned long long>(s.plans_sent), static_cast<unsigned long long>(s.plans_acked),
      static_cast<unsigned long long>(s.plans_rejected),
      static_cast<unsigned long long>(s.plans_not_sent_unlinked),
      static_cast<unsigned long long>(s.deadline_misses),
      static_cast<unsigned long long>(s.plans_not_sent_late),
      static_cast<unsigned long long>(s.plans_rejected_late),
      static_cast<unsigned long long>(s.attention_drops),
      static_cast<unsigned long long>(s.clients_connected),
      static_cast<unsigned long long>(s.clients_subscribed),
      static_cast<unsigned long long>(s.clients_total),
      static_cast<unsigned long long>(s.frames_offered),
      static_cast<unsigned long long>(s.frames_delivered),
      static_cast<unsigned long long>(s.frames_dropped),
      static_cast<unsigned long long>(s.frames_discarded),
      static_cast<unsigned long long>(s.rejected_messages),
      s.sensor.connected ? "connected" : "not connected",
      static_cast<unsigned long long>(s.sensor.connects));
  std::string lost;
  if (s.frames_lost > 0) lost = "; " + std::to_string(s.frames_lost) + " frames lost";
  if (s.clock_anomalies > 0) {
    lost +=
        "; " + std::to_string(s.clock_anomalies) + " batches with timestamps outside their slot";
  }
  if (s.immediate_on_time + s.immediate_fell_back + s.immediate_missed +
          s.immediate_unanswered > 0) {
    lost += "; immediate steering: " + std::to_string(s.immediate_on_time) + " on time / " +
            std::to_string(s.immediate_fell_back) + " fell back / " +
            std::to_string(s.immediate_missed) + " missed";
    if (s.immediate_unanswered > 0) {
      lost += " / " + std::to_string(s.immediate_unanswered) + " unanswered";
    }
  }
  if (!s.last_rejected.empty()) lost += "; last rejected: " + s.last_rejected;
  if (!s.realtime_error.empty()) lost += "; real-time scheduling refused: " + s.realtime_error;
  return std::string(buf) + lost + "\n  data receiver     " + format_summary(s.receiver_ms) +
         "\n  attention         " + format_summary(s.attention_ms) + "\n  planner           " +
         format_summary(s.planner_ms) + "\n  sensor control    " +
         format_summary(s.control_cycle_ms) + "\n  plan latency      " +
         format_summary(s.plan_latency_ms) + "\n  plan turnaround   " +
         format_summary(s.plan_turnaround_ms) + "\n  network interface " +
         format_summary(s.network_ms);
}

std::string to_json(const NodeStats& s) {
  using detail::summary_json;
  nlohmann::json j;
  j["frames"] = {{"total", s.frames},
                 {"uniform", s.uniform_frames},
                 {"zoomed", s.zoomed_frames},
                 {"zoomed_with_plan", s.zoomed_with_plan},
                 {"zoomed_fallback", s.zoomed_fallback},
                 {"incomplete", s.incomplete_frames},
                 {"missing_samples", s.missing_samples}};
  j["plans"] = {{"computed", s.plans_computed},
                {"sent", s.plans_sent},
                {"not_sent_unlinked", s.plans_not_sent_unlinked},
                {"refined", s.plans_refined},
                {"acked", s.plans_acked},
                {"rejected", s.plans_rejected}};
  j["deadline_misses"] = {{"total", s.deadline_misses},
                          {"not_sent_late", s.plans_not_sent_late},
                          {"rejected_late", s.plans_rejected_late},
                          {"attention_drops", s.attention_drops}};
  j["immediate"] = {{"on_time", s.immediate_on_time},
                    {"fell_back", s.immediate_fell_back},
                    {"missed", s.immediate_missed},
                    {"unanswered", s.immediate_unanswered}};
  j["clients"] = {{"connected", s.clients_connected},
                  {"subscribed", s.clients_subscribed},
                  {"total", s.clients_total},
                  {"frames_offered", s.frames_offered},
                  {"frames_delivered", s.frames_delivered},
                  {"frames_dropped", s.frames_dropped},
                  {"frames_discarded", s.frames_discarded},
                  {"inputs_accepted", s.inputs_accepted},
                  {"inputs_refused", s.inputs_refused}};
  j["sensor"] = {{"connected", s.sensor.connected},
                 {"connects", s.sensor_connects},
                 {"disconnects", s.sensor_disconnects},
                 {"last_error", s.sensor.last_error}};
  j["rejected_messages"] = s.rejected_messages;
  j["stray_samples"] = s.stray_samples;
  j["frames_lost"] = s.frames_lost;
  j["clock_anomalies"] = s.clock_anomalies;
  j["last_rejected"] = s.last_rejected;
  j["realtime"] = s.realtime;
  j["realtime_error"] = s.realtime_error;
  j["timing_ms"] = {{"data_receiver", summary_json(s.receiver_ms)},
                    {"attention", summary_json(s.attention_ms)},
                    {"planner", summary_json(s.planner_ms)},
                    {"sensor_control_cycle", summary_json(s.control_cycle_ms)},
                    {"plan_latency", summary_json(s.plan_latency_ms)},
                    {"plan_turnaround", summary_json(s.plan_turnaround_ms)},
                    {"network_interface", summary_json(s.network_ms)}};
  return j.dump(2);
}

}  // namespace fovea::runtime
