#include "core/fds.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/fds_plot3d.h"
#include "core/fds_smoke3d.h"

namespace smokevis::fds {

const char* sourceName(Source s) { return s == Source::Plot3d ? "plot3d" : "smoke3d"; }

Source parseSource(const std::string& s) {
  if (s == "plot3d" || s == "PLOT3D") return Source::Plot3d;
  if (s == "smoke3d" || s == "SMOKE3D") return Source::Smoke3d;
  throw InputError("", "source", "'" + s + "': expected plot3d or smoke3d");
}

// ---------------------------------------------------------------------------------- MeshField

MeshField::Axis MeshField::makeAxis(const std::vector<double>& c) {
  Axis a;
  a.origin = c.front();
  const double step = (c.back() - c.front()) / double(c.size() - 1);
  bool uniform = true;
  for (size_t i = 0; i < c.size(); ++i)
    if (std::abs(c[i] - (a.origin + step * double(i))) > 1e-6 * step) uniform = false;
  a.inv_step = uniform ? 1.0 / step : 0.0;
  return a;
}

MeshField::MeshField(const MeshInfo& m, std::vector<float> values)
    : x_(m.x), y_(m.y), z_(m.z), lo_(m.x.front(), m.y.front(), m.z.front()),
      hi_(m.x.back(), m.y.back(), m.z.back()), v_(std::move(values)) {
  ax_ = makeAxis(x_);
  ay_ = makeAxis(y_);
  az_ = makeAxis(z_);
}

int MeshField::cell(const std::vector<double>& c, const Axis& a, double p, double* t) {
  const int n = int(c.size());
  int i;
  if (a.inv_step > 0) {
    i = int(std::floor((p - a.origin) * a.inv_step));
  } else {
    i = int(std::upper_bound(c.begin(), c.end(), p) - c.begin()) - 1;
  }
  i = std::clamp(i, 0, n - 2);
  *t = std::clamp((p - c[size_t(i)]) / (c[size_t(i) + 1] - c[size_t(i)]), 0.0, 1.0);
  return i;
}

float MeshField::sample(const Vec3d& p) const {
  double tx, ty, tz;
  const int i = cell(x_, ax_, p.x, &tx), j = cell(y_, ay_, p.y, &ty), k = cell(z_, az_, p.z, &tz);
  const size_t sx = 1, sy = size_t(nx()), sz = size_t(nx()) * size_t(ny());
  const float* v = v_.data() + index(i, j, k);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double c00 = lerp(v[0], v[sx], tx), c10 = lerp(v[sy], v[sy + sx], tx);
  const double c01 = lerp(v[sz], v[sz + sx], tx), c11 = lerp(v[sz + sy], v[sz + sy + sx], tx);
  return float(lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz));
}

double MeshField::minSpacing() const {
  double h = kInfinity;
  for (const auto* c : {&x_, &y_, &z_})
    for (size_t i = 1; i < c->size(); ++i) h = std::min(h, (*c)[i] - (*c)[i - 1]);
  return h;
}

// ---------------------------------------------------------------------------- ExtinctionField

float ExtinctionField::extinctionAt(const Vec3d& p) const {
  for (const MeshField& m : meshes)
    if (m.contains(p)) return m.sample(p);
  return 0.0f;
}

Bounds3 ExtinctionField::bounds() const {
  Bounds3 b;
  for (const MeshField& m : meshes) {
    b.expand(Vec3(m.lo()));
    b.expand(Vec3(m.hi()));
  }
  return b;
}

float ExtinctionField::maxValue() const {
  float v = 0;
  for (const MeshField& m : meshes)
    for (float k : m.values()) v = std::max(v, k);
  return v;
}

// ------------------------------------------------------------------------------------ FdsCase

FdsCase::FdsCase(const std::string& smv_file, Smoke3dOptions opts) : smv_(readSmv(smv_file)), s3d_opts_(opts) {
  const size_t nm = smv_.meshes.size();
  // Grid files must agree with the .smv.
  for (size_t m = 0; m < nm; ++m) {
    const MeshInfo& mi = smv_.meshes[m];
    if (mi.xyz_file.empty() || !std::filesystem::exists(mi.xyz_file)) continue;
    const XyzGrid g = readXyz(mi.xyz_file);
    if (g.nx != mi.ibar + 1 || g.ny != mi.jbar + 1 || g.nz != mi.kbar + 1)
      throw InputError(mi.xyz_file, "record 1 (PLOT3D grid header NX NY NZ)",
                       "node counts do not match mesh " + std::to_string(m + 1) + " (" + mi.id + ") in " + smv_.file);
    auto check = [&](const std::vector<float>& c, const std::vector<double>& trn, size_t stride, size_t n, const char* ax) {
      for (size_t i = 0; i < n; ++i) {
        const double tol = 1e-5 * std::max(1.0, std::abs(trn[i]));
        if (std::abs(double(c[i * stride]) - trn[i]) > tol)
          throw InputError(mi.xyz_file, std::string("record 2 (") + ax + ")",
                           std::string(ax) + " of node " + std::to_string(i) + " is " + std::to_string(c[i * stride]) +
                               ", the .smv TRN" + ax + " says " + std::to_string(trn[i]) + " (files from different runs?)");
      }
    };
    check(g.x, mi.x, 1, size_t(g.nx), "X");
    check(g.y, mi.y, size_t(g.nx), size_t(g.ny), "Y");
    check(g.z, mi.z, size_t(g.nx) * size_t(g.ny), size_t(g.nz), "Z");
  }

  // PLOT3D: group by time (hundredths, as in the file names); keep times present for every mesh.
  std::map<long, std::vector<long>> by_time;
  for (size_t e = 0; e < smv_.plot3d.size(); ++e) {
    const Plot3dEntry& p = smv_.plot3d[e];
    if (!p.exists) continue;
    auto& v = by_time[std::lround(p.time * 100.0)];
    if (v.empty()) v.assign(nm, -1);
    v[size_t(p.mesh)] = long(e);
  }
  for (const auto& [key, idx] : by_time) {
    if (std::find(idx.begin(), idx.end(), -1) != idx.end()) {
      spdlog::warn("{}: PLOT3D dump at t = {:.2f} s is missing for some meshes; skipped", smv_.file, key / 100.0);
      continue;
    }
    plot3d_times_.push_back(smv_.plot3d[size_t(idx[0])].time);
    plot3d_index_.emplace_back(idx.begin(), idx.end());
  }

  // SMOKE3D: the soot file of every mesh; frames matched by time across meshes.
  s3d_entry_.assign(nm, -1);
  for (size_t e = 0; e < smv_.smoke3d.size(); ++e) {
    const Smoke3dEntry& s = smv_.smoke3d[e];
    if (s.exists && s.isSoot() && s.mass_extinction > 0 && s3d_entry_[size_t(s.mesh)] < 0)
      s3d_entry_[size_t(s.mesh)] = int(e);
  }
  if (std::find(s3d_entry_.begin(), s3d_entry_.end(), -1) == s3d_entry_.end()) {
    std::vector<std::vector<Smoke3dFrameInfo>> frames(nm);
    for (size_t m = 0; m < nm; ++m) {
      const MeshInfo& mi = smv_.meshes[m];
      frames[m] = Smoke3dFile(smv_.smoke3d[size_t(s3d_entry_[m])].file, mi.ibar, mi.jbar, mi.kbar).frames();
    }
    for (size_t f = 0; f < frames[0].size(); ++f) {
      const double t = frames[0][f].time;
      std::vector<size_t> idx(nm, 0);
      bool all = true;
      for (size_t m = 1; m < nm && all; ++m) {
        auto it = std::lower_bound(frames[m].begin(), frames[m].end(), t - 0.005,
                                   [](const Smoke3dFrameInfo& a, double v) { return a.time < v; });
        if (it == frames[m].end() || std::abs(it->time - t) > 0.005)
          all = false;
        else
          idx[m] = size_t(it - frames[m].begin());
      }
      if (!all) {
        spdlog::warn("{}: SMOKE3D frame at t = {:.2f} s is missing for some meshes; skipped", smv_.file, t);
        continue;
      }
      idx[0] = f;
      smoke3d_times_.push_back(t);
      s3d_frame_.push_back(idx);
    }
  }
}

double FdsCase::massExtinction(int mesh) const {
  const int e = s3d_entry_[size_t(mesh)];
  if (e >= 0) return smv_.smoke3d[size_t(e)].mass_extinction;
  for (const Smoke3dEntry& s : smv_.smoke3d)
    if (s.mesh == mesh && s.isSoot() && s.mass_extinction > 0) return s.mass_extinction;
  return 8700.0;  // FDS default for SOOT (read.f90)
}

namespace {

// SMOKE3D counts ghost cells (0 at a solid wall) in its 8-cell node mean; replace nodes on a mesh
// face whose outside is not another mesh by their inward neighbour (gas-only mean, as PLOT3D).
void wallFill(const SmvCase& smv, int mesh, MeshField& f) {
  const MeshInfo& mi = smv.meshes[size_t(mesh)];
  auto outsideIsMesh = [&](const Vec3d& p) {
    for (size_t m = 0; m < smv.meshes.size(); ++m) {
      if (int(m) == mesh) continue;
      const MeshInfo& o = smv.meshes[m];
      if (p.x >= o.lo.x && p.x <= o.hi.x && p.y >= o.lo.y && p.y <= o.hi.y && p.z >= o.lo.z && p.z <= o.hi.z)
        return true;
    }
    return false;
  };
  const int n[3] = {f.nx(), f.ny(), f.nz()};
  const std::vector<double>* c[3] = {&mi.x, &mi.y, &mi.z};
  const std::vector<float> src = f.values();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        int ijk[3] = {i, j, k}, from[3] = {i, j, k};
        bool moved = false;
        for (int a = 0; a < 3; ++a) {
          if (ijk[a] != 0 && ijk[a] != n[a] - 1) continue;
          const bool low = ijk[a] == 0;
          Vec3d p((*c[0])[size_t(i)], (*c[1])[size_t(j)], (*c[2])[size_t(k)]);
          const double h = low ? (*c[a])[1] - (*c[a])[0] : (*c[a])[size_t(n[a] - 1)] - (*c[a])[size_t(n[a] - 2)];
          p[a] += (low ? -0.5 : 0.5) * h;
          if (!outsideIsMesh(p)) {
            from[a] = low ? 1 : n[a] - 2;
            moved = true;
          }
        }
        if (moved) f.values()[f.index(i, j, k)] = src[f.index(from[0], from[1], from[2])];
      }
}

}  // namespace

ExtinctionField FdsCase::extinction(Source s, size_t dump) const {
  const auto& ts = times(s);
  if (dump >= ts.size())
    throw InputError(smv_.file, std::string(sourceName(s)) + " dump " + std::to_string(dump),
                     "out of range: the case has " + std::to_string(ts.size()) + " " + sourceName(s) + " dumps");
  ExtinctionField field;
  field.time = ts[dump];
  field.source = s;
  for (size_t m = 0; m < smv_.meshes.size(); ++m) {
    const MeshInfo& mi = smv_.meshes[m];
    std::vector<float> k;
    if (s == Source::Plot3d) {
      const Plot3dEntry& e = smv_.plot3d[plot3d_index_[dump][m]];
      const Plot3dData q = readPlot3d(e.file, mi.ibar + 1, mi.jbar + 1, mi.kbar + 1);
      int n = SmvCase::findQuantity(e.quantities, "EXTINCTION COEFFICIENT");
      double scale = 1.0;
      if (n < 0) {
        n = SmvCase::findQuantity(e.quantities, "SOOT DENSITY");
        if (n < 0) n = SmvCase::findQuantity(e.quantities, "rho_C");
        scale = massExtinction(int(m));
      }
      if (n < 0)
        throw InputError(e.file, "PLOT3D quantities",
                         "neither EXTINCTION COEFFICIENT nor SOOT DENSITY among the 5 quantities; add "
                         "PLOT3D_QUANTITY='EXTINCTION COEFFICIENT' to &DUMP in the FDS input");
      const float* src = q.quantity(n);
      k.resize(q.nodes());
      for (size_t i = 0; i < k.size(); ++i) k[i] = std::max(0.0f, float(scale * src[i]));
    } else {
      const Smoke3dEntry& e = smv_.smoke3d[size_t(s3d_entry_[m])];
      const Smoke3dFile file(e.file, mi.ibar, mi.jbar, mi.kbar);
      const std::vector<uint8_t> b = file.decode(s3d_frame_[dump][m]);
      const double dx = mi.x[1] - mi.x[0];  // FDS uses DX(1), the first x-cell
      float lut[256];
      for (int v = 0; v < 256; ++v) lut[v] = smoke3dByteToExtinction(uint8_t(v), dx);
      k.resize(b.size());
      for (size_t i = 0; i < b.size(); ++i) k[i] = lut[b[i]];
    }
    field.meshes.emplace_back(mi, std::move(k));
    if (s == Source::Smoke3d && s3d_opts_.wall_fill) wallFill(smv_, int(m), field.meshes.back());
  }
  return field;
}

// ---------------------------------------------------------------------------- ExtinctionSeries

ExtinctionSeries::ExtinctionSeries(const FdsCase& c, Source s) {
  for (size_t d = 0; d < c.times(s).size(); ++d) frames_.push_back(c.extinction(s, d));
}

ExtinctionSeries::ExtinctionSeries(std::vector<ExtinctionField> frames) : frames_(std::move(frames)) {}

std::vector<double> ExtinctionSeries::times() const {
  std::vector<double> t;
  for (const auto& f : frames_) t.push_back(f.time);
  return t;
}

float ExtinctionSeries::extinctionAt(const Vec3d& p, double t) const {
  if (frames_.empty()) return 0.0f;
  if (t <= frames_.front().time) return frames_.front().extinctionAt(p);
  if (t >= frames_.back().time) return frames_.back().extinctionAt(p);
  const auto it = std::upper_bound(frames_.begin(), frames_.end(), t,
                                   [](double v, const ExtinctionField& f) { return v < f.time; });
  const ExtinctionField& b = *it;
  const ExtinctionField& a = *(it - 1);
  const double w = (t - a.time) / (b.time - a.time);
  return float((1.0 - w) * a.extinctionAt(p) + w * b.extinctionAt(p));
}

}  // namespace smokevis::fds
