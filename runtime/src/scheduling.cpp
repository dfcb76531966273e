#include "fovea/runtime/scheduling.hpp"

#include <sched.h>

#include <cerrno>
#include <cstring>

namespace fovea::runtime {

std::string make_current_thread_realtime(int priority) {
  if (priority == 0) return {};
  const std::string what = "SCHED_FIFO priority " + std::to_string(priority);
  if (priority < 0 || priority > kMaxRealtimePriority) {
    return what + ": outside 1.." + std::to_string(kMaxRealtimePriority);
  }
  sched_param param{};
  param.sched_priority = priority;
  // SCHED_RESET_ON_FORK: threads this one creates (OpenCV's TBB workers, say, which spin while
  // idle) start with ordinary scheduling instead of inheriting SCHED_FIFO. pid 0: this thread.
  if (sched_setscheduler(0, SCHED_FIFO | SCHED_RESET_ON_FORK, &param) == 0) return {};
  const int err = errno;
  std::string why = what + ": " + std::strerror(err);
  if (err == EPERM) {
    why += " (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least " +
           std::to_string(priority) + ")";
  }
  return why;
}

}  // namespace fovea::runtime
