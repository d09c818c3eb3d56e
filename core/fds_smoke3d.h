#pragma once
// SMOKE3D output of FDS (`CHID_<m>_<n>.s3d`): per frame, one byte per grid node, run-length
// encoded (smvv.f90 RLE). For soot the byte is the opacity of one x-cell of smoke,
// b = NINT(254·(1 − exp(−Km·ρ_soot·DX))), so K = Km·ρ_soot = −ln(1 − b/254)/DX
// (../shared/data/fds/FORMATS.md §7). Frames are indexed on open and decoded on demand.
#include <cstdint>
#include <string>
#include <vector>

namespace smokevis::fds {

struct Smoke3dFrameInfo {
  float time = 0;
  int32_t nchars_in = 0, nchars_out = 0;
  uint64_t data_offset = 0;  // payload byte offset of the RLE record in the file
};

class Smoke3dFile {
 public:
  // Indexes every frame. Checks the header (endian word 1, version 0) and, if expect_* > 0, the
  // cell counts against the mesh in the .smv. Throws InputError naming the file and the record.
  explicit Smoke3dFile(const std::string& file, int expect_ibar = -1, int expect_jbar = -1, int expect_kbar = -1);

  const std::string& file() const { return file_; }
  int ibar() const { return ibar_; }
  int jbar() const { return jbar_; }
  int kbar() const { return kbar_; }
  size_t nodes() const { return size_t(ibar_ + 1) * size_t(jbar_ + 1) * size_t(kbar_ + 1); }
  const std::vector<Smoke3dFrameInfo>& frames() const { return frames_; }

  // Decoded node bytes of frame f, Fortran order over 0..IBAR × 0..JBAR × 0..KBAR.
  std::vector<uint8_t> decode(size_t f) const;

 private:
  std::string file_;
  int ibar_ = 0, jbar_ = 0, kbar_ = 0;
  std::vector<Smoke3dFrameInfo> frames_;
};

// Smokeview RLE: 0xFF value count → count × value; any other byte is a literal. The output must be
// exactly n_out bytes. `file`/`what` name the frame in the error.
void rleDecode(const uint8_t* in, size_t n_in, uint8_t* out, size_t n_out, const std::string& file,
               const std::string& what);

// Inverse of the soot byte: extinction coefficient K (1/m) for byte b with first x-cell width dx.
// b = 254 is saturation (K·dx ≥ ln 508); it maps to the threshold ln(508)/dx, a lower bound.
float smoke3dByteToExtinction(uint8_t b, double dx);

}  // namespace smokevis::fds
