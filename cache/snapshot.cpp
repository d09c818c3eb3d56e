#include "cache/snapshot.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/digest.h"
#include "core/error.h"

namespace smokevis {
namespace {

constexpr char kMagic[8] = {'S', 'V', 'C', 'A', 'C', 'H', 'E', '1'};
constexpr size_t kDigestBytes = 32;

template <typename T>
void put(std::string& out, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(char((uint64_t(v) >> (8 * i)) & 0xff));
}

struct Reader {
  std::string_view b;
  size_t pos = 0;
  const std::string& file;
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(uint8_t(b[pos + i])) << (8 * i);
    pos += sizeof(T);
    return T(v);
  }
  std::string_view bytes(size_t n, const char* what) {
    need(n, what);
    std::string_view s = b.substr(pos, n);
    pos += n;
    return s;
  }
  void need(size_t n, const char* what) const {
    if (n > b.size() - pos) throw InputError(file, what, "snapshot truncated or corrupt (length runs past the end)");
  }
};

std::string rawDigest(std::string_view bytes) {
  const std::string hex = sha256Hex(bytes);
  std::string raw(kDigestBytes, '\0');
  for (size_t i = 0; i < kDigestBytes; ++i) raw[i] = char(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return raw;
}

}  // namespace

std::string encodeSnapshot(const CacheSnapshot& s) {
  std::string out(kMagic, sizeof kMagic);
  put<uint32_t>(out, kSnapshotVersion);
  const std::string meta = s.meta.dump();
  put<uint32_t>(out, uint32_t(meta.size()));
  out += meta;
  put<uint32_t>(out, uint32_t(s.sections.size()));
  for (const auto& sec : s.sections) {
    put<uint16_t>(out, uint16_t(sec.kind.size()));
    out += sec.kind;
    put<uint64_t>(out, uint64_t(sec.payload.size()));
    out += sec.payload;
  }
  out += rawDigest(out);
  return out;
}

CacheSnapshot decodeSnapshot(std::string_view b, const std::string& file) {
  if (b.size() < sizeof kMagic + 4 + kDigestBytes || std::memcmp(b.data(), kMagic, sizeof kMagic) != 0)
    throw InputError(file, "header", "not a smokevis cache snapshot (bad magic)");
  const std::string_view body = b.substr(0, b.size() - kDigestBytes);
  if (rawDigest(body) != b.substr(b.size() - kDigestBytes))
    throw InputError(file, "checksum", "snapshot checksum mismatch: the file is corrupt or truncated; refusing it");
  Reader r{body, sizeof kMagic, file};
  const uint32_t version = r.get<uint32_t>("version");
  if (version != kSnapshotVersion)
    throw InputError(file, "version", "snapshot container version " + std::to_string(version) +
                                          " is not supported (this build reads version " +
                                          std::to_string(kSnapshotVersion) + ")");
  CacheSnapshot s;
  const uint32_t meta_len = r.get<uint32_t>("meta");
  try {
    s.meta = nlohmann::json::parse(r.bytes(meta_len, "meta"));
  } catch (const nlohmann::json::exception&) {
    throw InputError(file, "meta", "snapshot metadata is not valid JSON");
  }
  const uint32_t count = r.get<uint32_t>("sections");
  for (uint32_t i = 0; i < count; ++i) {
    SnapshotSection sec;
    const uint16_t n = r.get<uint16_t>("section name");
    sec.kind = std::string(r.bytes(n, "section name"));
    const uint64_t len = r.get<uint64_t>("section payload");
    sec.payload = std::string(r.bytes(size_t(len), "section payload"));
    s.sections.push_back(std::move(sec));
  }
  if (r.pos != body.size()) throw InputError(file, "sections", "trailing bytes after the last section");
  return s;
}

uint64_t writeSnapshotFile(const CacheSnapshot& snapshot, const std::string& path) {
  const std::string bytes = encodeSnapshot(snapshot);
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (!p.parent_path().empty()) fs::create_directories(p.parent_path());
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) throw std::runtime_error("cannot write snapshot " + tmp);
  }
  if (int fd = ::open(tmp.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  fs::rename(tmp, p);
  return bytes.size();
}

CacheSnapshot readSnapshotFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the snapshot");
  std::ostringstream ss;
  ss << in.rdbuf();
  return decodeSnapshot(ss.str(), path);
}

}  // namespace smokevis
