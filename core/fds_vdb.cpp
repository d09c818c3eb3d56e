#include "core/fds_vdb.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include <openvdb/io/File.h>

#include "core/error.h"

namespace smokevis::fds {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Placement rotation(int axis, double deg) {
  Placement p;
  const double c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  p.r[a][a] = c;
  p.r[a][b] = -s;
  p.r[b][a] = s;
  p.r[b][b] = c;
  // Snap quarter turns to exact 0/±1 so 90° rotations keep the lattice exact.
  for (auto& row : p.r)
    for (double& v : row)
      if (std::abs(v) < 1e-15) v = 0;
  return p;
}

std::vector<double> numbers(const std::string& s, const std::string& source, const std::string& field) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      while (used < tok.size() && std::isspace(static_cast<unsigned char>(tok[used]))) ++used;
      if (used != tok.size()) throw std::invalid_argument(tok);
      if (!(std::fabs(v.back()) <= 1e7)) throw std::out_of_range(tok);  // NaN, Inf, beyond scene coordinates
    } catch (const std::exception&) {
      throw InputError(source, field, "'" + tok + "' is not a number within 1e7 (m or degrees)");
    }
  }
  return v;
}

void checkRigid(const Placement& p, const std::string& source, const std::string& field) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += p.r[k][i] * p.r[k][j];
      if (std::abs(d - (i == j ? 1.0 : 0.0)) > 1e-6)
        throw InputError(source, field,
                         "the placement must be rigid (a rotation and a translation): its 3x3 part is not orthonormal. "
                         "Extinction is in 1/m, so FDS metres must stay metres");
    }
  const double det = p.r[0][0] * (p.r[1][1] * p.r[2][2] - p.r[1][2] * p.r[2][1]) -
                     p.r[0][1] * (p.r[1][0] * p.r[2][2] - p.r[1][2] * p.r[2][0]) +
                     p.r[0][2] * (p.r[1][0] * p.r[2][1] - p.r[1][1] * p.r[2][0]);
  if (det < 0) throw InputError(source, field, "the placement is a reflection (determinant -1); use a rotation");
}

constexpr double kMaxVdbVoxels = double(1 << 27);  // 134 M voxels, ~0.5 GB of floats a keyframe

std::once_flag g_vdb_init;
void initVdb() {
  std::call_once(g_vdb_init, [] { openvdb::initialize(); });
}

}  // namespace

Vec3d Placement::apply(const Vec3d& p) const {
  Vec3d o;
  for (int i = 0; i < 3; ++i) o[i] = r[i][0] * p.x + r[i][1] * p.y + r[i][2] * p.z + t[i];
  return o;
}

bool Placement::isIdentity() const {
  for (int i = 0; i < 3; ++i) {
    if (t[i] != 0) return false;
    for (int j = 0; j < 3; ++j)
      if (r[i][j] != (i == j ? 1.0 : 0.0)) return false;
  }
  return true;
}

Placement Placement::then(const Placement& n) const {
  Placement o;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      o.r[i][j] = 0;
      for (int k = 0; k < 3; ++k) o.r[i][j] += n.r[i][k] * r[k][j];
    }
    o.t[i] = n.t[i];
    for (int k = 0; k < 3; ++k) o.t[i] += n.r[i][k] * t[k];
  }
  return o;
}

std::vector<double> Placement::matrix3x4() const {
  std::vector<double> m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.push_back(r[i][j]);
    m.push_back(t[i]);
  }
  return m;
}

Placement Placement::parse(const std::string& spec, const std::string& source, const std::string& field) {
  Placement p;
  std::stringstream ss(spec);
  for (std::string step; std::getline(ss, step, ';');) {
    step.erase(0, step.find_first_not_of(" \t"));
    step.erase(step.find_last_not_of(" \t") + 1);
    if (step.empty() || step == "identity") continue;
    const auto colon = step.find(':');
    const std::string op = step.substr(0, colon);
    const std::string args = colon == std::string::npos ? "" : step.substr(colon + 1);
    Placement s;
    if (op == "z_up_to_y_up") {
      s = rotation(0, -90);
    } else if (op == "translate") {
      const auto v = numbers(args, source, field);
      if (v.size() != 3) throw InputError(source, field, "translate:x,y,z expects 3 numbers");
      for (int i = 0; i < 3; ++i) s.t[i] = v[size_t(i)];
    } else if (op == "rotate_x" || op == "rotate_y" || op == "rotate_z") {
      const auto v = numbers(args, source, field);
      if (v.size() != 1) throw InputError(source, field, op + ":degrees expects 1 number");
      s = rotation(op[7] - 'x', v[0]);
    } else if (op == "matrix") {
      const auto v = numbers(args, source, field);
      if (v.size() != 12) throw InputError(source, field, "matrix: expects 12 numbers (row-major 3x4 [R | t])");
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) s.r[i][j] = v[size_t(4 * i + j)];
        s.t[i] = v[size_t(4 * i + 3)];
      }
    } else {
      throw InputError(source, field,
                       "unknown placement step '" + step +
                           "' (expected identity, translate:x,y,z, rotate_x|y|z:deg, z_up_to_y_up or matrix:12 numbers)");
    }
    checkRigid(s, source, field);
    p = p.then(s);
  }
  return p;
}

Placement Placement::fromJson(const nlohmann::json& j, const std::string& file, const std::string& path) {
  if (j.is_string()) return parse(j.get<std::string>(), file, path);
  if (j.is_array() && j.size() == 12) {
    for (size_t i = 0; i < 12; ++i)
      if (!j[i].is_number()) throw InputError(file, path + "/" + std::to_string(i), "expected a number");
    Placement p;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) p.r[r][c] = j[size_t(4 * r + c)].get<double>();
      p.t[r] = j[size_t(4 * r + 3)].get<double>();
    }
    checkRigid(p, file, path);
    return p;
  }
  throw InputError(file, path, "expected a placement string (e.g. \"translate:1,2,0\") or 12 numbers (row-major 3x4)");
}

openvdb::FloatGrid::Ptr extinctionToVdb(const ExtinctionField& field, const Placement& placement,
                                        const VdbOptions& options, const std::string& case_name) {
  initVdb();
  double h = options.voxel_size;
  if (!(h > 0)) {
    h = kInfinity;
    for (const MeshField& m : field.meshes) h = std::min(h, m.minSpacing());
  }
  Vec3d lo(kInfinity, kInfinity, kInfinity), hi(-kInfinity, -kInfinity, -kInfinity);
  for (const MeshField& m : field.meshes)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], m.lo()[a]);
      hi[a] = std::max(hi[a], m.hi()[a]);
    }
  if (!(h >= 1e-3 && h <= 100))
    throw InputError(case_name, "voxel size", "expected a voxel size in [0.001, 100] m, got " + std::to_string(h));
  int n[3];
  double cells = 1;
  for (int a = 0; a < 3; ++a) cells *= std::ceil((hi[a] - lo[a]) / h - 1e-6) + 1;
  if (!(cells <= double(kMaxVdbVoxels)))
    throw InputError(case_name, "voxel size",
                     "a voxel of " + std::to_string(h) + " m gives " + std::to_string(cells) +
                         " voxels over the case; at most " + std::to_string(kMaxVdbVoxels) + " (choose a larger --voxel)");
  for (int a = 0; a < 3; ++a) n[a] = int(std::ceil((hi[a] - lo[a]) / h - 1e-6)) + 1;

  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("extinction");
  grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  auto acc = grid->getAccessor();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        Vec3d p(lo.x + h * i, lo.y + h * j, lo.z + h * k);
        for (int a = 0; a < 3; ++a)
          if (p[a] > hi[a] && p[a] < hi[a] + 1e-6 * h) p[a] = hi[a];  // rounding at the far face
        const float v = field.extinctionAt(p);
        if (v > 0 && std::isfinite(v)) acc.setValue(openvdb::Coord(i, j, k), v);
      }
  // index -> world: world = R (lo + h ijk) + t. OpenVDB matrices act on row vectors (p' = p M).
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  const Vec3d origin = placement.apply(lo);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = h * placement.r[c][r];
  for (int c = 0; c < 3; ++c) m(3, c) = origin[c];
  grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
  grid->insertMeta("time", openvdb::DoubleMetadata(field.time));
  grid->insertMeta("source", openvdb::StringMetadata(sourceName(field.source)));
  grid->insertMeta("units", openvdb::StringMetadata("1/m"));
  grid->insertMeta("quantity", openvdb::StringMetadata("extinction"));
  if (!case_name.empty()) grid->insertMeta("fds_case", openvdb::StringMetadata(case_name));
  return grid;
}

std::vector<MediumKeyframe> fdsKeyframes(const FdsCase& fds, Source source, const Placement& placement,
                                         const VdbOptions& options) {
  std::vector<MediumKeyframe> out;
  for (size_t d = 0; d < fds.times(source).size(); ++d) {
    const ExtinctionField f = fds.extinction(source, d);
    MediumKeyframe kf;
    kf.time = float(f.time);
    kf.grid = extinctionToVdb(f, placement, options, fds.smv().file);
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%s dump at t = %.2f s)", sourceName(source), f.time);
    kf.source = fds.smv().file + buf;
    out.push_back(std::move(kf));
  }
  return out;
}

std::string caseRelativeTo(const std::string& smv, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(smv), ec);
  const fs::path d = ec ? fs::path() : fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec || a.empty() || d.empty()) return fs::absolute(smv).lexically_normal().generic_string();
  const fs::path rel = a.lexically_relative(d);
  return rel.empty() ? a.generic_string() : rel.generic_string();
}

std::vector<WrittenKeyframe> writeVdbKeyframes(const FdsCase& fds, Source source, const Placement& placement,
                                               const std::string& out_dir, const VdbOptions& options,
                                               const std::vector<size_t>& dumps_in) {
  namespace fs = std::filesystem;
  initVdb();
  fs::create_directories(out_dir);
  std::vector<size_t> dumps = dumps_in;
  if (dumps.empty())
    for (size_t d = 0; d < fds.times(source).size(); ++d) dumps.push_back(d);
  // Provenance: the case relative to out_dir, so the files name no machine-specific path and stay
  // valid when the folder moves together with the case (e.g. a repository checkout).
  const std::string case_rel = caseRelativeTo(fds.smv().file, out_dir);
  const std::string chid = fds.smv().chid.empty() ? "fds" : fds.smv().chid;
  std::vector<WrittenKeyframe> out;
  nlohmann::json kfs = nlohmann::json::array();
  for (size_t d : dumps) {
    const ExtinctionField f = fds.extinction(source, d);
    auto grid = extinctionToVdb(f, placement, options, case_rel);
    char name[160];
    std::snprintf(name, sizeof name, "%s_%s_%04zu_t%.2f.vdb", chid.c_str(), sourceName(source), d, f.time);
    const std::string path = (fs::path(out_dir) / name).string();
    openvdb::io::File file(path);
    openvdb::GridPtrVec grids{grid};
    file.write(grids);
    file.close();
    WrittenKeyframe w;
    w.time = f.time;
    w.file = name;
    w.active_voxels = size_t(grid->activeVoxelCount());
    w.max_extinction = f.maxValue();
    out.push_back(w);
    kfs.push_back({{"time", f.time}, {"vdb", name}, {"grid", "extinction"}});
  }
  nlohmann::json j = {{"format", "smokevis-keyframes/1"},
                      {"grid", "extinction"},
                      {"quantity", "extinction"},
                      {"units", "1/m"},
                      {"source", sourceName(source)},
                      {"fds_case", case_rel},
                      {"transform", placement.matrix3x4()},
                      {"keyframes", kfs}};
  const std::string jpath = (fs::path(out_dir) / "keyframes.json").string();
  std::ofstream o(jpath);
  if (!o) throw std::runtime_error("cannot write " + jpath);
  o << j.dump(2) << "\n";
  return out;
}

}  // namespace smokevis::fds
