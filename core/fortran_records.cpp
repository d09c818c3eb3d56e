#include "core/fortran_records.h"

#include "core/error.h"

namespace smokevis {

FortranRecordReader::FortranRecordReader(const std::string& file) : file_(file) {
  in_.open(file, std::ios::binary);
  if (!in_) throw InputError(file, "", "cannot open the file (missing or unreadable)");
  in_.seekg(0, std::ios::end);
  size_ = uint64_t(in_.tellg());
  in_.seekg(0);
}

std::string FortranRecordReader::recordName(const std::string& what) const {
  return "record " + std::to_string(index_ + 1) + (what.empty() ? "" : " (" + what + ")");
}

uint32_t FortranRecordReader::readMarker(uint64_t at, const std::string& what) {
  if (at + 4 > size_)
    throw InputError(file_, recordName(what),
                     "truncated: the file ends at byte " + std::to_string(size_) + " inside the record marker at byte " +
                         std::to_string(at) + " (was FDS still writing it?)");
  char b[4];
  in_.clear();
  in_.seekg(std::streamoff(at));
  in_.read(b, 4);
  if (!in_) throw InputError(file_, recordName(what), "read error at byte " + std::to_string(at));
  const int32_t n = loadLE<int32_t>(b);
  if (n < 0)
    throw InputError(file_, recordName(what),
                     "negative record length " + std::to_string(n) + " at byte " + std::to_string(at) +
                         ": gfortran sub-records (> 2 GiB) or not a Fortran unformatted sequential file");
  return uint32_t(n);
}

void FortranRecordReader::read(std::vector<char>& out, const std::string& what, int64_t expected_bytes) {
  const uint64_t start = pos_;
  const uint32_t n = readMarker(start, what);
  if (start + 8 + uint64_t(n) > size_)
    throw InputError(file_, recordName(what),
                     "truncated: record at byte " + std::to_string(start) + " declares " + std::to_string(n) +
                         " bytes but the file ends at byte " + std::to_string(size_) + " (was FDS still writing it?)");
  const uint32_t n2 = readMarker(start + 4 + n, what);
  if (n2 != n)
    throw InputError(file_, recordName(what),
                     "record markers disagree at byte " + std::to_string(start) + ": " + std::to_string(n) + " vs " +
                         std::to_string(n2) + " (corrupt file, or not a little-endian gfortran file)");
  if (expected_bytes >= 0 && int64_t(n) != expected_bytes)
    throw InputError(file_, recordName(what),
                     "payload is " + std::to_string(n) + " bytes, expected " + std::to_string(expected_bytes) +
                         " (file does not match the grid in the header / .smv)");
  out.resize(n);
  in_.clear();
  in_.seekg(std::streamoff(start + 4));
  in_.read(out.data(), n);
  if (!in_) throw InputError(file_, recordName(what), "read error at byte " + std::to_string(start + 4));
  pos_ = start + 8 + n;
  ++index_;
}

uint64_t FortranRecordReader::skip(const std::string& what) {
  const uint64_t start = pos_;
  const uint32_t n = readMarker(start, what);
  if (start + 8 + uint64_t(n) > size_)
    throw InputError(file_, recordName(what),
                     "truncated: record at byte " + std::to_string(start) + " declares " + std::to_string(n) +
                         " bytes but the file ends at byte " + std::to_string(size_));
  const uint32_t n2 = readMarker(start + 4 + n, what);
  if (n2 != n)
    throw InputError(file_, recordName(what),
                     "record markers disagree at byte " + std::to_string(start) + ": " + std::to_string(n) + " vs " +
                         std::to_string(n2));
  pos_ = start + 8 + n;
  ++index_;
  return n;
}

void FortranRecordReader::readAt(uint64_t payload_offset, uint64_t n, char* out, const std::string& what) {
  if (payload_offset + n > size_)
    throw InputError(file_, what, "truncated: needs bytes up to " + std::to_string(payload_offset + n) +
                                      ", the file has " + std::to_string(size_) + " (file changed since indexed?)");
  in_.clear();
  in_.seekg(std::streamoff(payload_offset));
  in_.read(out, std::streamsize(n));
  if (!in_) throw InputError(file_, what, "read error at byte " + std::to_string(payload_offset));
}

}  // namespace smokevis
