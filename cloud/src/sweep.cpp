#include "fovea/cloud/sweep.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>

#include "fields.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::cloud {

namespace fs = std::filesystem;

const char* to_string(SweepFormat format) noexcept {
  switch (format) {
    case SweepFormat::pcd: return "pcd";
    case SweepFormat::ply: return "ply";
    case SweepFormat::kitti_bin: return "kitti-bin";
  }
  return "?";
}

bool same_layout(const SweepLayout& a, const SweepLayout& b) noexcept {
  if (a.format != b.format || a.fields != b.fields || a.height != b.height) return false;
  return a.height <= 1 || a.width == b.width;
}

std::string describe(const SweepLayout& layout) {
  std::string s = std::string(to_string(layout.format)) + " " + layout.encoding;
  for (const std::string& f : layout.fields) s += " " + f;
  if (layout.height <= 1) return s + " (unorganised)";
  return s + " (organised " + std::to_string(layout.width) + " x " + std::to_string(layout.height) + ")";
}

SweepFile parse_kitti_bin(std::span<const std::byte> data, const std::string& name) {
  constexpr std::size_t kRecord = 16;  // float32 x y z reflectance
  if (data.empty()) throw FormatError(name, "holds no points");
  if (data.size() % kRecord != 0)
    throw FormatError(name, "size " + std::to_string(data.size()) +
                                " bytes is not a multiple of 16 (float32 x y z reflectance): "
                                "truncated or not a KITTI .bin");
  const std::size_t n = data.size() / kRecord;
  SweepFile out;
  out.layout = {SweepFormat::kitti_bin, "binary", {"x:F4", "y:F4", "z:F4", "reflectance:F4"},
                static_cast<std::uint32_t>(std::min<std::size_t>(n, UINT32_MAX)), 1};
  out.sweep.points.resize(n);
  out.sweep.intensity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    float v[4];
    std::memcpy(v, data.data() + i * kRecord, kRecord);
    detail::store_point(out.sweep, i, v[0], v[1], v[2], v[3], false, name);
  }
  return out;
}

std::optional<SweepFormat> format_of(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".pcd") return SweepFormat::pcd;
  if (ext == ".ply") return SweepFormat::ply;
  if (ext == ".bin") return SweepFormat::kitti_bin;
  return std::nullopt;
}

SweepFile read_sweep(const fs::path& path) {
  const auto format = format_of(path);
  if (!format)
    throw FormatError(path.string(), "unknown sweep extension (.pcd, .ply or KITTI .bin)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path.string(), "cannot be opened");
  std::vector<std::byte> bytes;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw FormatError(path.string(), "cannot be read");
  bytes.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) throw FormatError(path.string(), "cannot be read");
  switch (*format) {
    case SweepFormat::pcd: return parse_pcd(bytes, path.string());
    case SweepFormat::ply: return parse_ply(bytes, path.string());
    case SweepFormat::kitti_bin: return parse_kitti_bin(bytes, path.string());
  }
  throw FormatError(path.string(), "unknown sweep format");
}

SweepFolder list_sweeps(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw FormatError(folder.string(), "is not a folder of sweeps");
  SweepFolder out;
  std::optional<SweepFormat> format;
  for (const fs::directory_entry& e : fs::directory_iterator(folder)) {
    const std::string file = e.path().filename().string();
    if (file.empty() || file[0] == '.') continue;
    const auto f = format_of(e.path());
    if (!f || !e.is_regular_file()) {
      out.ignored.push_back(e.path());
      continue;
    }
    if (format && *format != *f)
      throw FormatError(folder.string(), std::string("mixes ") + to_string(*format) + " and " +
                                             to_string(*f) + " sweeps (" + file + ")");
    format = f;
    out.files.push_back(e.path());
  }
  if (out.files.empty())
    throw FormatError(folder.string(), "holds no sweep files (.pcd, .ply or KITTI .bin)");
  std::sort(out.files.begin(), out.files.end());
  std::sort(out.ignored.begin(), out.ignored.end());
  out.format = *format;
  return out;
}

}  // namespace fovea::cloud
