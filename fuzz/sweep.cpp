// libFuzzer target: the sweep parsers (cloud/include/fovea/cloud/sweep.hpp): PCD (ascii, binary,
// binary_compressed), PLY (ascii, binary little-endian) and KITTI .bin.
//
// The first byte picks the parser (0 PCD, 1 PLY, 2 KITTI, modulo 3); the rest is the file.
// Properties (a violation aborts): a parse either succeeds or throws fovea::FormatError naming
// the file; nothing else escapes, nothing reads out of bounds; a parsed sweep holds at least one
// point, as many as its layout says, finite unless an organised PCD's all-NaN "no return", and
// an intensity per point or none.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <span>
#include <string>

#include "fovea/cloud/sweep.hpp"
#include "fovea/core/errors.hpp"

namespace {

[[noreturn]] void fail(const char* what, const char* detail = "") {
  std::fprintf(stderr, "fuzz_sweep: property violated: %s %s\n", what, detail);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string name = "fuzz-input";
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data + 1), size - 1);
  try {
    fovea::cloud::SweepFile f;
    switch (data[0] % 3) {
      case 0: f = fovea::cloud::parse_pcd(bytes, name); break;
      case 1: f = fovea::cloud::parse_ply(bytes, name); break;
      default: f = fovea::cloud::parse_kitti_bin(bytes, name); break;
    }
    const auto& s = f.sweep;
    if (s.points.empty()) fail("a parsed sweep without points");
    if (static_cast<std::uint64_t>(f.layout.width) * f.layout.height != s.points.size())
      fail("point count differs from the layout");
    if (s.has_ring() && s.ring.size() != s.points.size()) fail("ring count differs from the point count");
    if (s.has_intensity() && s.intensity.size() != s.points.size())
      fail("intensity count differs from the point count");
    for (const auto& p : s.points) {
      const bool nan_point = std::isnan(p.x()) && std::isnan(p.y()) && std::isnan(p.z());
      if (!p.allFinite() && !(nan_point && f.layout.height > 1)) fail("a non-finite point");
    }
    for (float v : s.intensity)
      if (!std::isfinite(v)) fail("a non-finite intensity");
    if (f.padding_bytes > size) fail("more padding than input");
  } catch (const fovea::FormatError& e) {
    if (e.path() != name) fail("FormatError names another file:", e.path().c_str());
  } catch (const std::exception& e) {
    fail("unexpected exception:", e.what());
  }
  return 0;
}
