// Values to bytes and back, bit for bit, for the messages between ranks (ranks.h): numbers in the
// machine's own layout (every rank of a job runs the same binary on the same kind of machine),
// strings and vectors with their length first. One field list per type serves both directions:
//
//   template <class Io> void Fields(Io& io, Point& p) { io(p.x, p.y, p.label); }
//
// ByteWriter reads the fields, ByteReader sets them; a message cut short or overrun throws.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "kernel/core/vec3.h"

namespace triaxcal::calibrate::distributed {

class ByteWriter {
 public:
  template <class... T>
  void operator()(const T&... values) {
    (Put(values), ...);
  }
  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  template <class T>
  void Put(const T& value) {
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
    } else {
      Fields(*this, const_cast<T&>(value));  // found by argument-dependent lookup or below
    }
  }
  void Put(const std::string& s) {
    Put(static_cast<std::uint64_t>(s.size()));
    bytes_.append(s);
  }
  void Put(const kernel::Vec3& v) { (*this)(v.x, v.y, v.z); }
  template <class T>
  void Put(const std::vector<T>& values) {
    Put(static_cast<std::uint64_t>(values.size()));
    for (const T& v : values) Put(v);
  }
  template <class T, std::size_t N>
  void Put(const std::array<T, N>& values) {
    for (const T& v : values) Put(v);
  }
  void Put(const std::vector<bool>& values) {
    Put(static_cast<std::uint64_t>(values.size()));
    for (const bool v : values) Put(v);
  }
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <class... T>
  void operator()(T&... values) {
    (Get(values), ...);
  }
  bool AtEnd() const { return at_ == bytes_.size(); }
  // Throws unless every byte was read: a field list that differs between writer and reader.
  void ExpectEnd() const {
    if (!AtEnd()) throw std::runtime_error("a message between ranks has bytes left over");
  }

 private:
  void Need(std::size_t n) const {
    if (bytes_.size() - at_ < n) throw std::runtime_error("a message between ranks is cut short");
  }
  template <class T>
  void Get(T& value) {
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      Need(sizeof value);
      std::memcpy(&value, bytes_.data() + at_, sizeof value);
      at_ += sizeof value;
    } else {
      Fields(*this, value);
    }
  }
  std::uint64_t GetSize() {
    std::uint64_t n = 0;
    Get(n);
    return n;
  }
  void Get(std::string& s) {
    const std::uint64_t n = GetSize();
    Need(n);
    s.assign(bytes_.data() + at_, n);
    at_ += n;
  }
  void Get(kernel::Vec3& v) { (*this)(v.x, v.y, v.z); }
  template <class T>
  void Get(std::vector<T>& values) {
    const std::uint64_t n = GetSize();
    if (n > bytes_.size() - at_) throw std::runtime_error("a message between ranks is cut short");
    values.assign(n, T{});
    for (T& v : values) Get(v);
  }
  template <class T, std::size_t N>
  void Get(std::array<T, N>& values) {
    for (T& v : values) Get(v);
  }
  void Get(std::vector<bool>& values) {
    const std::uint64_t n = GetSize();
    Need(n);
    values.assign(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      bool v = false;
      Get(v);
      values[i] = v;
    }
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

// One value as a whole message, and back (bytes left over or missing throw).
template <class T>
std::string ToBytes(const T& value) {
  ByteWriter writer;
  writer(value);
  return writer.Take();
}

template <class T>
T FromBytes(const std::string& bytes) {
  T value{};
  ByteReader reader(bytes);
  reader(value);
  reader.ExpectEnd();
  return value;
}

}  // namespace triaxcal::calibrate::distributed
