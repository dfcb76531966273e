#pragma once
// Spherical projection of lidar sweeps into range-sequence frames (shared/formats/
// range-sequence.md, projection "spherical"), and a writer that turns a stream of sweeps into
// a sequence folder with fovea::io's writer.
//
// Pixel (row i, col j) covers azimuth az_center + fov_h/2 - (j + [0, 1]) * fov_h / width and,
// with evenly spaced rows, elevation el_center + fov_v/2 - (i + [0, 1]) * fov_v / height. With
// row elevations given (one per laser of a spinning lidar, written to lines/), a point goes to
// the row whose elevation is nearest, as fovea::io's reader maps directions to rows. Each pixel
// keeps its nearest return; nothing is interpolated, so pixels no point falls in stay empty.
//
// Usage: measure the data (DataExtent::add per sweep), derive_projection() from the extent and
// the user's choices, then a SweepSequenceWriter writes one frame per sweep.
// Thread safety: Projector is immutable (project() may be called concurrently); the writer is
// not thread-safe.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fovea/cloud/sweep.hpp"
#include "fovea/core/geometry.hpp"
#include "fovea/io/range_sequence.hpp"

namespace fovea::cloud {

/// The window and the image. Angles in degrees, sensor axes (azimuth grows to the left,
/// elevation upwards).
struct ProjectionConfig {
  double fov_h_deg = 90.0;     ///< (0, 360]
  double fov_v_deg = 30.0;     ///< (0, 180]
  double az_center_deg = 0.0;  ///< [-180, 180]
  double el_center_deg = 0.0;  ///< the field must stay within +-90 deg of elevation
  int width = 360;             ///< columns, 1 .. 100,000
  int height = 64;             ///< rows, 1 .. 100,000; width x height at most 50,000,000
  /// Empty: evenly spaced rows. Otherwise `height` row elevations (degrees, top first,
  /// non-increasing, inside the field), written to lines/ for every frame.
  std::vector<double> row_elevation_deg;
  /// With row_elevation_deg: the row of each laser index of a sweep's ring field (-1: none), so
  /// a point goes to its laser's row even where an offset laser's near returns look nearer to
  /// another row's elevation. Empty, or a point without a listed ring: the nearest row.
  std::vector<int> ring_row;
  double range_unit_m = 0.001;  ///< metres per count, > 0
  double max_range_m = 65.535;  ///< (0, 65535 * range_unit_m]; farther returns are dropped
  /// Intensity value that maps to 1 (the source's full scale), > 0.
  double intensity_full_scale = 1.0;

  /// Throws ConfigError naming "projection.<field>" and its allowed range.
  void validate() const;
};

/// What a sweep covers, accumulated over the sweeps of a recording (range-0 and non-finite
/// points are left out).
struct DataExtent {
  std::size_t sweeps = 0;
  std::size_t points = 0;
  /// Elevation extent of the points, robust to stray returns: the 0.05% and 99.95% quantiles.
  double el_min_deg = 0.0, el_max_deg = 0.0;
  double range_max_m = 0.0;
  double intensity_max = 0.0;
  bool has_intensity = false;  ///< every sweep added so far had intensity
  /// Share of the 1-degree azimuth bins that hold any point, over all sweeps: 1 for a full
  /// revolution.
  double azimuth_coverage() const noexcept;
  /// Azimuth (degrees) of the middle of the largest run of occupied bins, for a window that
  /// covers less than a full turn.
  double azimuth_center_deg() const noexcept;

  /// The finest even row spacing (degrees, 0.1 .. 2) at which every row inside the elevation
  /// extent receives at least a quarter of the mean row's points: rows of a spinning lidar's
  /// spacing without empty stripes between its lasers.
  double row_spacing_deg() const noexcept;

  void add(const Sweep& sweep);

  std::vector<std::uint64_t> azimuth_bins = std::vector<std::uint64_t>(360, 0);  ///< 1 deg
  std::vector<std::uint64_t> elevation_bins = std::vector<std::uint64_t>(9000, 0);  ///< 0.02 deg
};

/// The user's choices; unset fields are derived from the data.
struct ProjectionRequest {
  std::optional<double> fov_h_deg, fov_v_deg, az_center_deg, el_center_deg;
  std::optional<int> width, height;
  std::optional<double> resolution_h_deg, resolution_v_deg;  ///< instead of width / height
  std::optional<double> range_unit_m, max_range_m;
  std::optional<double> intensity_full_scale;
  /// Rows: "even" (evenly spaced) or "lasers" (one row per laser found in the data, lines/).
  std::string rows = "even";
};

/// Fills the unset choices from the data (see docs/import.md): a full revolution gets a
/// forward 90-degree window, otherwise the window spans the data's azimuth extent; the
/// vertical field spans the data's elevation extent; the range unit is the smallest of 1 mm,
/// 2 mm, 5 mm, 1 cm, ... such that the data's largest range fits 65535 counts. `laser_rows`
/// (for rows == "lasers"): the laser elevations found by find_laser_rows(). Throws ConfigError
/// naming the option for a contradictory or out-of-range request (e.g. --width with
/// --res-h), and the result is validated.
/// `ring_rows` (from find_ring_rows()) goes to ProjectionConfig::ring_row with rows == "lasers".
ProjectionConfig derive_projection(const DataExtent& extent, const ProjectionRequest& request,
                                   const std::vector<double>& laser_rows = {},
                                   const std::vector<int>& ring_rows = {});

/// Elevations (degrees, top first) of the distinct lasers of a spinning lidar: with a ring
/// field (read, or from the scan order: assign_scan_order_rings), each ring's median elevation;
/// otherwise the peaks of the points' elevation histogram.
/// Empty when the sweep shows no clear rings (then evenly spaced rows are the only choice).
std::vector<double> find_laser_rows(const Sweep& sweep);

/// For a sweep with a ring field and rows from find_laser_rows() of it: the row of each ring
/// index (its median elevation's nearest row; -1 for indices absent from the sweep). Empty
/// without a ring field.
std::vector<int> find_ring_rows(const Sweep& sweep, const std::vector<double>& rows_deg);

/// The lasers of a sweep without a ring field whose points come laser by laser, one turn each
/// (the order of KITTI's Velodyne files and of many drivers' exports): the azimuth unwrapped
/// along the points, each full turn since the first point is the next laser (a sweep cut at
/// some azimuth starts every laser there). `elevation_deg` is each laser's median elevation, in
/// scan order. Empty unless the order shows it: 4 .. 1024 turns, each holding at least a
/// quarter of the typical turn's points, and the medians monotonic in scan order up to steps
/// back of half the mean spacing (so a cloud in another order is not taken for one).
struct ScanOrderRings {
  std::vector<std::size_t> first_point;  ///< index of each laser's first point; ascending
  std::vector<double> elevation_deg;
  bool empty() const noexcept { return first_point.empty(); }
};
ScanOrderRings find_scan_order_rings(const Sweep& sweep);

/// Gives a sweep without a ring field the ring field its scan order shows: each run of
/// find_scan_order_rings() takes the index of the nearest of `ring_elevation_deg` (the first
/// sweep's runs, so a later sweep with a run more or fewer keeps the same rings). False, and
/// the sweep unchanged, when it has a ring field or its order shows no rings.
bool assign_scan_order_rings(Sweep& sweep, const std::vector<double>& ring_elevation_deg);

/// A recording's lasers, learnt from its first sweep and given to every sweep, as both importers
/// need them: the rows (find_laser_rows), each ring index's row (find_ring_rows) and, for sweeps
/// without a ring field whose points come laser by laser, the first sweep's scan-order rings.
class LaserRings {
 public:
  LaserRings() = default;
  /// Learns from a recording's first sweep, which gets its scan-order ring field when its order
  /// shows one (assign_scan_order_rings).
  explicit LaserRings(Sweep& first);
  /// Gives a later sweep the first sweep's scan-order rings. False when the rings come from the
  /// scan order and this sweep's order does not show them (its points go to the nearest row).
  bool apply(Sweep& sweep) const;
  const std::vector<double>& rows_deg() const noexcept { return rows_deg_; }  ///< empty: none
  const std::vector<int>& ring_rows() const noexcept { return ring_rows_; }
  bool from_scan_order() const noexcept { return from_scan_order_; }

 private:
  std::vector<double> rows_deg_;
  std::vector<int> ring_rows_;
  bool from_scan_order_ = false;
  std::vector<double> scan_ring_elevation_deg_;
};

/// Counts of one projected sweep.
struct ProjectionStats {
  std::size_t points = 0;
  std::size_t projected = 0;    ///< points that are now a pixel (the nearest in it)
  std::size_t occluded = 0;     ///< in a pixel that kept a nearer point
  std::size_t outside = 0;      ///< outside the window
  std::size_t zero_range = 0;   ///< dummy points at range 0 (dropped)
  std::size_t non_finite = 0;   ///< NaN / inf coordinates (dropped)
  std::size_t beyond_max = 0;   ///< farther than max_range_m (dropped)

  ProjectionStats& operator+=(const ProjectionStats& other) noexcept;
};

/// A projected sweep: a frame as fovea::io writes it, and its counts.
struct ProjectedSweep {
  io::SequenceFrame frame;  ///< range_m, intensity (when the sweep has it), row elevations
  ProjectionStats stats;
};

class Projector {
 public:
  explicit Projector(ProjectionConfig config);  // validates (throws ConfigError)
  const ProjectionConfig& config() const noexcept { return config_; }

  /// Projects one sweep (nearest return per pixel). A sweep with intensity fills
  /// frame.intensity (value / intensity_full_scale, clamped to [0, 1]).
  ProjectedSweep project(const Sweep& sweep) const;

  /// The pixel (row, col) a point falls in, false outside the window (or at range 0).
  bool pixel_of(const Eigen::Vector3f& point, int& row, int& col) const;

  /// The sequence.json fields the projection determines (width, height, field, range unit,
  /// max range, projection type); the rest is the caller's.
  io::SequenceMeta meta() const;

 private:
  ProjectionConfig config_;
  double az_left_rad_ = 0.0, col_step_rad_ = 0.0, el_top_rad_ = 0.0, row_step_rad_ = 0.0;
  std::vector<double> row_el_rad_;  // uneven rows (top first)
  std::vector<double> row_bound_rad_;  // uneven rows: boundaries between rows (height - 1)
  double el_bottom_rad_ = 0.0;
};

/// What the writer needs beyond the projection.
struct SequenceOptions {
  std::string name;
  std::string description;
  double frame_rate_hz = 10.0;
  std::string camera_motion = "moving";  ///< "static" or "moving"
  bool overwrite = false;
  int intensity_bits = 16;  ///< 8 or 16
};

/// Writes one frame per sweep into a range-sequence folder (fovea::io::RangeSequenceWriter).
/// Either every sweep has a pose or none has; likewise intensity.
class SweepSequenceWriter {
 public:
  /// Throws ConfigError (bad options) or FormatError (folder) as io's writer does.
  SweepSequenceWriter(const std::filesystem::path& folder, Projector projector,
                      const SequenceOptions& options);
  /// Projects and writes the next sweep; `pose` is world_from_sensor at the sweep's time.
  ProjectionStats write(const Sweep& sweep, const std::optional<StampedPose>& pose = {});
  /// Writes sequence.json (and poses.txt). Throws std::logic_error without a frame.
  void finish();
  std::uint32_t written() const noexcept { return writer_.written(); }

 private:
  Projector projector_;
  io::RangeSequenceWriter writer_;
};

}  // namespace fovea::cloud
