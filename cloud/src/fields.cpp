#include "fields.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "fovea/core/errors.hpp"

namespace fovea::cloud::detail {
namespace {

constexpr std::array<std::string_view, 4> kIntensityNames = {"intensity", "reflectance",
                                                             "reflectivity", "i"};
constexpr std::array<std::string_view, 14> kIgnoredNames = {
    "t",         "time",     "timestamp", "label",  "rgb",   "rgba", "normal_x",
    "normal_y",  "normal_z", "curvature", "ambient",  "range",  "noise", "_"};

template <typename T>
T load(const std::byte* p) noexcept {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

Roles assign_roles(const std::vector<Field>& fields, const std::string& name) {
  Roles roles;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const Field& f = fields[k];
    int* slot = nullptr;
    if (f.name == "x") slot = &roles.x;
    if (f.name == "y") slot = &roles.y;
    if (f.name == "z") slot = &roles.z;
    if (slot) {
      if (*slot >= 0) throw FormatError(name, "field '" + f.name + "' appears twice");
      if (f.count != 1)
        throw FormatError(name, "field '" + f.name + "' has count " + std::to_string(f.count) +
                                    ", must be 1");
      *slot = static_cast<int>(k);
      continue;
    }
    bool known = false;
    if (f.name == "ring") {
      if (roles.ring >= 0) throw FormatError(name, "field 'ring' appears twice");
      if (f.count != 1)
        throw FormatError(name, "field 'ring' has count " + std::to_string(f.count) + ", must be 1");
      roles.ring = static_cast<int>(k);
      continue;
    }
    for (std::string_view n : kIntensityNames) {
      if (f.name == n) {
        known = true;
        if (roles.intensity < 0) {
          if (f.count != 1)
            throw FormatError(name, "intensity field '" + f.name + "' has count " +
                                        std::to_string(f.count) + ", must be 1");
          roles.intensity = static_cast<int>(k);
        }
      }
    }
    for (std::string_view n : kIgnoredNames) known = known || f.name == n;
    if (!known)
      throw FormatError(name, "unknown field '" + f.name +
                                  "' (known: x y z, intensity/reflectance/reflectivity/i, and "
                                  "ring, and ignored t time timestamp label rgb rgba normal_x normal_y "
                                  "normal_z curvature ambient range noise _)");
  }
  if (roles.x < 0 || roles.y < 0 || roles.z < 0)
    throw FormatError(name, "fields x, y and z are required");
  return roles;
}

std::size_t layout_record(std::vector<Field>& fields) {
  std::size_t offset = 0;
  for (Field& f : fields) {
    f.offset = offset;
    offset += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
  }
  return offset;
}

double read_scalar(const std::byte* p, const Field& f) noexcept {
  switch (f.kind) {
    case Scalar::float_:
      return f.size == 4 ? static_cast<double>(load<float>(p)) : load<double>(p);
    case Scalar::int_:
      switch (f.size) {
        case 1: return load<std::int8_t>(p);
        case 2: return load<std::int16_t>(p);
        case 4: return load<std::int32_t>(p);
        default: return static_cast<double>(load<std::int64_t>(p));
      }
    case Scalar::uint_:
      switch (f.size) {
        case 1: return load<std::uint8_t>(p);
        case 2: return load<std::uint16_t>(p);
        case 4: return load<std::uint32_t>(p);
        default: return static_cast<double>(load<std::uint64_t>(p));
      }
  }
  return 0.0;
}

bool parse_token(std::string_view token, const Field& f, double& value) noexcept {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (f.kind == Scalar::float_) {
    // from_chars rejects a leading '+', which some writers emit.
    if (first != last && *first == '+') ++first;
    const auto r = std::from_chars(first, last, value);
    if (r.ec != std::errc() || r.ptr != last) {
      // "nan" / "inf" are parsed by from_chars; anything else is malformed.
      return false;
    }
    return true;
  }
  if (f.kind == Scalar::int_) {
    long long v = 0;
    const auto r = std::from_chars(first, last, v);
    if (r.ec != std::errc() || r.ptr != last) return false;
    const double lo = -std::ldexp(1.0, 8 * f.size - 1);
    if (v < lo || v >= -lo) return false;
    value = static_cast<double>(v);
    return true;
  }
  unsigned long long v = 0;
  const auto r = std::from_chars(first, last, v);
  if (r.ec != std::errc() || r.ptr != last) return false;
  if (f.size < 8 && v >= (1ull << (8 * f.size))) return false;
  value = static_cast<double>(v);
  return true;
}

std::string field_text(const Field& f) {
  const char kind = f.kind == Scalar::float_ ? 'F' : f.kind == Scalar::int_ ? 'I' : 'U';
  std::string s = f.name + ":" + kind + std::to_string(f.size);
  if (f.count != 1) {
    s += 'x';
    s += std::to_string(f.count);
  }
  return s;
}

void store_point(Sweep& sweep, std::size_t index, double x, double y, double z, double intensity,
                 bool allow_nan_point, const std::string& name) {
  const bool finite = std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
  if (!finite && !(allow_nan_point && std::isnan(x) && std::isnan(y) && std::isnan(z)))
    throw FormatError(name, "point " + std::to_string(index) + " has a non-finite coordinate");
  // A coordinate beyond float range would become inf in the sweep.
  constexpr double kMax = 1e30;
  if (finite && (std::abs(x) > kMax || std::abs(y) > kMax || std::abs(z) > kMax))
    throw FormatError(name, "point " + std::to_string(index) + " has a coordinate beyond 1e30");
  sweep.points[index] = Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y),
                                        static_cast<float>(z));
  if (!sweep.intensity.empty()) {
    if (!std::isfinite(intensity))
      throw FormatError(name, "point " + std::to_string(index) + " has a non-finite intensity");
    sweep.intensity[index] = static_cast<float>(std::clamp(intensity, -1e30, 1e30));
  }
}

void store_ring(Sweep& sweep, std::size_t index, double ring, const std::string& name) {
  if (!(ring >= 0.0 && ring <= 65535.0 && ring == std::floor(ring)))
    throw FormatError(name, "point " + std::to_string(index) +
                                " has ring " + std::to_string(ring) + " (a whole number 0 .. 65535)");
  sweep.ring[index] = static_cast<std::uint16_t>(ring);
}

void resize_sweep(Sweep& sweep, std::size_t n, const Roles& roles) {
  sweep.points.resize(n);
  if (roles.intensity >= 0) sweep.intensity.resize(n);
  if (roles.ring >= 0) sweep.ring.resize(n);
}

bool all_zero(std::span<const std::byte> bytes) noexcept {
  for (std::byte b : bytes)
    if (b != std::byte{0}) return false;
  return true;
}

std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

}  // namespace fovea::cloud::detail
