#pragma once
// The named methods of `--method` (docs/foveation-step.md) as loop configurations, so that
// the command line and the benchmarks run a method with the same choices.

#include <string>
#include <vector>

#include "fovea/loop/foveation_loop.hpp"

namespace fovea::loop {

/// The method names, the default ("motion") last.
std::vector<std::string> method_names();

/// `base` with the choices of method `name`:
///   paper   the paper's: background model, winner-takes-all, pipelined at depth 1, no
///           refinement, no ego-motion
///   motion  fovea's best for the motion task: the motion-compensated background model,
///           immediate steering, zoom refinement, ego-motion where a source has no odometry
/// Every other field is base's. Throws ConfigError("method", ...) for an unknown name.
LoopConfig apply_method(const std::string& name, LoopConfig base);

}  // namespace fovea::loop
