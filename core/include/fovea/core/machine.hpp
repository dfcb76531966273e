#pragma once
// What a benchmark or report says it ran on: the CPU model and the load average (Linux /proc).

#include <string>

namespace fovea {

/// The first "model name" of /proc/cpuinfo, e.g. "AMD EPYC 7B13"; "unknown" without one.
std::string cpu_model();

/// /proc/loadavg's 1, 5 and 15 minute averages as written there, e.g. "2.36 2.32 2.95";
/// "unknown" when it cannot be read.
std::string load_average();

}  // namespace fovea
