#pragma once
// PNG panels of frames for people to look at (preview, run --png).

#include <filesystem>

#include "fovea/core/frame.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::app {

/// Range (colour-mapped), intensity and truth outline of a frame, side by side, captioned.
/// Rows are drawn as scanned (a zoomed frame's region of interest magnified), pixels square.
cv::Mat3b frame_panel(const Frame& frame, double fov_h_rad, double fov_v_rad,
                      double max_range_m, const std::string& caption);

/// One loop step as a PNG named <folder>/<source>_<frame>.png (uniform: + saliency).
void write_step_png(const std::filesystem::path& folder, const loop::SourceSpec& spec,
                    const loop::StepResult& step, const ScanGeometry& geometry);

/// Writes `image` or throws std::runtime_error naming the file.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace fovea::app
