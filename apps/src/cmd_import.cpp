// `fovea import SRC DIR`: a folder of lidar sweeps (PCD, PLY, KITTI .bin), or the PointCloud2
// messages of one topic of an MCAP file (SRC ending in .mcap, --topic), into a range sequence.
// Option parsing only; the work is fovea::cloud::import_folder and import_mcap
// (mcap_import.cpp).

#include <chrono>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "fovea/cloud/import.hpp"
#include "mcap_import.hpp"
#include "recording.hpp"

namespace fovea::app {
namespace {

struct ImportArgs {
  std::string source;
  std::string folder;
  cloud::ImportOptions options;
  std::string poses, timestamps;
  std::string topic;  ///< MCAP sources: the PointCloud2 topic
};

// The data and lasers lines of either importer's summary.
template <typename Summary>
void print_data_and_lasers(const Summary& s) {
  std::printf("  data          elevation %.2f .. %.2f deg, azimuth coverage %.0f%%, max range %.2f m%s\n",
              s.extent.el_min_deg, s.extent.el_max_deg, 100.0 * s.extent.azimuth_coverage(),
              s.extent.range_max_m, s.extent.has_intensity ? ", intensity" : "");
  if (s.laser_rows_found > 0)
    std::printf("  lasers        %zu distinct rings in the first sweep%s\n", s.laser_rows_found,
                s.rings_from_scan_order ? " (from the scan order: no ring field)" : "");
  else
    std::printf("  lasers        no distinct rings in the first sweep (only --rows even)\n");
  if (s.sweeps_without_scan_rings > 0)
    std::printf("  lasers        %zu sweeps whose scan order showed no rings (nearest row)\n",
                s.sweeps_without_scan_rings);
}

void print_mcap_import(const ImportArgs& a, const McapImportSummary& s, double seconds) {
  const cloud::ProjectionConfig& p = s.projection;
  const cloud::ProjectionStats& st = s.stats;
  std::printf("imported %zu PointCloud2 messages of %s from %s into %s in %.2f s\n", s.sweeps,
              a.topic.c_str(), a.source.c_str(), a.folder.c_str(), seconds);
  std::printf("  frame         %s\n", s.frame_id.c_str());
  print_data_and_lasers(s);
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

void run_import(ImportArgs a) {
  if (!a.poses.empty()) a.options.poses = a.poses;
  if (!a.timestamps.empty()) a.options.timestamps = a.timestamps;
  const auto t0 = std::chrono::steady_clock::now();
  if (is_mcap_path(a.source)) {
    if (a.topic.empty()) throw CLI::ValidationError("--topic", "an MCAP source needs --topic");
    const McapImportSummary s = import_mcap(a.source, a.folder, a.topic, a.options);
    print_mcap_import(a, s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return;
  }
  if (!a.topic.empty()) throw CLI::ValidationError("--topic", "only for an MCAP source (FILE.mcap)");
  const cloud::ImportSummary s = cloud::import_folder(a.source, a.folder, a.options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const cloud::ProjectionConfig& p = s.projection;
  const cloud::ProjectionStats& st = s.stats;
  std::fflush(stdout);
  if (s.padded_files > 0)
    std::fprintf(stderr,
                 "fovea import: warning: %zu of %zu sweeps end in zero padding after their data "
                 "(%zu bytes in all, accepted), e.g. %s\n",
                 s.padded_files, s.sweeps, s.padding_bytes, s.first_padded.string().c_str());
  std::printf("imported %zu %s sweeps from %s into %s in %.2f s\n", s.sweeps,
              cloud::to_string(s.format), a.source.c_str(), a.folder.c_str(), seconds);
  std::printf("  layout        %s\n", cloud::describe(s.layout).c_str());
  if (!s.ignored.empty())
    std::printf("  ignored       %zu files that are not sweeps (e.g. %s)\n", s.ignored.size(),
                s.ignored.front().filename().string().c_str());
  print_data_and_lasers(s);
  std::printf("  window        %g x %g deg centred at az %g el %g deg\n", p.fov_h_deg, p.fov_v_deg,
              p.az_center_deg, p.el_center_deg);
  std::printf("  image         %d x %d (%.3f deg per column, %s rows), range unit %g m, max range %g m\n",
              p.width, p.height, p.fov_h_deg / p.width,
              p.row_elevation_deg.empty() ? "evenly spaced" : "one per laser (lines/)",
              p.range_unit_m, p.max_range_m);
  if (s.extent.has_intensity)
    std::printf("  intensity     full scale %g\n", p.intensity_full_scale);
  std::printf("  frame rate    %g Hz (%s)\n", s.frame_rate_hz, s.frame_rate_source.c_str());
  std::printf("  poses         %s\n", s.poses ? a.poses.c_str() : "none");
  const double n = st.points > 0 ? 100.0 / static_cast<double>(st.points) : 0.0;
  std::printf("  points        %zu: %zu pixels (%.1f%%), %zu behind a nearer return in their pixel (%.1f%%), "
              "%zu outside the window (%.1f%%)\n",
              st.points, st.projected, n * st.projected, st.occluded, n * st.occluded, st.outside,
              n * st.outside);
  std::printf("  dropped       %zu dummy points at range 0, %zu non-finite, %zu beyond max range\n",
              st.zero_range, st.non_finite, st.beyond_max);
  std::printf("  padding       %zu sweeps with zero padding after the data\n", s.padded_files);
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  cloud::ImportOptions& o = a->options;
  cloud::ProjectionRequest& r = o.projection;
  auto* cmd = app.add_subcommand(
      "import",
      "convert a folder of lidar sweeps (PCD ascii/binary/binary_compressed, PLY ascii/binary, "
      "KITTI .bin), or the PointCloud2 messages of an MCAP file (--topic), into a range sequence; "
      "unset options are derived from the data");
  cmd->add_option("source", a->source, "folder of sweep files, one sweep per file, sorted by name; or FILE.mcap")
      ->required();
  cmd->add_option("folder", a->folder, "output range-sequence folder")->required();
  cmd->add_option("--topic", a->topic,
                  "FILE.mcap source: the sensor_msgs/msg/PointCloud2 topic to import (docs/mcap.md)");
  cmd->add_option("--fov-h", r.fov_h_deg,
                  "horizontal field, deg (default: 90 for a full revolution, else the data's)");
  cmd->add_option("--fov-v", r.fov_v_deg, "vertical field, deg (default: the data's elevation extent)");
  cmd->add_option("--az-center", r.az_center_deg, "azimuth of the field's centre, deg (0 = forward, + = left)");
  cmd->add_option("--el-center", r.el_center_deg, "elevation of the field's centre, deg (default: the data's)");
  cmd->add_option("--width", r.width, "columns (default: from the lasers' azimuth spacing)");
  cmd->add_option("--height", r.height, "rows, evenly spaced (default: fov-v / res-v)");
  cmd->add_option("--res-h", r.resolution_h_deg, "degrees per column, instead of --width");
  cmd->add_option("--res-v", r.resolution_v_deg,
                  "degrees per row, instead of --height (default: the mean laser spacing, else the "
                  "finest spacing that leaves no row nearly empty)");
  cmd->add_option("--rows", r.rows,
                  "even: evenly spaced rows; lasers: one row per laser (from a ring field, else "
                  "the points' scan order, else the rings of the elevation histogram), each "
                  "row's elevation written to lines/")
      ->capture_default_str();
  cmd->add_option("--range-unit", r.range_unit_m,
                  "metres per PNG count (default: 1, 2, 5 x 10^k mm fitting the largest range)");
  cmd->add_option("--max-range", r.max_range_m, "metres; farther returns are dropped (default: the data's)");
  cmd->add_option("--intensity-scale", r.intensity_full_scale,
                  "intensity value stored as 1 (default: 1, 255 or 65535, whichever covers the data)");
  cmd->add_option("--frame-rate", o.frame_rate_hz,
                  "sweeps per second (default: from SRC/timestamps.txt or TUM poses)");
  cmd->add_option("--timestamps", a->timestamps,
                  "one time per sweep: seconds, or KITTI raw's YYYY-MM-DD HH:MM:SS.f");
  cmd->add_option("--poses", a->poses,
                  "world_from_sensor per sweep: TUM (t tx ty tz qx qy qz qw) or KITTI (3x4 row-major)");
  cmd->add_option("--name", o.name, "sequence name (default: the source folder's name)");
  cmd->add_option("--camera-motion", o.camera_motion, "static or moving (informative)")
      ->capture_default_str();
  cmd->add_option("--intensity-bits", o.intensity_bits, "8 or 16")->capture_default_str();
  cmd->add_flag("--overwrite", o.overwrite, "replace a sequence already in the folder");
  cmd->callback([a] { run_import(*a); });
}

}  // namespace fovea::app
