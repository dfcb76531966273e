// PCD v0.7 (PCL's point cloud format): header lines up to DATA, then ascii lines, interleaved
// binary records, or binary_compressed (two uint32 sizes, then LZF of the field-major data).

#include <lzf.h>

#include <charconv>
#include <cstring>
#include <limits>
#include <string_view>

#include "fields.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::cloud {
namespace {

using detail::Field;
using detail::Scalar;

constexpr std::size_t kMaxFields = 256;
constexpr int kMaxCount = 4096;
constexpr std::uint64_t kMaxPoints = 100'000'000;
// LZF expands at most about 100-fold (a 3-byte back reference copies up to 264 bytes).
constexpr std::uint64_t kMaxLzfRatio = 100;

struct Header {
  std::vector<Field> fields;
  bool has_version = false, has_sizes = false, has_types = false, has_counts = false;
  std::uint64_t width = 0, height = 0, points = 0;
  bool has_width = false, has_height = false, has_points = false;
  std::string data;
};

std::uint64_t parse_count(std::string_view token, const std::string& what, const std::string& name) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
  if (r.ec != std::errc() || r.ptr != token.data() + token.size())
    throw FormatError(name, what + " '" + std::string(token) + "' is not a non-negative integer");
  return v;
}

void require_arity(const std::vector<std::string_view>& t, std::size_t n, const std::string& name) {
  if (t.size() - 1 != n)
    throw FormatError(name, std::string(t[0]) + " lists " + std::to_string(t.size() - 1) +
                                " values for " + std::to_string(n) + " fields");
}

// Parses the header; `pos` ends at the first byte after the DATA line.
Header parse_header(std::string_view text, std::size_t& pos, const std::string& name) {
  Header h;
  pos = 0;
  bool first = true;
  while (true) {
    if (pos >= text.size()) throw FormatError(name, "header has no DATA line (truncated?)");
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end < text.size() ? end + 1 : end;
    const auto t = detail::tokens(line);
    if (t.empty() || t[0].front() == '#') {
      first = false;
      continue;
    }
    const std::string key(t[0]);
    if (first && key != "VERSION" && key != "FIELDS")
      throw FormatError(name, "not a PCD file (starts with '" + key.substr(0, 20) + "')");
    first = false;
    if (key == "VERSION") {
      if (t.size() != 2 || (t[1] != "0.7" && t[1] != ".7"))
        throw FormatError(name, "unsupported PCD version (only 0.7 is read)");
      h.has_version = true;
    } else if (key == "FIELDS") {
      if (t.size() < 2 || t.size() - 1 > kMaxFields)
        throw FormatError(name, "FIELDS must list 1 .. 256 fields");
      h.fields.clear();
      for (std::size_t k = 1; k < t.size(); ++k) h.fields.push_back(Field{std::string(t[k])});
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (h.fields.empty()) throw FormatError(name, key + " before FIELDS");
      require_arity(t, h.fields.size(), name);
      for (std::size_t k = 1; k < t.size(); ++k) {
        Field& f = h.fields[k - 1];
        if (key == "SIZE") {
          const std::uint64_t s = parse_count(t[k], "SIZE", name);
          if (s != 1 && s != 2 && s != 4 && s != 8)
            throw FormatError(name, "field '" + f.name + "' has SIZE " + std::string(t[k]) +
                                        " (1, 2, 4 or 8)");
          f.size = static_cast<int>(s);
        } else if (key == "TYPE") {
          if (t[k] == "F") f.kind = Scalar::float_;
          else if (t[k] == "I") f.kind = Scalar::int_;
          else if (t[k] == "U") f.kind = Scalar::uint_;
          else
            throw FormatError(name, "field '" + f.name + "' has TYPE '" + std::string(t[k]) +
                                        "' (F, I or U)");
        } else {
          const std::uint64_t c = parse_count(t[k], "COUNT", name);
          if (c < 1 || c > static_cast<std::uint64_t>(kMaxCount))
            throw FormatError(name, "field '" + f.name + "' has COUNT " + std::string(t[k]) +
                                        " (1 .. 4096)");
          f.count = static_cast<int>(c);
        }
      }
      (key == "SIZE" ? h.has_sizes : key == "TYPE" ? h.has_types : h.has_counts) = true;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      if (t.size() != 2) throw FormatError(name, key + " needs one value");
      const std::uint64_t v = parse_count(t[1], key, name);
      if (key == "WIDTH") h.width = v, h.has_width = true;
      if (key == "HEIGHT") h.height = v, h.has_height = true;
      if (key == "POINTS") h.points = v, h.has_points = true;
    } else if (key == "VIEWPOINT") {
      // The acquisition pose; sweeps are read in sensor coordinates, so it is not applied.
      if (t.size() != 8) throw FormatError(name, "VIEWPOINT needs 7 values");
    } else if (key == "DATA") {
      if (t.size() != 2) throw FormatError(name, "DATA needs one value");
      h.data = std::string(t[1]);
      break;
    } else {
      throw FormatError(name, "unknown header line '" + key.substr(0, 40) + "'");
    }
  }
  if (!h.has_version) throw FormatError(name, "header has no VERSION line");
  if (h.fields.empty()) throw FormatError(name, "header has no FIELDS line");
  if (!h.has_sizes || !h.has_types) throw FormatError(name, "header lacks SIZE or TYPE");
  if (!h.has_width) throw FormatError(name, "header has no WIDTH line");
  if (!h.has_height) h.height = 1;
  if (!h.has_points) h.points = h.width * h.height;
  for (const Field& f : h.fields)
    if (f.kind == Scalar::float_ && f.size != 4 && f.size != 8)
      throw FormatError(name, "field '" + f.name + "' is TYPE F with SIZE " +
                                  std::to_string(f.size) + " (4 or 8)");
  if (h.width > kMaxPoints || h.height > kMaxPoints || h.width * h.height != h.points)
    throw FormatError(name, "POINTS " + std::to_string(h.points) + " is not WIDTH x HEIGHT (" +
                                std::to_string(h.width) + " x " + std::to_string(h.height) + ")");
  if (h.points == 0) throw FormatError(name, "holds no points");
  if (h.points > kMaxPoints) throw FormatError(name, "more than 100,000,000 points");
  return h;
}

}  // namespace

SweepFile parse_pcd(std::span<const std::byte> data, const std::string& name) {
  const std::string_view text(reinterpret_cast<const char*>(data.data()), data.size());
  std::size_t pos = 0;
  Header h = parse_header(text, pos, name);
  const detail::Roles roles = detail::assign_roles(h.fields, name);
  const std::size_t record = detail::layout_record(h.fields);
  const std::size_t n = static_cast<std::size_t>(h.points);
  const bool organised = h.height > 1;

  SweepFile out;
  out.layout.format = SweepFormat::pcd;
  out.layout.encoding = h.data;
  for (const Field& f : h.fields) out.layout.fields.push_back(detail::field_text(f));
  out.layout.width = static_cast<std::uint32_t>(h.width);
  out.layout.height = static_cast<std::uint32_t>(h.height);

  const auto body = data.subspan(pos);
  auto resize = [&] { detail::resize_sweep(out.sweep, n, roles); };
  auto value = [&](const std::byte* rec, int role) {
    return role < 0 ? 0.0 : detail::read_scalar(rec + h.fields[role].offset, h.fields[role]);
  };

  if (h.data == "ascii") {
    std::size_t tokens_per_point = 0;
    for (const Field& f : h.fields) tokens_per_point += static_cast<std::size_t>(f.count);
    if (n > (body.size() + 1) / (2 * tokens_per_point))
      throw FormatError(name, "truncated: " + std::to_string(body.size()) +
                                  " bytes of ascii data cannot hold POINTS " +
                                  std::to_string(n));
    resize();
    const std::string_view rest = text.substr(pos);
    std::size_t p = 0, point = 0, line_no = 0;
    std::vector<double> v(h.fields.size());
    while (p < rest.size()) {
      std::size_t end = rest.find('\n', p);
      if (end == std::string_view::npos) end = rest.size();
      const auto t = detail::tokens(rest.substr(p, end - p));
      p = end + 1;
      ++line_no;
      if (t.empty()) continue;
      if (point == n)
        throw FormatError(name, "more data lines than POINTS " + std::to_string(n));
      if (t.size() != tokens_per_point)
        throw FormatError(name, "data line " + std::to_string(line_no) + " has " +
                                    std::to_string(t.size()) + " values, the header says " +
                                    std::to_string(tokens_per_point));
      std::size_t k = 0;
      for (std::size_t f = 0; f < h.fields.size(); ++f) {
        for (int c = 0; c < h.fields[f].count; ++c, ++k) {
          double x = 0.0;
          if (!detail::parse_token(t[k], h.fields[f], x))
            throw FormatError(name, "data line " + std::to_string(line_no) + ": '" +
                                        std::string(t[k]).substr(0, 40) +
                                        "' is not a valid value of field '" + h.fields[f].name + "'");
          if (c == 0) v[f] = x;
        }
      }
      auto get = [&](int role) { return role < 0 ? 0.0 : v[role]; };
      detail::store_point(out.sweep, point, get(roles.x), get(roles.y), get(roles.z),
                          get(roles.intensity), organised, name);
      if (roles.ring >= 0) detail::store_ring(out.sweep, point, get(roles.ring), name);
      ++point;
    }
    if (point != n)
      throw FormatError(name, "truncated: " + std::to_string(point) + " data lines of POINTS " +
                                  std::to_string(n));
    return out;
  }

  if (h.data == "binary") {
    const std::size_t need = n * record;
    if (body.size() < need)
      throw FormatError(name, "truncated: binary data holds " + std::to_string(body.size()) +
                                  " bytes, POINTS " + std::to_string(n) + " x " +
                                  std::to_string(record) + " bytes need " + std::to_string(need));
    const auto tail = body.subspan(need);
    if (!detail::all_zero(tail))
      throw FormatError(name, std::to_string(tail.size()) +
                                  " bytes after the points are not zero padding (header/size "
                                  "mismatch?)");
    out.padding_bytes = tail.size();
    resize();
    for (std::size_t i = 0; i < n; ++i) {
      const std::byte* rec = body.data() + i * record;
      detail::store_point(out.sweep, i, value(rec, roles.x), value(rec, roles.y),
                          value(rec, roles.z), value(rec, roles.intensity), organised, name);
      if (roles.ring >= 0) detail::store_ring(out.sweep, i, value(rec, roles.ring), name);
    }
    return out;
  }

  if (h.data == "binary_compressed") {
    if (body.size() < 8) throw FormatError(name, "truncated: no compressed sizes after DATA");
    std::uint32_t sizes[2];
    std::memcpy(sizes, body.data(), 8);
    const std::uint64_t compressed = sizes[0], uncompressed = sizes[1];
    const std::uint64_t need = static_cast<std::uint64_t>(n) * record;
    if (uncompressed != need)
      throw FormatError(name, "uncompressed size " + std::to_string(uncompressed) +
                                  " is not POINTS " + std::to_string(n) + " x " +
                                  std::to_string(record) + " bytes");
    if (compressed > body.size() - 8)
      throw FormatError(name, "truncated: compressed size " + std::to_string(compressed) +
                                  " but only " + std::to_string(body.size() - 8) + " bytes follow");
    if (compressed == 0 || uncompressed > compressed * kMaxLzfRatio + 1024)
      throw FormatError(name, "compressed size " + std::to_string(compressed) +
                                  " cannot hold " + std::to_string(uncompressed) + " bytes");
    const auto tail = body.subspan(8 + compressed);
    if (!detail::all_zero(tail))
      throw FormatError(name, std::to_string(tail.size()) +
                                  " bytes after the compressed data are not zero padding");
    out.padding_bytes = tail.size();
    std::vector<std::byte> raw(need);
    const unsigned got = lzf_decompress(body.data() + 8, static_cast<unsigned>(compressed),
                                        raw.data(), static_cast<unsigned>(need));
    if (got != need)
      throw FormatError(name, "LZF data is corrupt (decompressed " + std::to_string(got) +
                                  " of " + std::to_string(need) + " bytes)");
    // Field-major: every point's field 0, then every point's field 1, ...
    std::vector<std::size_t> start(h.fields.size());
    std::size_t offset = 0;
    for (std::size_t f = 0; f < h.fields.size(); ++f) {
      start[f] = offset;
      offset += n * static_cast<std::size_t>(h.fields[f].size * h.fields[f].count);
    }
    auto get = [&](std::size_t i, int role) {
      if (role < 0) return 0.0;
      const Field& f = h.fields[role];
      return detail::read_scalar(raw.data() + start[role] + i * f.size * f.count, f);
    };
    resize();
    for (std::size_t i = 0; i < n; ++i) {
      detail::store_point(out.sweep, i, get(i, roles.x), get(i, roles.y), get(i, roles.z),
                          get(i, roles.intensity), organised, name);
      if (roles.ring >= 0) detail::store_ring(out.sweep, i, get(i, roles.ring), name);
    }
    return out;
  }
  throw FormatError(name, "unsupported DATA '" + h.data.substr(0, 40) +
                              "' (ascii, binary or binary_compressed)");
}

}  // namespace fovea::cloud
