#include "fovea/runtime/run_control.hpp"

#include <atomic>
#include <csignal>
#include <thread>

namespace fovea::runtime {
namespace {

std::atomic<bool> g_stop{false};  // set by the signal handler only (lock-free, async-signal-safe)

extern "C" void on_stop_signal(int) { g_stop.store(true); }

void install_handlers() {
  static const bool installed = [] {
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    std::signal(SIGPIPE, SIG_IGN);  // a peer that vanished is an error code, not a kill
    return true;
  }();
  (void)installed;
}

}  // namespace

const char* to_string(StopReason reason) noexcept {
  switch (reason) {
    case StopReason::signal:
      return "signal";
    case StopReason::done:
      return "done";
    case StopReason::duration:
      return "duration";
  }
  return "unknown";
}

bool stop_requested() noexcept { return g_stop.load(); }

void install_stop_handlers() { install_handlers(); }

StopReason run_until(const RunLimits& limits, const std::function<bool()>& done,
                     const std::function<void()>& report) {
  install_handlers();
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto next_report = start;
  if (limits.report_every) {
    next_report += std::chrono::duration_cast<Clock::duration>(*limits.report_every);
  }
  for (;;) {
    if (g_stop.load()) return StopReason::signal;
    if (done && done()) return StopReason::done;
    const auto now = Clock::now();
    if (limits.duration && now - start >= *limits.duration) return StopReason::duration;
    if (limits.report_every && report && now >= next_report) {
      report();
      next_report += std::chrono::duration_cast<Clock::duration>(*limits.report_every);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace fovea::runtime
