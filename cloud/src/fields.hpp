#pragma once
// Field tables shared by the PCD and PLY parsers (private to fovea::cloud).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/cloud/sweep.hpp"

namespace fovea::cloud::detail {

enum class Scalar { int_, uint_, float_ };

/// One stored field: its name, scalar kind, byte size (1, 2, 4, 8) and count.
struct Field {
  std::string name;
  Scalar kind = Scalar::float_;
  int size = 4;
  int count = 1;
  std::size_t offset = 0;  ///< byte offset in an interleaved point record
};

/// Where x, y, z and intensity are among the fields (index into the field list; -1 = absent).
struct Roles {
  int x = -1, y = -1, z = -1, intensity = -1, ring = -1;
};

/// Assigns roles and checks the field list: x, y, z present once with count 1, every other
/// field known (see sweep.hpp). Throws FormatError naming `name`.
Roles assign_roles(const std::vector<Field>& fields, const std::string& name);

/// Fills offsets (interleaved record) and returns the record size in bytes.
std::size_t layout_record(std::vector<Field>& fields);

/// Reads one scalar of `field` at `p` as a double (little-endian, as both formats store it).
double read_scalar(const std::byte* p, const Field& field) noexcept;

/// Parses an ASCII number token of `field`'s kind into a double; false when malformed or out
/// of the kind's range.
bool parse_token(std::string_view token, const Field& field, double& value) noexcept;

/// "x:F4" style text of a field, for layouts.
std::string field_text(const Field& field);

/// Stores point `index` (x, y, z, intensity) into the sweep, checking coordinates are finite.
/// `allow_nan_point`: an all-NaN point (an organised cloud's "no return") is kept as NaN.
void store_point(Sweep& sweep, std::size_t index, double x, double y, double z, double intensity,
                 bool allow_nan_point, const std::string& name);

/// Stores point `index`'s laser index, checking it is a whole number in 0 .. 65535.
void store_ring(Sweep& sweep, std::size_t index, double ring, const std::string& name);

/// Sizes the sweep's vectors for `n` points and the roles present.
void resize_sweep(Sweep& sweep, std::size_t n, const Roles& roles);

/// True when every byte of `bytes` is zero.
bool all_zero(std::span<const std::byte> bytes) noexcept;

/// Splits a line into whitespace-separated tokens.
std::vector<std::string_view> tokens(std::string_view line);

}  // namespace fovea::cloud::detail
