// `fovea import FILE.mcap DIR --topic T`: PointCloud2 messages of an MCAP recording into a range
// sequence. Option parsing only; the work is import_mcap() (mcap_import.cpp), the projection
// fovea::cloud's.

#include <chrono>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "mcap_import.hpp"
#include "recording.hpp"

namespace fovea::app {
namespace {

struct ImportArgs {
  std::string source;
  std::string folder;
  std::string topic;
  McapImportOptions options;
};

void run_import(const ImportArgs& a) {
  if (!is_mcap_path(a.source)) {
    throw CLI::ValidationError("source", "'" + a.source + "' is not a FILE.mcap");
  }
  if (a.topic.empty()) throw CLI::ValidationError("--topic", "an MCAP source needs --topic");
  const auto t0 = std::chrono::steady_clock::now();
  const McapImportSummary s = import_mcap(a.source, a.folder, a.topic, a.options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const cloud::ProjectionConfig& p = s.projection;
  const cloud::ProjectionStats& st = s.stats;
  std::printf("imported %zu PointCloud2 messages of %s from %s into %s in %.2f s\n", s.sweeps,
              a.topic.c_str(), a.source.c_str(), a.folder.c_str(), seconds);
  std::printf("  frame         %s\n", s.frame_id.c_str());
  std::printf("  data          elevation %.2f .. %.2f deg, azimuth coverage %.0f%%, max range %.2f m%s\n",
              s.extent.el_min_deg, s.extent.el_max_deg, 100.0 * s.extent.azimuth_coverage(),
              s.extent.range_max_m, s.extent.has_intensity ? ", intensity" : "");
  std::printf("  window        %g x %g deg centred at az %g el %g deg\n", p.fov_h_deg, p.fov_v_deg,
              p.az_center_deg, p.el_center_deg);
  std::printf("  image         %d x %d, range unit %g m, max range %g m\n", p.width, p.height,
              p.range_unit_m, p.max_range_m);
  std::printf("  frame rate    %g Hz (%s)\n", s.frame_rate_hz, s.frame_rate_source.c_str());
  const double n = st.points > 0 ? 100.0 / static_cast<double>(st.points) : 0.0;
  std::printf("  points        %zu: %zu pixels (%.1f%%), %zu behind a nearer return (%.1f%%), "
              "%zu outside the window (%.1f%%)\n",
              st.points, st.projected, n * st.projected, st.occluded, n * st.occluded, st.outside,
              n * st.outside);
  std::printf("  dropped       %zu non-finite points (organised clouds' no-returns), %zu at range "
              "0, %zu beyond max range\n",
              s.non_finite, st.zero_range, st.beyond_max);
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  McapImportOptions& o = a->options;
  cloud::ProjectionRequest& r = o.projection;
  auto* cmd = app.add_subcommand(
      "import", "convert the PointCloud2 messages of an MCAP file (--topic) into a range sequence; "
                "unset options are derived from the data");
  cmd->add_option("source", a->source, "FILE.mcap")->required();
  cmd->add_option("folder", a->folder, "output range-sequence folder")->required();
  cmd->add_option("--topic", a->topic, "MCAP: the sensor_msgs/msg/PointCloud2 topic to import");
  cmd->add_option("--fov-h", r.fov_h_deg,
                  "horizontal field, deg (default: 90 for a full revolution, else the data's)");
  cmd->add_option("--fov-v", r.fov_v_deg, "vertical field, deg (default: the data's elevation extent)");
  cmd->add_option("--az-center", r.az_center_deg, "azimuth of the field's centre, deg (0 = forward, + = left)");
  cmd->add_option("--el-center", r.el_center_deg, "elevation of the field's centre, deg (default: the data's)");
  cmd->add_option("--width", r.width, "columns");
  cmd->add_option("--height", r.height, "rows, evenly spaced (default: fov-v / res-v)");
  cmd->add_option("--res-h", r.resolution_h_deg, "degrees per column, instead of --width");
  cmd->add_option("--res-v", r.resolution_v_deg, "degrees per row, instead of --height");
  cmd->add_option("--rows", r.rows, "even: evenly spaced rows; lasers: one row per laser ring")
      ->capture_default_str();
  cmd->add_option("--range-unit", r.range_unit_m, "metres per PNG count (default: fitting the largest range)");
  cmd->add_option("--max-range", r.max_range_m, "metres; farther returns are dropped (default: the data's)");
  cmd->add_option("--intensity-scale", r.intensity_full_scale, "intensity value stored as 1");
  cmd->add_option("--frame-rate", o.frame_rate_hz, "sweeps per second (default: from the header stamps)");
  cmd->add_option("--name", o.name, "sequence name (default: the file's name)");
  cmd->add_option("--camera-motion", o.camera_motion, "static or moving (informative)")
      ->capture_default_str();
  cmd->add_option("--intensity-bits", o.intensity_bits, "8 or 16")->capture_default_str();
  cmd->add_flag("--overwrite", o.overwrite, "replace a sequence already in the folder");
  cmd->callback([a] { run_import(*a); });
}

}  // namespace fovea::app
