#pragma once
// Fortran "unformatted sequential" files as gfortran writes them (all FDS binary output):
// every WRITE is one record `int32 n | n bytes | int32 n`, little-endian on x86-64.
// ../shared/data/fds/FORMATS.md §4. Records > 2 GiB (gfortran sub-records with negative markers)
// are rejected with a clear error.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace smokevis {

class FortranRecordReader {
 public:
  // Throws InputError(file, "", ...) if the file cannot be opened.
  explicit FortranRecordReader(const std::string& file);

  const std::string& file() const { return file_; }
  uint64_t fileSize() const { return size_; }
  uint64_t position() const { return pos_; }
  bool atEnd() const { return pos_ >= size_; }
  int recordsRead() const { return index_; }

  // Reads the next record into `out`. `what` names the record in error messages
  // ("record 3 (PLOT3D data)"). `expected_bytes` >= 0 checks the payload length.
  // Throws InputError naming the file, the record and the byte offset on truncation, on
  // disagreeing markers or on a length mismatch.
  void read(std::vector<char>& out, const std::string& what, int64_t expected_bytes = -1);
  // Skips the next record (checks its markers); returns its payload length.
  uint64_t skip(const std::string& what);
  // Reads `n` bytes of the payload of the record starting at byte `offset` (a previously indexed
  // record), without touching the sequential position.
  void readAt(uint64_t payload_offset, uint64_t n, char* out, const std::string& what);
  void seek(uint64_t pos) { pos_ = pos; }

  std::string recordName(const std::string& what) const;

 private:
  uint32_t readMarker(uint64_t at, const std::string& what);
  std::string file_;
  std::ifstream in_;
  uint64_t size_ = 0, pos_ = 0;
  int index_ = 0;
};

template <typename T>
inline T loadLE(const char* p) {  // x86-64 is little-endian, as FDS's files are
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace smokevis
