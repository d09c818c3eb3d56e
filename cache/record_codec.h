#pragma once
// Little-endian byte writer/reader for the record payloads of cache snapshots (cache/snapshot.h).
// Floats are written as their IEEE-754 bit patterns, so a round trip is bit-exact. The reader
// checks every length and throws InputError(file, section, ...) instead of reading past the end,
// so a truncated or inconsistent payload is refused, never half-decoded.
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "core/error.h"
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

class RecordWriter {
 public:
  template <typename T>
  void u(T v) {
    for (size_t i = 0; i < sizeof(T); ++i) out_.push_back(char((uint64_t(v) >> (8 * i)) & 0xff));
  }
  void f(float v) {
    uint32_t b;
    std::memcpy(&b, &v, 4);
    u<uint32_t>(b);
  }
  void vec(const Vec3& v) {
    f(v.x);
    f(v.y);
    f(v.z);
  }
  void box(const Bounds3& b) {
    vec(b.lo);
    vec(b.hi);
  }
  void spectrum(const Spectrum& s) {
    for (int b = 0; b < kSpectrumBands; ++b) f(s[b]);
  }
  void str(const std::string& s) {
    u<uint32_t>(uint32_t(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class RecordReader {
 public:
  RecordReader(std::string_view b, std::string file, std::string section)
      : b_(b), file_(std::move(file)), section_(std::move(section)) {}
  template <typename T>
  T u() {
    need(sizeof(T));
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(uint8_t(b_[pos_ + i])) << (8 * i);
    pos_ += sizeof(T);
    return T(v);
  }
  float f() {
    const uint32_t b = u<uint32_t>();
    float v;
    std::memcpy(&v, &b, 4);
    return v;
  }
  Vec3 vec() {
    const float x = f(), y = f(), z = f();
    return {x, y, z};
  }
  Bounds3 box() {
    Bounds3 b;
    b.lo = vec();
    b.hi = vec();
    return b;
  }
  Spectrum spectrum() {
    Spectrum s;
    for (int b = 0; b < kSpectrumBands; ++b) s[b] = f();
    return s;
  }
  std::string str() {
    const uint32_t n = u<uint32_t>();
    need(n);
    std::string s(b_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  // A record count that must fit in what is left (each record at least `min_bytes` long).
  uint64_t count(size_t min_bytes) {
    const uint64_t n = u<uint64_t>();
    if (min_bytes > 0 && n > (b_.size() - pos_) / min_bytes) fail("record count larger than the payload can hold");
    return n;
  }
  bool atEnd() const { return pos_ == b_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file_, "sections/" + section_, "cannot decode record section: " + what);
  }
  void need(size_t n) const {
    if (n > b_.size() - pos_) fail("payload truncated (length runs past the end)");
  }

 private:
  std::string_view b_;
  size_t pos_ = 0;
  std::string file_, section_;
};

}  // namespace smokevis
