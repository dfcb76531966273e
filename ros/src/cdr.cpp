#include "fovea/ros/cdr.hpp"

#include <bit>
#include <cstring>

#include "fovea/core/errors.hpp"

namespace fovea::ros {

static_assert(std::endian::native == std::endian::little, "fovea's CDR assumes a little-endian host");

CdrWriter::CdrWriter() { buf_ = {0x00, 0x01, 0x00, 0x00}; }

void CdrWriter::align(std::size_t n) {
  const std::size_t off = (buf_.size() - 4) % n;
  if (off != 0) buf_.resize(buf_.size() + (n - off), 0);
}

void CdrWriter::raw(const void* p, std::size_t n) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  buf_.insert(buf_.end(), b, b + n);
}

void CdrWriter::u8(std::uint8_t v) { buf_.push_back(v); }
void CdrWriter::u16(std::uint16_t v) { align(2); raw(&v, 2); }
void CdrWriter::u32(std::uint32_t v) { align(4); raw(&v, 4); }
void CdrWriter::i32(std::int32_t v) { align(4); raw(&v, 4); }
void CdrWriter::f32(float v) { align(4); raw(&v, 4); }
void CdrWriter::f64(double v) { align(8); raw(&v, 8); }

void CdrWriter::string(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size() + 1));
  raw(s.data(), s.size());
  buf_.push_back(0);
}

void CdrWriter::bytes(std::span<const std::uint8_t> data) {
  u32(static_cast<std::uint32_t>(data.size()));
  raw(data.data(), data.size());
}

std::size_t CdrWriter::reserve_bytes(std::uint32_t n) {
  u32(n);
  const std::size_t at = buf_.size();
  buf_.resize(at + n, 0);
  return at;
}

CdrReader::CdrReader(std::span<const std::uint8_t> data, std::string what)
    : data_(data), what_(std::move(what)) {
  if (data_.size() < 4) throw FormatError(what_, "CDR: shorter than its 4-byte header");
  if (data_[0] != 0 || (data_[1] != 0 && data_[1] != 1)) {
    throw FormatError(what_, "CDR: unsupported encapsulation " + std::to_string(data_[0]) + " " +
                                 std::to_string(data_[1]) + " (plain CDR expected)");
  }
  big_endian_ = data_[1] == 0;
}

void CdrReader::align(std::size_t n) {
  const std::size_t off = (pos_ - 4) % n;
  if (off != 0) take(n - off);
}

const std::uint8_t* CdrReader::take(std::size_t n) {
  if (n > data_.size() - pos_) {
    throw FormatError(what_, "CDR: truncated at byte " + std::to_string(pos_) + " (" +
                                 std::to_string(n) + " more bytes needed, " +
                                 std::to_string(data_.size() - pos_) + " left)");
  }
  const std::uint8_t* p = data_.data() + pos_;
  pos_ += n;
  return p;
}

template <typename T>
T CdrReader::primitive() {
  align(sizeof(T));
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, take(sizeof(T)), sizeof(T));
  if (big_endian_) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

std::uint8_t CdrReader::u8() { return *take(1); }
std::uint16_t CdrReader::u16() { return primitive<std::uint16_t>(); }
std::uint32_t CdrReader::u32() { return primitive<std::uint32_t>(); }
std::int32_t CdrReader::i32() { return primitive<std::int32_t>(); }
float CdrReader::f32() { return primitive<float>(); }
double CdrReader::f64() { return primitive<double>(); }

std::string CdrReader::string() {
  const std::uint32_t n = u32();
  if (n == 0) return {};  // some writers send an empty string as length 0
  const std::uint8_t* p = take(n);
  if (p[n - 1] != 0) throw FormatError(what_, "CDR: string without its terminating NUL");
  return std::string(reinterpret_cast<const char*>(p), n - 1);
}

std::span<const std::uint8_t> CdrReader::bytes() {
  const std::uint32_t n = u32();
  return {take(n), n};
}

std::uint32_t CdrReader::sequence_length(std::size_t min_element_size) {
  const std::uint32_t n = u32();
  if (min_element_size > 0 && n > remaining() / min_element_size) {
    throw FormatError(what_, "CDR: sequence of " + std::to_string(n) +
                                 " elements is longer than the message");
  }
  return n;
}

}  // namespace fovea::ros
