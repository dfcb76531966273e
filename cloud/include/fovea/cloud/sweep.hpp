#pragma once
// Lidar sweeps and the file formats they arrive in: PCD v0.7 (ascii, binary,
// binary_compressed), PLY 1.0 (ascii, binary_little_endian) and KITTI .bin (float32 x y z
// reflectance). Parsing only: projection into a range sequence is in projection.hpp, so a sweep
// may come from any source (files here, MCAP PointCloud2 messages elsewhere).
//
// Fields: x, y, z are required (any numeric type). "intensity", "reflectance", "reflectivity"
// or "i" is the intensity (the first present); "ring" (whole numbers 0 .. 65535) the laser
// index. Fields known to be harmless are read past and ignored: t, time, timestamp, label, rgb, rgba, normal_x/y/z, curvature, ambient, range,
// noise, and PCL's padding fields "_". Any other field is an error naming it.
// Every violation is a FormatError naming the file (or the `name` given to a parser) and what
// is wrong: truncated data, header/size mismatch, non-finite coordinates, unknown fields,
// unsupported variants. Zero bytes after the last point of binary data are accepted and
// reported in SweepFile::padding_bytes (real PCD files have them); any other trailing data is
// an error. Thread safety: the functions are pure and may be called concurrently.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace fovea::cloud {

/// One sweep: points in sensor coordinates (REP 103: x forward, y left, z up), metres.
struct Sweep {
  std::vector<Eigen::Vector3f> points;
  /// Empty, or one value per point, as stored (a source's own scale: KITTI 0..1, Velodyne
  /// 0..255, ...); the projection maps it to [0, 1].
  std::vector<float> intensity;
  /// Empty, or one laser index per point (a "ring" field, as Velodyne and Ouster drivers write).
  std::vector<std::uint16_t> ring;
  /// The sweep's time in seconds, when the source has one.
  std::optional<double> time_s;

  bool has_intensity() const noexcept { return !intensity.empty(); }
  bool has_ring() const noexcept { return !ring.empty(); }
};

enum class SweepFormat { pcd, ply, kitti_bin };

/// "pcd", "ply", "kitti-bin".
const char* to_string(SweepFormat format) noexcept;

/// How a sweep was stored; two files of one folder must have equal layouts (see
/// same_layout()).
struct SweepLayout {
  SweepFormat format = SweepFormat::pcd;
  std::string encoding;             ///< "ascii", "binary", "binary_compressed", "binary_little_endian"
  std::vector<std::string> fields;  ///< every field as stored, in order, with type, e.g. "x:F4"
  std::uint32_t width = 0;          ///< PCD WIDTH; point count elsewhere
  std::uint32_t height = 1;         ///< PCD HEIGHT (> 1: an organised cloud)
};

/// True when a folder may mix the two: same format and fields; for organised clouds (height >
/// 1) also the same width x height. Unorganised sweeps vary in point count, which is normal.
bool same_layout(const SweepLayout& a, const SweepLayout& b) noexcept;
/// A one-line description for error messages, e.g. "pcd binary x:F4 y:F4 z:F4 (119978 x 1)".
std::string describe(const SweepLayout& layout);

/// A parsed sweep file.
struct SweepFile {
  Sweep sweep;
  SweepLayout layout;
  std::size_t padding_bytes = 0;  ///< zero bytes after the binary data (accepted)
};

/// Parsers of a file's bytes; `name` is used in error messages (the file's path).
SweepFile parse_pcd(std::span<const std::byte> data, const std::string& name);
SweepFile parse_ply(std::span<const std::byte> data, const std::string& name);
SweepFile parse_kitti_bin(std::span<const std::byte> data, const std::string& name);

/// The format a file name stands for (.pcd, .ply, .bin; case-insensitive), or nothing.
std::optional<SweepFormat> format_of(const std::filesystem::path& path);

/// Reads and parses one file by its extension (throws FormatError: unreadable, unknown
/// extension, or a parse error).
SweepFile read_sweep(const std::filesystem::path& path);

/// A folder of sweeps: every regular, non-hidden file with a sweep extension, sorted by name
/// (so zero-padded frame numbers come in order).
struct SweepFolder {
  std::vector<std::filesystem::path> files;
  SweepFormat format = SweepFormat::pcd;
  std::vector<std::filesystem::path> ignored;  ///< other non-hidden files (checksums, READMEs)
};

/// Lists a folder (throws FormatError naming it: not a folder, no sweep files, or files of
/// more than one format).
SweepFolder list_sweeps(const std::filesystem::path& folder);

}  // namespace fovea::cloud
