#pragma once
// Real-time scheduling for the threads on the deadline path.
//
// On a machine whose cores are shared (the sensor simulator, the robot client, a build), a
// thread woken by a sample batch or a finished frame waits for a core behind whatever runs:
// the paper's plan deadline holds, but the plan latency's tail grows to 10-20 ms. Under
// SCHED_FIFO the woken thread preempts ordinary threads at once. fovea's deadline-path
// threads block on I/O or a queue between short bursts (attention ~0.4 ms per frame), so
// they cannot monopolise a core; the kernel's RT throttling (sched_rt_runtime_us) bounds
// them anyway.

#include <string>

namespace fovea::runtime {

/// The largest SCHED_FIFO priority fovea accepts (Linux allows 1..99; above 50 would compete
/// with kernel threads on some systems).
inline constexpr int kMaxRealtimePriority = 49;

/// Puts the calling thread under SCHED_FIFO at `priority` (1..kMaxRealtimePriority); 0 leaves
/// it as it is. Returns "" on success, otherwise why not, e.g. "SCHED_FIFO priority 20:
/// Operation not permitted (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least 20)".
/// Never throws; the thread keeps its old policy on failure. Threads it creates afterwards get
/// ordinary scheduling (SCHED_RESET_ON_FORK), not SCHED_FIFO.
std::string make_current_thread_realtime(int priority);

}  // namespace fovea::runtime
