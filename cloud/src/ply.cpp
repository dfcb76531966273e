// PLY 1.0 point clouds: one "vertex" element of scalar properties, ascii or
// binary_little_endian.

#include <charconv>
#include <string_view>

#include "fields.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::cloud {
namespace {

using detail::Field;
using detail::Scalar;

constexpr std::uint64_t kMaxPoints = 100'000'000;
constexpr std::size_t kMaxFields = 256;

bool ply_type(std::string_view t, Field& f) {
  struct Entry {
    std::string_view a, b;
    Scalar kind;
    int size;
  };
  static constexpr Entry kTypes[] = {
      {"char", "int8", Scalar::int_, 1},     {"uchar", "uint8", Scalar::uint_, 1},
      {"short", "int16", Scalar::int_, 2},   {"ushort", "uint16", Scalar::uint_, 2},
      {"int", "int32", Scalar::int_, 4},     {"uint", "uint32", Scalar::uint_, 4},
      {"float", "float32", Scalar::float_, 4}, {"double", "float64", Scalar::float_, 8}};
  for (const Entry& e : kTypes) {
    if (t == e.a || t == e.b) {
      f.kind = e.kind;
      f.size = e.size;
      return true;
    }
  }
  return false;
}

}  // namespace

SweepFile parse_ply(std::span<const std::byte> data, const std::string& name) {
  const std::string_view text(reinterpret_cast<const char*>(data.data()), data.size());
  std::size_t pos = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    line = text.substr(pos, end - pos);
    pos = end < text.size() ? end + 1 : end;
    return true;
  };
  std::string_view line;
  if (!next_line(line) || detail::tokens(line).size() != 1 || detail::tokens(line)[0] != "ply")
    throw FormatError(name, "not a PLY file (no 'ply' first line)");

  std::string encoding;
  std::vector<Field> fields;
  std::uint64_t n = 0;
  bool in_vertex = false, seen_vertex = false, ended = false;
  while (next_line(line)) {
    const auto t = detail::tokens(line);
    if (t.empty()) continue;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      ended = true;
      break;
    }
    if (t[0] == "format") {
      if (t.size() != 3 || t[2] != "1.0") throw FormatError(name, "bad format line");
      if (t[1] != "ascii" && t[1] != "binary_little_endian")
        throw FormatError(name, "unsupported PLY format '" + std::string(t[1]).substr(0, 40) +
                                    "' (ascii or binary_little_endian)");
      encoding = std::string(t[1]);
    } else if (t[0] == "element") {
      if (t.size() != 3) throw FormatError(name, "bad element line");
      if (t[1] != "vertex" || seen_vertex)
        throw FormatError(name, "unsupported element '" + std::string(t[1]).substr(0, 40) +
                                    "' (a point cloud has one vertex element only)");
      std::uint64_t v = 0;
      const auto r = std::from_chars(t[2].data(), t[2].data() + t[2].size(), v);
      if (r.ec != std::errc() || r.ptr != t[2].data() + t[2].size())
        throw FormatError(name, "vertex count '" + std::string(t[2]).substr(0, 40) +
                                    "' is not a non-negative integer");
      n = v;
      in_vertex = seen_vertex = true;
    } else if (t[0] == "property") {
      if (!in_vertex) throw FormatError(name, "property before the vertex element");
      if (t.size() >= 2 && t[1] == "list")
        throw FormatError(name, "unsupported list property (a point cloud has scalars only)");
      Field f;
      if (t.size() != 3 || !ply_type(t[1], f))
        throw FormatError(name, "bad property line '" + std::string(line).substr(0, 60) + "'");
      f.name = std::string(t[2]);
      if (fields.size() == kMaxFields) throw FormatError(name, "more than 256 properties");
      fields.push_back(f);
    } else {
      throw FormatError(name, "unknown header line '" + std::string(t[0]).substr(0, 40) + "'");
    }
  }
  if (!ended) throw FormatError(name, "header has no end_header line (truncated?)");
  if (encoding.empty()) throw FormatError(name, "header has no format line");
  if (!seen_vertex) throw FormatError(name, "header has no vertex element");
  if (n == 0) throw FormatError(name, "holds no points");
  if (n > kMaxPoints) throw FormatError(name, "more than 100,000,000 points");
  const detail::Roles roles = detail::assign_roles(fields, name);
  const std::size_t record = detail::layout_record(fields);

  SweepFile out;
  out.layout.format = SweepFormat::ply;
  out.layout.encoding = encoding;
  for (const Field& f : fields) out.layout.fields.push_back(detail::field_text(f));
  out.layout.width = static_cast<std::uint32_t>(n);
  out.layout.height = 1;

  const auto body = data.subspan(pos);
  if (encoding == "binary_little_endian") {
    const std::size_t need = n * record;
    if (body.size() < need)
      throw FormatError(name, "truncated: vertex data holds " + std::to_string(body.size()) +
                                  " bytes, " + std::to_string(n) + " vertices x " +
                                  std::to_string(record) + " bytes need " + std::to_string(need));
    const auto tail = body.subspan(need);
    if (!detail::all_zero(tail))
      throw FormatError(name, std::to_string(tail.size()) +
                                  " bytes after the vertices are not zero padding (header/size "
                                  "mismatch?)");
    out.padding_bytes = tail.size();
    detail::resize_sweep(out.sweep, n, roles);
    auto value = [&](const std::byte* rec, int role) {
      return role < 0 ? 0.0 : detail::read_scalar(rec + fields[role].offset, fields[role]);
    };
    for (std::size_t i = 0; i < n; ++i) {
      const std::byte* rec = body.data() + i * record;
      detail::store_point(out.sweep, i, value(rec, roles.x), value(rec, roles.y),
                          value(rec, roles.z), value(rec, roles.intensity), false, name);
      if (roles.ring >= 0) detail::store_ring(out.sweep, i, value(rec, roles.ring), name);
    }
    return out;
  }

  if (n > (body.size() + 1) / (2 * fields.size()))
    throw FormatError(name, "truncated: " + std::to_string(body.size()) +
                                " bytes of ascii data cannot hold " + std::to_string(n) +
                                " vertices");
  detail::resize_sweep(out.sweep, n, roles);
  std::vector<double> v(fields.size());
  std::size_t point = 0, line_no = 0;
  while (next_line(line)) {
    ++line_no;
    const auto t = detail::tokens(line);
    if (t.empty()) continue;
    if (point == n)
      throw FormatError(name, "more data lines than " + std::to_string(n) + " vertices");
    if (t.size() != fields.size())
      throw FormatError(name, "data line " + std::to_string(line_no) + " has " +
                                  std::to_string(t.size()) + " values, the header says " +
                                  std::to_string(fields.size()));
    for (std::size_t f = 0; f < fields.size(); ++f)
      if (!detail::parse_token(t[f], fields[f], v[f]))
        throw FormatError(name, "data line " + std::to_string(line_no) + ": '" +
                                    std::string(t[f]).substr(0, 40) +
                                    "' is not a valid value of property '" + fields[f].name + "'");
    auto get = [&](int role) { return role < 0 ? 0.0 : v[role]; };
    detail::store_point(out.sweep, point, get(roles.x), get(roles.y), get(roles.z),
                        get(roles.intensity), false, name);
    if (roles.ring >= 0) detail::store_ring(out.sweep, point, get(roles.ring), name);
    ++point;
  }
  if (point != n)
    throw FormatError(name, "truncated: " + std::to_string(point) + " data lines of " +
                                std::to_string(n) + " vertices");
  return out;
}

}  // namespace fovea::cloud
