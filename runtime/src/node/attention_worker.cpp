#include "node/attention_worker.hpp"

#include <exception>
#include <optional>

namespace fovea::runtime::detail {

AttentionWorker::AttentionWorker(NodeShared& shared, ClientHub& clients,
                                 std::function<void(OutgoingPlans&&)> to_sensor)
    : shared_(shared), clients_(clients), to_sensor_(std::move(to_sensor)) {}

AttentionWorker::~AttentionWorker() { stop(); }

void AttentionWorker::start(int priority) {
  thread_ = std::thread([this, priority] {
    shared_.become_realtime(priority);
    run();
  });
}

void AttentionWorker::stop() {
  {
    std::lock_guard lock(queue_mutex_);
    queue_closed_ = true;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void AttentionWorker::submit(AttentionJob&& job) {
  bool dropped = false;
  {
    std::lock_guard lock(queue_mutex_);
    if (queue_.size() >= shared_.config.attention_queue_frames) {
      queue_.pop_front();
      dropped = true;
    }
    queue_.push_back(std::move(job));
  }
  queue_cv_.notify_one();
  if (dropped) {
    shared_.locked([&] {
      ++shared_.counters.attention_drops;
      ++shared_.counters.deadline_misses;
    });
  }
}

void AttentionWorker::run() {
  SteeringSettings settings;
  {
    std::lock_guard lock(shared_.mutex);
    settings = shared_.in_use;
  }
  std::optional<loop::FoveationStep> step;
  try {
    step.emplace(shared_.config.loop);
  } catch (const std::exception&) {
    return;  // validated at construction; cannot happen
  }
  std::uint64_t step_session = 0;
  SaliencyMap map;
  for (;;) {
    AttentionJob job;
    {
      std::unique_lock lock(queue_mutex_);
      queue_cv_.wait(lock, [this] { return queue_closed_ || !queue_.empty(); });
      if (queue_closed_) return;
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    process(*step, job, settings, step_session, map);
  }
}

void AttentionWorker::process(loop::FoveationStep& step, AttentionJob& job,
                              SteeringSettings& settings, std::uint64_t& step_session,
                              SaliencyMap& map) {
  const std::uint64_t frame_number = job.frame.number;
  // User input accepted since the last uniform frame applies from this one.
  std::optional<std::pair<SteeringSettings, std::uint32_t>> change;
  {
    std::lock_guard lock(shared_.mutex);
    change.swap(shared_.pending);
  }
  bool input_changed = false;
  if (change) {
    const SteeringSettings& next = change->first;
    try {
      step.reconfigure(next.attention, next.planner);
      if (next.roi_active) {
        step.set_user_band(next.roi, next.roi_frames);
      } else {
        step.clear_user_band();
      }
      settings = next;
      std::lock_guard lock(shared_.mutex);
      shared_.in_use = settings;
      shared_.in_force = input_state_of(settings, change->second, frame_number);
      input_changed = true;
    } catch (const std::exception&) {
      // decide_steering validated it; keep the current settings if construction fails
    }
  }
  if (job.session != step_session) {  // a new sensor session numbers frames anew
    step.restart_refinement();
    step.restart_ego_motion();
    step_session = job.session;
  }
  if (job.zoomed) step.observe_zoomed(*job.zoomed);
  loop::StepPlans plans = step.plan_uniform(job.frame, job.geometry, map);
  shared_.attention_ms.record(plans.attention_ms);
  shared_.planner_ms.record(plans.planner_ms);
  if (plans.user_band) {
    if (plans.band_ended) {
      settings.roi_active = false;  // the band has run its course
      settings.roi_frames = 0;
      std::lock_guard lock(shared_.mutex);
      shared_.in_use = settings;
      shared_.accepted_settings.roi_active = false;
      shared_.in_force.roi_active = false;
      shared_.in_force.roi_frames_left = 0;
      input_changed = true;
    } else if (step.user_band() && step.user_band()->frames_left > 0) {
      settings.roi_frames = step.user_band()->frames_left;
      std::lock_guard lock(shared_.mutex);
      shared_.in_force.roi_frames_left = settings.roi_frames;
    }
  }
  if (plans.plan.refined_ends > 0) shared_.locked([&] { ++shared_.counters.plans_refined; });
  if (shared_.config.observer) {
    NodeObservation seen;
    seen.frame = &job.frame;
    seen.geometry = &job.geometry;
    seen.saliency = &map;
    seen.plan = &plans.plan;
    seen.plan_target = plans.target;
    seen.attention_ms = plans.attention_ms;
    seen.planner_ms = plans.planner_ms;
    shared_.observe(seen);
  }
  shared_.locked([&] { ++shared_.counters.plans_computed; });

  const auto region_of = [&](const planner::PlanResult& p, std::uint64_t target) {
    auto roi = std::make_shared<protocol::RegionOfInterest>();
    roi->uniform_frame = frame_number;
    roi->target_frame = target;
    roi->plan_sequence = p.plan.sequence;
    roi->source = plans.user_band ? protocol::RoiSource::user : protocol::RoiSource::attention;
    roi->salient = p.salient;
    roi->regions = p.regions;
    return roi;
  };
  OutgoingPlans out;
  out.session = job.session;
  out.last_sample = job.last_sample_received;
  out.target = plans.target;
  out.roi = region_of(plans.plan, plans.target);
  out.plan = std::move(plans.plan.plan);
  if (plans.immediate) {
    out.immediate_target = plans.immediate_target;
    out.immediate_roi = region_of(*plans.immediate, plans.immediate_target);
    out.immediate = std::move(plans.immediate->plan);
  }
  to_sensor_(std::move(out));
  auto saliency = std::make_shared<const Bytes>();
  if (auto bytes = encode_shared(protocol::Message{protocol::SaliencyMessage{map}})) {
    saliency = bytes;
  }
  std::shared_ptr<const Bytes> input_bytes;
  if (input_changed) {
    protocol::InputInForce m;
    {
      std::lock_guard lock(shared_.mutex);
      m.state = shared_.in_force;
    }
    input_bytes = encode_shared(protocol::Message{m});
  }
  clients_.post_attention(std::move(saliency), std::move(input_bytes), frame_number);
}

}  // namespace fovea::runtime::detail
