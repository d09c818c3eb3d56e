#include "core/fds_smv.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace smokevis::fds {
namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> tokens(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> t;
  std::string w;
  while (is >> w) t.push_back(w);
  return t;
}

class Lines {
 public:
  Lines(const std::string& file, std::vector<std::string> lines) : file_(file), lines_(std::move(lines)) {}
  size_t size() const { return lines_.size(); }
  const std::string& operator[](size_t i) const { return lines_[i]; }
  // The data line `i` of the entry starting at line `key_line` (keyword `key`).
  const std::string& data(size_t key_line, size_t i, const std::string& key) const {
    if (key_line + i >= lines_.size())
      throw InputError(file_, where(key_line, key), "entry truncated: the file ends before its line " + std::to_string(i));
    return lines_[key_line + i];
  }
  std::string where(size_t line, const std::string& key) const {
    return "line " + std::to_string(line + 1) + " (" + key + ")";
  }
  double number(size_t key_line, const std::string& tok, const std::string& key) const {
    try {
      size_t used = 0;
      const double v = std::stod(tok, &used);
      if (used != tok.size()) throw std::invalid_argument(tok);
      return v;
    } catch (const std::exception&) {
      throw InputError(file_, where(key_line, key), "expected a number, found '" + tok + "'");
    }
  }
  std::vector<double> numbers(size_t key_line, size_t i, size_t count, const std::string& key) const {
    const auto t = tokens(data(key_line, i, key));
    if (t.size() < count)
      throw InputError(file_, where(key_line + i, key),
                       "expected " + std::to_string(count) + " numbers, found " + std::to_string(t.size()));
    std::vector<double> v;
    for (size_t n = 0; n < count; ++n) v.push_back(number(key_line + i, t[n], key));
    return v;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<std::string> lines_;
};

std::string resolve(const std::string& dir, const std::string& name) {
  std::filesystem::path p(name);
  if (p.is_absolute()) return name;
  return (std::filesystem::path(dir) / p).lexically_normal().string();
}

bool fileExists(const std::string& f) {
  std::error_code ec;
  return std::filesystem::is_regular_file(f, ec);
}

// The digits of f ending at `end` after an '_' (at most 9 of them, so they fit an int): their
// value, or -1. Hand-parsed, not std::regex: its recursion overflows the stack on long lines.
int numberAfterUnderscore(const std::string& f, size_t end) {
  size_t b = end;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(f[b - 1]))) --b;
  if (b == end || end - b > 9 || b == 0 || f[b - 1] != '_') return -1;
  return std::stoi(f.substr(b, end - b));
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// "<chid>_<mesh>.xyz": the mesh index (0-based), or -1.
int xyzMesh(const std::string& f) {
  if (!endsWith(f, ".xyz")) return -1;
  const int n = numberAfterUnderscore(f, f.size() - 4);
  return n > 0 ? n - 1 : -1;
}

// "<chid>_<mesh>_<s>p<cc>.q": the dump time s + cc / 100 (FDS's exact time in the name).
bool plot3dFileTime(const std::string& f, double* t) {
  if (!endsWith(f, ".q") || f.size() < 6) return false;
  const size_t e = f.size() - 2;  // f[e-2..e-1] are the hundredths, f[e-3] is 'p'
  if (!std::isdigit(static_cast<unsigned char>(f[e - 1])) || !std::isdigit(static_cast<unsigned char>(f[e - 2])) ||
      f[e - 3] != 'p')
    return false;
  const int whole = numberAfterUnderscore(f, e - 3);
  if (whole < 0) return false;
  *t = whole + ((f[e - 2] - '0') * 10 + (f[e - 1] - '0')) / 100.0;
  return true;
}

}  // namespace

bool Smoke3dEntry::isSoot() const {
  const std::string u = quantity.label;
  return mass_extinction > 0 || u.find("SOOT") != std::string::npos || quantity.short_label == "rho_C";
}

int SmvCase::findQuantity(const std::array<Quantity, 5>& q, const std::string& s) {
  for (int n = 0; n < 5; ++n)
    if (q[size_t(n)].label.find(s) != std::string::npos || q[size_t(n)].short_label == s) return n;
  return -1;
}

SmvCase readSmv(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "", "cannot open the .smv file (missing or unreadable)");
  std::vector<std::string> raw;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    raw.push_back(l);
  }
  const Lines L(file, std::move(raw));
  SmvCase c;
  c.file = file;
  c.dir = std::filesystem::path(file).parent_path().string();
  if (c.dir.empty()) c.dir = ".";

  Vec3d pending_offset;
  bool have_times = false;
  int nmeshes_declared = -1;
  std::vector<std::pair<int, std::string>> xyz;  // (mesh or -1, file)

  for (size_t i = 0; i < L.size(); ++i) {
    const std::string& line = L[i];
    if (line.empty() || !std::isalpha(static_cast<unsigned char>(line[0]))) continue;
    const auto tok = tokens(line);
    const std::string& key = tok[0];
    auto meshFor = [&](const std::string& k) -> MeshInfo& {
      if (c.meshes.empty()) throw InputError(file, L.where(i, k), k + " before any GRID entry");
      return c.meshes.back();
    };
    if (key == "FDSVERSION") {
      c.fds_version = trim(L.data(i, 1, key));
    } else if (key == "CHID") {
      c.chid = trim(L.data(i, 1, key));
    } else if (key == "TITLE") {
      c.title = trim(L.data(i, 1, key));
    } else if (key == "NMESHES") {
      nmeshes_declared = int(L.numbers(i, 1, 1, key)[0]);
    } else if (key == "TIMES") {
      const auto v = L.numbers(i, 1, 2, key);
      c.t_begin = v[0];
      c.t_end = v[1];
      have_times = true;
    } else if (key == "OFFSET") {
      const auto v = L.numbers(i, 1, 3, key);
      pending_offset = {v[0], v[1], v[2]};
    } else if (key == "GRID") {
      MeshInfo m;
      m.id = tok.size() > 1 ? tok[1] : "MESH" + std::to_string(c.meshes.size() + 1);
      const auto v = L.numbers(i, 1, 3, key);
      // Cell counts up to 1e5 per axis and 2^31 / 20 cells a mesh (what the PLOT3D reader
      // accepts): the node lists below are filled from them, and int(1e10) is no count.
      for (int a = 0; a < 3; ++a)
        if (!(v[a] >= 1 && v[a] <= 1e5))
          throw InputError(file, L.where(i + 1, key), "IBAR, JBAR, KBAR must be in [1, 100000], got " + std::to_string(v[a]));
      m.ibar = int(v[0]);
      m.jbar = int(v[1]);
      m.kbar = int(v[2]);
      if (double(m.ibar + 1) * (m.jbar + 1) * (m.kbar + 1) > double(int64_t(1) << 31) / 20)
        throw InputError(file, L.where(i + 1, key), "IBAR x JBAR x KBAR is too large for one mesh");
      m.offset = pending_offset;
      pending_offset = {};
      c.meshes.push_back(std::move(m));
    } else if (key == "PDIM") {
      MeshInfo& m = meshFor(key);
      const auto v = L.numbers(i, 1, 6, key);
      m.lo = {v[0], v[2], v[4]};
      m.hi = {v[1], v[3], v[5]};
      if (!(m.hi.x > m.lo.x && m.hi.y > m.lo.y && m.hi.z > m.lo.z))
        throw InputError(file, L.where(i + 1, key), "mesh bounds XS<XF, YS<YF, ZS<ZF expected");
    } else if (key == "TRNX" || key == "TRNY" || key == "TRNZ") {
      MeshInfo& m = meshFor(key);
      const int axis = key[3] - 'X';
      const int nnodes = (axis == 0 ? m.ibar : axis == 1 ? m.jbar : m.kbar) + 1;
      const int noc = int(L.numbers(i, 1, 1, key)[0]);
      if (noc < 0) throw InputError(file, L.where(i + 1, key), "negative number of control lines");
      std::vector<double>& dst = axis == 0 ? m.x : axis == 1 ? m.y : m.z;
      dst.clear();
      for (int n = 0; n < nnodes; ++n) {
        const size_t li = 2 + size_t(noc) + size_t(n);
        const auto v = L.numbers(i, li, 2, key);
        if (int(v[0]) != n)
          throw InputError(file, L.where(i + li, key),
                           "node index " + std::to_string(n) + " expected, found " + std::to_string(int(v[0])));
        if (n > 0 && !(v[1] > dst.back()))
          throw InputError(file, L.where(i + li, key), "node coordinates must increase");
        dst.push_back(v[1]);
      }
    } else if (key == "XYZ") {
      const std::string f = trim(L.data(i, 1, key));
      const int mesh = xyzMesh(f);
      xyz.emplace_back(mesh, resolve(c.dir, f));
    } else if (key == "PL3D") {
      if (tok.size() < 3) throw InputError(file, L.where(i, key), "expected 'PL3D time mesh'");
      Plot3dEntry e;
      e.smv_time_text = tok[1];
      e.mesh = int(L.number(i, tok[2], key)) - 1;
      const std::string f = trim(L.data(i, 1, key));
      e.file = resolve(c.dir, f);
      // FDS writes the .smv time as (I8,'.',I0): 10.03 s appears as "10.3". The file name is right.
      if (!plot3dFileTime(f, &e.time))
        e.time = L.number(i, tok[1], key);
      for (size_t n = 0; n < 5; ++n) {
        e.quantities[n].label = trim(L.data(i, 2 + 3 * n, key));
        e.quantities[n].short_label = trim(L.data(i, 3 + 3 * n, key));
        e.quantities[n].units = trim(L.data(i, 4 + 3 * n, key));
      }
      e.exists = fileExists(e.file);
      c.plot3d.push_back(std::move(e));
    } else if (key == "SMOKF3D" || key == "SMOKE3D") {
      if (tok.size() < 2) throw InputError(file, L.where(i, key), "expected '" + key + " mesh [Km]'");
      Smoke3dEntry e;
      e.keyword = key;
      e.mesh = int(L.number(i, tok[1], key)) - 1;
      e.mass_extinction = tok.size() > 2 ? L.number(i, tok[2], key) : 0.0;
      e.file = resolve(c.dir, trim(L.data(i, 1, key)));
      e.quantity.label = trim(L.data(i, 2, key));
      e.quantity.short_label = trim(L.data(i, 3, key));
      e.quantity.units = trim(L.data(i, 4, key));
      // Older FDS (SMOKE3D keyword) did not write Km: the FDS default for soot is 8700 m²/kg.
      if (e.mass_extinction <= 0 && (e.quantity.label.find("SOOT") != std::string::npos || e.quantity.short_label == "rho_C"))
        e.mass_extinction = 8700.0;
      e.exists = fileExists(e.file);
      c.smoke3d.push_back(std::move(e));
    }
  }

  // Version: the layouts implemented here are those of FDS 6 (checked on 6.9.1).
  if (c.fds_version.empty())
    throw InputError(file, "FDSVERSION", "missing: not an FDS 6 .smv file (FDS 6.x is supported)");
  if (c.fds_version.rfind("FDS-6.", 0) != 0 && c.fds_version.rfind("FDS6.", 0) != 0)
    throw InputError(file, "FDSVERSION", "unsupported FDS version '" + c.fds_version + "' (FDS 6.x is supported)");
  if (!have_times) throw InputError(file, "TIMES", "missing");
  if (c.meshes.empty()) throw InputError(file, "GRID", "no mesh in the file");
  if (nmeshes_declared >= 0 && nmeshes_declared != int(c.meshes.size()))
    throw InputError(file, "NMESHES", "declares " + std::to_string(nmeshes_declared) + " meshes, the file has " +
                                          std::to_string(c.meshes.size()) + " GRID entries");
  for (size_t m = 0; m < c.meshes.size(); ++m) {
    MeshInfo& mi = c.meshes[m];
    const std::string where = "mesh " + std::to_string(m + 1) + " (" + mi.id + ")";
    if (!(mi.hi.x > mi.lo.x)) throw InputError(file, where, "no PDIM entry");
    // A missing TRN* block means a uniform grid over PDIM.
    auto fill = [&](std::vector<double>& v, int n, double a, double b, const char* k) {
      if (v.empty())
        for (int i = 0; i <= n; ++i) v.push_back(a + (b - a) * i / n);
      if (int(v.size()) != n + 1)
        throw InputError(file, where, std::string(k) + " has " + std::to_string(v.size()) + " nodes, expected " +
                                          std::to_string(n + 1));
      const double tol = 1e-4 * (b - a) + 1e-5;
      if (std::abs(v.front() - a) > tol || std::abs(v.back() - b) > tol)
        throw InputError(file, where, std::string(k) + " does not span the PDIM bounds");
    };
    fill(mi.x, mi.ibar, mi.lo.x, mi.hi.x, "TRNX");
    fill(mi.y, mi.jbar, mi.lo.y, mi.hi.y, "TRNY");
    fill(mi.z, mi.kbar, mi.lo.z, mi.hi.z, "TRNZ");
  }
  for (size_t n = 0; n < xyz.size(); ++n) {
    const int m = xyz[n].first >= 0 ? xyz[n].first : int(n);
    if (m >= 0 && m < int(c.meshes.size())) c.meshes[size_t(m)].xyz_file = xyz[n].second;
  }
  for (const auto& e : c.plot3d)
    if (e.mesh < 0 || e.mesh >= int(c.meshes.size()))
      throw InputError(file, "PL3D " + e.file, "mesh number " + std::to_string(e.mesh + 1) + " out of range");
  for (const auto& e : c.smoke3d)
    if (e.mesh < 0 || e.mesh >= int(c.meshes.size()))
      throw InputError(file, "SMOKF3D " + e.file, "mesh number " + std::to_string(e.mesh + 1) + " out of range");
  return c;
}

}  // namespace smokevis::fds
