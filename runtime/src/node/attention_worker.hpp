#pragma once
// The node's attention worker: the attention thread and its bounded latest-wins queue of
// uniform frames (attention_queue_frames; a frame dropped unplanned is a deadline miss). For
// each frame it applies the user input accepted since the last one, runs loop::FoveationStep
// (refinement, attention, the pipelined plan and, with immediate steering, the candidate for
// the very next zoomed frame, the user's band) and hands the plans to the sensor link, which
// judges each against its deadline, sends it and counts it (on time / fell back / missed), and
// the saliency map and region of interest to the client hub.
// submit() and stop() may be called from any thread; the rest runs on the attention thread.

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "fovea/loop/foveation_step.hpp"
#include "node/client_hub.hpp"
#include "node/node_state.hpp"

namespace fovea::runtime::detail {

class AttentionWorker {
 public:
  /// `to_sensor` takes each frame's plans (it posts them to the sensor link's thread).
  AttentionWorker(NodeShared& shared, ClientHub& clients,
                  std::function<void(OutgoingPlans&&)> to_sensor);
  ~AttentionWorker();  ///< stops

  /// Starts the attention thread at `priority` (0: ordinary scheduling).
  void start(int priority);
  /// Closes the queue and joins the thread. Idempotent.
  void stop();
  /// Queues a uniform frame; when the queue is full the oldest is dropped (and counted).
  void submit(AttentionJob&& job);

 private:
  void run();
  /// Plans `job`'s frame with `step` and hands the results on.
  void process(loop::FoveationStep& step, AttentionJob& job, SteeringSettings& settings,
               std::uint64_t& step_session, SaliencyMap& map);

  NodeShared& shared_;
  ClientHub& clients_;
  std::function<void(OutgoingPlans&&)> to_sensor_;
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<AttentionJob> queue_;
  bool queue_closed_ = false;
  std::thread thread_;
};

}  // namespace fovea::runtime::detail
