#include "core/fds_smoke3d.h"

#include <cmath>

#include "core/error.h"
#include "core/fortran_records.h"

namespace smokevis::fds {

Smoke3dFile::Smoke3dFile(const std::string& file, int ei, int ej, int ek) : file_(file) {
  FortranRecordReader r(file);
  std::vector<char> rec;
  r.read(rec, "SMOKE3D header", 32);
  int32_t h[8];
  for (int n = 0; n < 8; ++n) h[n] = loadLE<int32_t>(rec.data() + 4 * n);
  if (h[0] != 1)
    throw InputError(file, "record 1 (SMOKE3D header)",
                     "first word is " + std::to_string(h[0]) + ", expected 1 (wrong byte order or not a .s3d file)");
  if (h[1] != 0)
    throw InputError(file, "record 1 (SMOKE3D header)",
                     "unknown SMOKE3D version " + std::to_string(h[1]) + " (version 0, FDS 6, is supported)");
  ibar_ = h[3] - h[2];
  jbar_ = h[5] - h[4];
  kbar_ = h[7] - h[6];
  if (ibar_ < 1 || jbar_ < 1 || kbar_ < 1)
    throw InputError(file, "record 1 (SMOKE3D header)", "implausible grid extents");
  if ((ei > 0 && ibar_ != ei) || (ej > 0 && jbar_ != ej) || (ek > 0 && kbar_ != ek))
    throw InputError(file, "record 1 (SMOKE3D header)",
                     "grid " + std::to_string(ibar_) + " x " + std::to_string(jbar_) + " x " + std::to_string(kbar_) +
                         " cells does not match the mesh in the .smv (" + std::to_string(ei) + " x " +
                         std::to_string(ej) + " x " + std::to_string(ek) + ")");
  const int64_t n = int64_t(nodes());
  while (!r.atEnd()) {
    const std::string frame = "frame " + std::to_string(frames_.size() + 1);
    Smoke3dFrameInfo fi;
    r.read(rec, frame + " time", 4);
    fi.time = loadLE<float>(rec.data());
    r.read(rec, frame + " nchars_in, nchars_out", 8);
    fi.nchars_in = loadLE<int32_t>(rec.data());
    fi.nchars_out = loadLE<int32_t>(rec.data() + 4);
    if (fi.nchars_in != n)
      throw InputError(file, frame + " nchars_in, nchars_out",
                       "nchars_in = " + std::to_string(fi.nchars_in) + ", expected the node count " + std::to_string(n));
    if (fi.nchars_out < 0)
      throw InputError(file, frame, "negative compressed length " + std::to_string(fi.nchars_out));
    fi.data_offset = r.position() + 4;
    const uint64_t len = r.skip(frame + " RLE data");
    if (int64_t(len) < fi.nchars_out)
      throw InputError(file, frame + " RLE data",
                       "record holds " + std::to_string(len) + " bytes, nchars_out says " + std::to_string(fi.nchars_out));
    if (!frames_.empty() && !(fi.time >= frames_.back().time))
      throw InputError(file, frame + " time", "times must not decrease");
    frames_.push_back(fi);
  }
}

std::vector<uint8_t> Smoke3dFile::decode(size_t f) const {
  const Smoke3dFrameInfo& fi = frames_.at(f);
  FortranRecordReader r(file_);
  const std::string what = "frame " + std::to_string(f + 1) + " RLE data";
  std::vector<char> buf(size_t(fi.nchars_out));
  r.readAt(fi.data_offset, buf.size(), buf.data(), what);
  std::vector<uint8_t> out(size_t(fi.nchars_in));
  rleDecode(reinterpret_cast<const uint8_t*>(buf.data()), buf.size(), out.data(), out.size(), file_, what);
  return out;
}

void rleDecode(const uint8_t* in, size_t n_in, uint8_t* out, size_t n_out, const std::string& file,
               const std::string& what) {
  size_t i = 0, o = 0;
  while (i < n_in) {
    const uint8_t c = in[i];
    if (c == 255) {
      if (i + 2 >= n_in) throw InputError(file, what, "RLE run marker at byte " + std::to_string(i) + " is cut off");
      const uint8_t v = in[i + 1];
      const size_t count = in[i + 2];
      if (o + count > n_out)
        throw InputError(file, what, "RLE data decodes to more than " + std::to_string(n_out) + " bytes");
      for (size_t k = 0; k < count; ++k) out[o + k] = v;
      o += count;
      i += 3;
    } else {
      if (o >= n_out) throw InputError(file, what, "RLE data decodes to more than " + std::to_string(n_out) + " bytes");
      out[o++] = c;
      ++i;
    }
  }
  if (o != n_out)
    throw InputError(file, what, "RLE data decodes to " + std::to_string(o) + " bytes, expected " + std::to_string(n_out));
}

float smoke3dByteToExtinction(uint8_t b, double dx) {
  if (b >= 254) return float(std::log(508.0) / dx);
  return float(-std::log1p(-double(b) / 254.0) / dx);
}

}  // namespace smokevis::fds
