#pragma once
// SHA-256 (FIPS 180-4) through OpenSSL's EVP interface: checksums of streamed frame files,
// uploaded scene assets and cache snapshots. Hex output is lower-case.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace smokevis {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  std::string hexDigest();  // finishes; the object may not be updated afterwards

 private:
  void* ctx_;  // EVP_MD_CTX
};

std::string sha256Hex(std::string_view bytes);
// Throws InputError naming the file when it cannot be read.
std::string sha256File(const std::string& path);

}  // namespace smokevis
