// Little-endian encoding of the values a library file holds, independent of the host's byte
// order, with a reader that refuses to run past the end of its bytes. Private to planner/: the
// library and roadmap files share it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

#include "deformd/planner/geometry.h"

namespace deformd::planner::library_detail {

// Raised when a read would pass the end of the bytes; the loader turns it into a user message.
struct OutOfBytes : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ByteWriter {
 public:
  void U8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void U64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void F64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    U64(bits);
  }
  void Text(std::string_view s) {
    U64(s.size());
    bytes_.append(s.data(), s.size());
  }
  void Vector(const Eigen::VectorXd& v) {
    U64(static_cast<std::uint64_t>(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) F64(v[i]);
  }
  // n doubles in a row (a little-endian host copies them whole: a pipe library holds 3.6 million).
  void F64s(const double* v, std::size_t n) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    bytes_.append(reinterpret_cast<const char*>(v), 8 * n);
#else
    for (std::size_t i = 0; i < n; ++i) F64(v[i]);
#endif
  }
  void Point(const Eigen::Vector3d& p) {
    F64(p.x());
    F64(p.y());
    F64(p.z());
  }
  void Isometry(const Pose& X) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) F64(X.matrix()(r, c));
  }
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}

  std::uint8_t U8() {
    Need(1);
    return static_cast<std::uint8_t>(bytes_[pos_++]);
  }
  std::uint32_t U32() {
    Need(4);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= std::uint32_t{static_cast<std::uint8_t>(bytes_[pos_++])} << (8 * i);
    return v;
  }
  std::uint64_t U64() {
    Need(8);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
      v |= std::uint64_t{static_cast<std::uint8_t>(bytes_[pos_++])} << (8 * i);
    return v;
  }
  double F64() {
    const std::uint64_t bits = U64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  std::string Text() {
    const std::uint64_t n = Count(1);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  Eigen::VectorXd Vector() {
    const std::uint64_t n = Count(8);
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    for (std::uint64_t i = 0; i < n; ++i) v[static_cast<Eigen::Index>(i)] = F64();
    return v;
  }
  void F64s(double* v, std::size_t n) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    if (n > remaining() / 8) throw OutOfBytes("needs " + std::to_string(8 * n) + " more bytes");
    std::memcpy(v, bytes_.data() + pos_, 8 * n);
    pos_ += 8 * n;
#else
    for (std::size_t i = 0; i < n; ++i) v[i] = F64();
#endif
  }
  Eigen::Vector3d Point() {
    Eigen::Vector3d p;
    p.x() = F64();
    p.y() = F64();
    p.z() = F64();
    return p;
  }
  Pose Isometry() {
    Pose X = Pose::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) X.matrix()(r, c) = F64();
    return X;
  }
  // A count of items of `item_bytes` each that must still fit in the remaining bytes.
  std::uint64_t Count(std::uint64_t item_bytes) {
    const std::uint64_t n = U64();
    if (item_bytes != 0 && n > remaining() / item_bytes) {
      throw OutOfBytes("a count of " + std::to_string(n) + " items runs past the end");
    }
    return n;
  }
  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  void Need(std::size_t n) const {
    if (remaining() < n) throw OutOfBytes("needs " + std::to_string(n) + " more bytes");
  }
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

}  // namespace deformd::planner::library_detail
