#pragma once
// Running a program until it should stop: SIGINT/SIGTERM, a frame count, a duration, or the
// engine's own end, with a periodic report. Used by the `fovea sensor|node|client` commands.

#include <chrono>
#include <functional>
#include <optional>

namespace fovea::runtime {

struct RunLimits {
  std::optional<std::chrono::duration<double>> duration;      ///< stop after this wall time
  std::optional<std::chrono::duration<double>> report_every;  ///< call `report` this often
};

/// Why run_until() returned.
enum class StopReason { signal, done, duration };
const char* to_string(StopReason reason) noexcept;

/// Installs SIGINT and SIGTERM handlers (once per process; they only set a flag) and polls
/// every 20 ms until a signal arrives, `done()` returns true, or the duration has passed;
/// calls `report()` every report_every. Runs on the calling thread.
StopReason run_until(const RunLimits& limits, const std::function<bool()>& done,
                     const std::function<void()>& report);

/// True once SIGINT or SIGTERM has been received (after run_until or install_stop_handlers
/// installed the handlers).
bool stop_requested() noexcept;

/// Installs run_until's SIGINT/SIGTERM handlers without polling, for a loop that checks
/// stop_requested() itself (`fovea run --record`).
void install_stop_handlers();

}  // namespace fovea::runtime
