#pragma once
// Little-endian byte writer/reader for the record payloads of cache snapshots (cache/snapshot.h).
// Floats are written as their IEEE-754 bit patterns, so a round trip is bit-exact. The reader
// checks every length and throws InputError(file, section, ...) instead of reading past the end,
// so a truncated or inconsistent payload is refused, never half-decoded. The record types every
// snapshot section shares (surface ARIC, volume ARIC, spatio-temporal records of either) have their
// field-by-field codec here, so a record is written the same way whichever cache holds it.
#include <concepts>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

#include "cache/aric_record.h"
#include "cache/temporal_record.h"
#include "cache/volume_record.h"
#include "core/camera.h"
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
  void d(double v) {
    uint64_t b;
    std::memcpy(&b, &v, 8);
    u<uint64_t>(b);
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
  // fields() visitors (below).
  void field(float v) { f(v); }
  void field(double v) { d(v); }
  void field(bool v) { u<uint8_t>(v ? 1 : 0); }
  void field(int32_t v) { u<int32_t>(v); }
  void field(uint32_t v) { u<uint32_t>(v); }
  void field(uint64_t v) { u<uint64_t>(v); }
  void field(const Vec3& v) { vec(v); }
  void field(const Spectrum& s) { spectrum(s); }
  void field(const std::string& s) { str(s); }
  template <class E>
    requires std::is_enum_v<E>
  void field(E e) {
    u<std::underlying_type_t<E>>(static_cast<std::underlying_type_t<E>>(e));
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
  double d() {
    const uint64_t b = u<uint64_t>();
    double v;
    std::memcpy(&v, &b, 8);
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
  // fields() visitors (below); an enum is read as its underlying value (the caller checks its range).
  void field(float& v) { v = f(); }
  void field(double& v) { v = d(); }
  void field(bool& v) {
    const uint8_t b = u<uint8_t>();
    if (b > 1) fail("a flag is not 0 or 1");
    v = b == 1;
  }
  void field(int32_t& v) { v = u<int32_t>(); }
  void field(uint32_t& v) { v = u<uint32_t>(); }
  void field(uint64_t& v) { v = u<uint64_t>(); }
  void field(Vec3& v) { v = vec(); }
  void field(Spectrum& s) { s = spectrum(); }
  void field(std::string& s) { s = str(); }
  template <class E>
    requires std::is_enum_v<E>
  void field(E& e) {
    e = static_cast<E>(u<std::underlying_type_t<E>>());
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

// ---- records: fields(io, x) visits every stored field of x in order; io is a RecordWriter (x
// const or not: writes) or a RecordReader (reads into x), so each layout is written down once.
// IEEE bit patterns; `fade` is not stored (1 in held records). Sizes are for count() checks. ----

template <class T, class U>
concept FieldsOf = std::same_as<std::remove_const_t<T>, U>;

// Surface ARIC (cache/aric_record.h): p, n, u, v, len[8], E, G1[8], G2[8], Grot1[8], Grot2[8],
// E_stderr_lux, id.
inline constexpr size_t kAricRecordBytes = 4 * (12 + kAricAxes + (1 + 4 * kAricAxes) * kSpectrumBands + 2);
template <class IO, class R>
  requires FieldsOf<R, AricRecord>
void fields(IO& io, R& rec) {
  for (auto* v : {&rec.p, &rec.n, &rec.u, &rec.v}) io.field(*v);
  for (auto& l : rec.len) io.field(l);
  io.field(rec.E);
  for (auto* g : {&rec.G1, &rec.G2, &rec.Grot1, &rec.Grot2})
    for (auto& s : *g) io.field(s);
  io.field(rec.E_stderr_lux);
  io.field(rec.id);
}

// Volume ARIC (cache/volume_record.h): p, len[18], spherical (u8), phi, G1[18], G2[18],
// phi_stderr_rel, id.
inline constexpr size_t kVolumeRecordBytes = 4 * (3 + kVolumeAxes + (1 + 2 * kVolumeAxes) * kSpectrumBands + 2) + 1;
template <class IO, class R>
  requires FieldsOf<R, VolumeRecord>
void fields(IO& io, R& rec) {
  io.field(rec.p);
  for (auto& l : rec.len) io.field(l);
  io.field(rec.spherical);
  io.field(rec.phi);
  for (auto* g : {&rec.G1, &rec.G2})
    for (auto& s : *g) io.field(s);
  io.field(rec.phi_stderr_rel);
  io.field(rec.id);
}

// Spatio-temporal record (cache/temporal_record.h) of either payload: n_s, n_e, t_s, t_m, t_e,
// R_start, R_mid, R_end, open, model_ok, id.
inline constexpr size_t temporalRecordBytes(size_t payload_bytes) { return 8 + 24 + 3 * payload_bytes + 2 + 4; }
template <class IO, class R>
  requires(FieldsOf<R, TemporalRecord<AricRecord>> || FieldsOf<R, TemporalRecord<VolumeRecord>>)
void fields(IO& io, R& rec) {
  io.field(rec.n_s);
  io.field(rec.n_e);
  for (auto* t : {&rec.t_s, &rec.t_m, &rec.t_e}) io.field(*t);
  for (auto* p : {&rec.r_s, &rec.r_m, &rec.r_e}) fields(io, *p);
  io.field(rec.open);
  io.field(rec.model_ok);
  io.field(rec.id);
}

// A camera (core/camera.h): position, look_at, up, vfov, width, height (48 bytes).
template <class IO, class C>
  requires FieldsOf<C, Camera>
void fields(IO& io, C& c) {
  for (auto* v : {&c.position, &c.look_at, &c.up}) io.field(*v);
  io.field(c.vfov_degrees);
  io.field(c.width);
  io.field(c.height);
}

}  // namespace smokevis
