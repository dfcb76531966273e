#pragma once
// CDR as ROS 2 serialises messages: XCDR1 ("plain CDR"), little-endian, after the 4-byte
// encapsulation header 00 01 00 00. Primitives are aligned to their size (at most 8) relative
// to the first byte after the header; strings are a uint32 length counting the terminating NUL,
// then the bytes and the NUL; sequences a uint32 element count, then the elements.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fovea::ros {

class CdrWriter {
 public:
  CdrWriter();  ///< starts with the little-endian encapsulation header
  void boolean(bool v) { u8(v ? 1 : 0); }
  void u8(std::uint8_t v);
  void u16(std::uint16_t v);
  void u32(std::uint32_t v);
  void i32(std::int32_t v);
  void f32(float v);
  void f64(double v);
  void string(std::string_view s);
  void bytes(std::span<const std::uint8_t> data);  ///< uint8[]: count, then the bytes
  void sequence_length(std::uint32_t n) { u32(n); }
  /// Reserves `n` bytes of a uint8[] and returns where they start in data() (to fill in place).
  std::size_t reserve_bytes(std::uint32_t n);
  std::vector<std::uint8_t>& data() noexcept { return buf_; }
  std::vector<std::uint8_t> take() noexcept { return std::move(buf_); }

 private:
  void align(std::size_t n);
  void raw(const void* p, std::size_t n);
  std::vector<std::uint8_t> buf_;
};

/// Reads what CdrWriter writes (and big-endian CDR, header 00 00). Every read past the end, a
/// string without its NUL or an unknown encapsulation throws FormatError naming `what`.
class CdrReader {
 public:
  CdrReader(std::span<const std::uint8_t> data, std::string what);
  bool boolean() { return u8() != 0; }
  std::uint8_t u8();
  std::uint16_t u16();
  std::uint32_t u32();
  std::int32_t i32();
  float f32();
  double f64();
  std::string string();
  /// uint8[]: a view into the reader's data.
  std::span<const std::uint8_t> bytes();
  /// A sequence's element count, checked against the bytes left (each element >= min_size).
  std::uint32_t sequence_length(std::size_t min_element_size = 1);
  std::size_t remaining() const noexcept { return data_.size() - pos_; }
  bool big_endian() const noexcept { return big_endian_; }

 private:
  void align(std::size_t n);
  const std::uint8_t* take(std::size_t n);
  template <typename T>
  T primitive();
  std::span<const std::uint8_t> data_;
  std::string what_;
  std::size_t pos_ = 4;
  bool big_endian_ = false;
};

}  // namespace fovea::ros
