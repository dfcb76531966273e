#include "fovea/cloud/import.hpp"

#include "fovea/cloud/trajectory.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::cloud {

namespace fs = std::filesystem;

ImportSummary import_folder(const fs::path& source, const fs::path& destination,
                            const ImportOptions& o) {
  if (o.camera_motion != "static" && o.camera_motion != "moving")
    throw ConfigError("--camera-motion", "'" + o.camera_motion + "': must be static or moving");
  if (o.intensity_bits != 8 && o.intensity_bits != 16)
    throw ConfigError("--intensity-bits", std::to_string(o.intensity_bits) + ": must be 8 or 16");
  ImportSummary s;
  const SweepFolder folder = list_sweeps(source);
  s.sweeps = folder.files.size();
  s.format = folder.format;
  s.ignored = folder.ignored;

  // Side files first: a wrong count fails before any sweep is read.
  std::optional<PosesFile> poses;
  if (o.poses) {
    poses = read_poses(*o.poses);
    if (poses->poses.size() != s.sweeps)
      throw FormatError(o.poses->string(), std::to_string(poses->poses.size()) +
                                               " poses for " + std::to_string(s.sweeps) +
                                               " sweeps in " + source.string());
  }
  std::optional<fs::path> times_path = o.timestamps;
  if (!times_path && fs::is_regular_file(source / "timestamps.txt"))
    times_path = source / "timestamps.txt";
  std::vector<double> times;
  if (times_path) {
    times = read_timestamps(*times_path);
    if (times.size() != s.sweeps)
      throw FormatError(times_path->string(), std::to_string(times.size()) +
                                                  " timestamps for " + std::to_string(s.sweeps) +
                                                  " sweeps in " + source.string());
  }
  if (o.frame_rate_hz) {
    require_in_half_open("--frame-rate", *o.frame_rate_hz, 0.0, 1e6);
    s.frame_rate_hz = *o.frame_rate_hz;
    s.frame_rate_source = "--frame-rate";
  } else if (!times.empty()) {
    s.frame_rate_hz = frame_rate_from_times(times, times_path->string());
    s.frame_rate_source = times_path->string();
  } else if (poses && poses->has_times) {
    std::vector<double> t;
    for (const StampedPose& p : poses->poses) t.push_back(p.time_s);
    s.frame_rate_hz = frame_rate_from_times(t, o.poses->string());
    s.frame_rate_source = o.poses->string();
  } else {
    throw ConfigError("--frame-rate", "the sweeps in " + source.string() +
                                          " carry no timestamps (no timestamps.txt, no TUM "
                                          "poses): give --frame-rate HZ");
  }

  // Pass 1: every sweep parses, all share the first one's layout; measure the data.
  LaserRings lasers;
  for (std::size_t k = 0; k < s.sweeps; ++k) {
    SweepFile f = read_sweep(folder.files[k]);
    if (k == 0) {
      s.layout = f.layout;
      lasers = LaserRings(f.sweep);
      s.rings_from_scan_order = lasers.from_scan_order();
    } else if (!same_layout(f.layout, s.layout)) {
      throw FormatError(folder.files[k].string(),
                        "layout " + describe(f.layout) + " differs from the first sweep's (" +
                            folder.files[0].filename().string() + ": " + describe(s.layout) +
                            "): a folder must hold sweeps of one kind");
    }
    if (f.padding_bytes > 0) {
      if (s.padded_files == 0) s.first_padded = folder.files[k];
      ++s.padded_files;
      s.padding_bytes += f.padding_bytes;
    }
    s.extent.add(f.sweep);
  }
  s.laser_rows_found = lasers.rows_deg().size();
  if (s.extent.points == 0)
    throw FormatError(source.string(), "no sweep holds a point with a positive finite range");
  s.projection = derive_projection(s.extent, o.projection, lasers.rows_deg(), lasers.ring_rows());

  // Pass 2: project and write.
  const Projector projector(s.projection);
  SequenceOptions so;
  so.name = o.name;
  if (so.name.empty()) {
    const fs::path p = fs::absolute(source).lexically_normal();
    so.name = (p.has_filename() ? p.filename() : p.parent_path().filename()).string();
  }
  so.description = "imported by fovea from " + std::to_string(s.sweeps) + " " +
                   to_string(s.format) + " sweeps (" + describe(s.layout) + ")";
  so.frame_rate_hz = s.frame_rate_hz;
  so.camera_motion = o.camera_motion;
  so.overwrite = o.overwrite;
  so.intensity_bits = o.intensity_bits;
  SweepSequenceWriter writer(destination, projector, so);
  for (std::size_t k = 0; k < s.sweeps; ++k) {
    SweepFile f = read_sweep(folder.files[k]);
    if (!lasers.apply(f.sweep))
      ++s.sweeps_without_scan_rings;  // its points go to the row nearest their elevation
    std::optional<StampedPose> pose;
    if (poses) {
      pose = poses->poses[k];
      pose->time_s = !times.empty() ? times[k] - times[0]
                     : poses->has_times ? poses->poses[k].time_s
                                        : static_cast<double>(k) / s.frame_rate_hz;
    }
    s.stats += writer.write(f.sweep, pose);
  }
  s.poses = poses.has_value();
  writer.finish();
  return s;
}

}  // namespace fovea::cloud
