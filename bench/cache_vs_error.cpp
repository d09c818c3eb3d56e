// Run time against error for pt, ARIC, MDIC, HMDIC (issue 4): on the Cornell box and on a room
// where a spot lights a wall behind a box (hard shadows + a strong secondary source), each method at
// 4 quality settings against a converged pt reference. Writes a CSV and a time-vs-error PNG plot.
// Also reported: the error away from emitters (pixels > 2 px from any pixel centre that sees one),
// since a visible light panel dominates the whole-image luminance relRMSE with its edge pixels'
// camera-sample noise (docs/method.md). Caches render at --cache-spp camera samples per pixel.
//   cache_vs_error [--size N] [--ref-spp N] [--cache-spp N] [--threads T] [--out DIR] [--scenes cornell,spot]
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cache/render_methods.h"
#include "core/image_compare.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/scene_loader.h"

using namespace smokevis;

namespace {
Scene spotScene(int size) {
  Scene s;
  s.materials.push_back(Material{"white", Spectrum(0.8f)});
  s.materials.push_back(Material{"grey", Spectrum(0.5f)});
  // Room 6 x 3 x 4 m (x, y up, z), inward faces.
  const float X = 6, Y = 3, Z = 4;
  s.addQuad({0, 0, 0}, {0, 0, Z}, {X, 0, Z}, {X, 0, 0}, 1);  // floor +y
  s.addQuad({0, Y, 0}, {X, Y, 0}, {X, Y, Z}, {0, Y, Z}, 0);  // ceiling -y
  s.addQuad({0, 0, 0}, {X, 0, 0}, {X, Y, 0}, {0, Y, 0}, 0);  // back wall z=0 (+z): the lit wall
  s.addQuad({0, 0, Z}, {0, Y, Z}, {X, Y, Z}, {X, 0, Z}, 0);  // front z=Z (-z)
  s.addQuad({0, 0, 0}, {0, Y, 0}, {0, Y, Z}, {0, 0, Z}, 0);  // left x=0 (+x)
  s.addQuad({X, 0, 0}, {X, 0, Z}, {X, Y, Z}, {X, Y, 0}, 0);  // right x=X (-x)
  // A box in front of the wall: casts a hard shadow on it and on the floor.
  const float bx0 = 2.4f, bx1 = 3.4f, bz0 = 0.8f, bz1 = 1.4f, bh = 1.2f;
  s.addQuad({bx0, bh, bz0}, {bx0, bh, bz1}, {bx1, bh, bz1}, {bx1, bh, bz0}, 1);  // top
  s.addQuad({bx0, 0, bz1}, {bx1, 0, bz1}, {bx1, bh, bz1}, {bx0, bh, bz1}, 1);   // front (+z)
  s.addQuad({bx0, 0, bz0}, {bx0, bh, bz0}, {bx1, bh, bz0}, {bx1, 0, bz0}, 1);   // back (-z)
  s.addQuad({bx0, 0, bz0}, {bx0, 0, bz1}, {bx0, bh, bz1}, {bx0, bh, bz0}, 1);   // left (-x)
  s.addQuad({bx1, 0, bz0}, {bx1, bh, bz0}, {bx1, bh, bz1}, {bx1, 0, bz1}, 1);   // right (+x)
  Light l;
  l.kind = LightKind::Spot;
  l.name = "spot";
  Spectrum a = illuminantA();
  l.spectrum = a * float(1.0 / photometric(a));
  l.position = {3.0f, 2.2f, 3.6f};
  // Photometric axis -frame.z points at the wall behind the box.
  const Vec3 target{2.9f, 0.9f, 0.0f};
  l.frame = Frame::fromZ(normalize(l.position - target));
  l.intensity_cd = 3000.0;
  l.cos_inner = std::cos(18.0f * kPi / 180.0f);
  l.cos_outer = std::cos(24.0f * kPi / 180.0f);
  s.lights.push_back(l);
  s.camera.position = {3.0f, 1.6f, 3.9f};
  s.camera.look_at = {2.9f, 1.0f, 0.0f};
  s.camera.up = {0, 1, 0};
  s.camera.vfov_degrees = 70;
  s.camera.width = s.camera.height = size;
  s.name = "spot-wall";
  return s;
}

// Luminance relRMSE, sqrt(sum (a - r)^2 / sum r^2) (core/image_compare.h).
double relRmse(const Image& a, const Image& ref) { return luminanceRelRMSE(a, ref); }

// The same over the pixels not in `skip`.
double relRmseMasked(const Image& a, const Image& ref, const std::vector<uint8_t>& skip) {
  double num = 0, den = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    if (skip[i]) continue;
    const double y = photometric(a.pixels[i]), r = photometric(ref.pixels[i]);
    num += (y - r) * (y - r);
    den += r * r;
  }
  return std::sqrt(num / std::max(den, 1e-30));
}

// Pixels within 2 px of a pixel whose centre ray hits an emitter.
std::vector<uint8_t> nearEmitters(const Scene& scene, const RayTracer& tracer) {
  const int W = scene.camera.width, H = scene.camera.height;
  std::vector<uint8_t> near(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      SurfaceHit h;
      if (!tracer.intersect(scene.camera.generateRay(x + 0.5f, y + 0.5f), &h) || h.light < 0) continue;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < W && y + dy < H) near[size_t(y + dy) * W + x + dx] = 1;
    }
  return near;
}

struct Row {
  std::string scene, method, setting;
  double records = 0, fill = 0, render = 0, total = 0, err = 0, err_ne = 0;
};

// Log-log scatter plot: x = total seconds, y = relRMSE; one colour per method, points joined.
void plot(const std::vector<Row>& rows_in, const std::string& scene, const std::string& path, bool away) {
  std::vector<Row> rows = rows_in;
  if (away)
    for (Row& r : rows) r.err = r.err_ne;
  const int W = 640, H = 480, m = 50;
  std::vector<unsigned char> rgb(size_t(W) * H * 3, 255);
  double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
  for (const Row& r : rows)
    if (r.scene == scene && r.total > 0 && r.err > 0) {
      xmin = std::min(xmin, r.total), xmax = std::max(xmax, r.total);
      ymin = std::min(ymin, r.err), ymax = std::max(ymax, r.err);
    }
  if (!(xmax > 0)) return;
  xmin = std::pow(10, std::floor(std::log10(xmin))), xmax = std::pow(10, std::ceil(std::log10(xmax)));
  ymin = std::pow(10, std::floor(std::log10(ymin))), ymax = std::pow(10, std::ceil(std::log10(ymax)));
  auto X = [&](double v) { return m + (W - 2 * m) * (std::log10(v) - std::log10(xmin)) / (std::log10(xmax) - std::log10(xmin)); };
  auto Y = [&](double v) { return H - m - (H - 2 * m) * (std::log10(v) - std::log10(ymin)) / (std::log10(ymax) - std::log10(ymin)); };
  auto put = [&](int x, int y, const unsigned char* c) {
    if (x < 0 || y < 0 || x >= W || y >= H) return;
    for (int i = 0; i < 3; ++i) rgb[3 * (size_t(y) * W + x) + i] = c[i];
  };
  auto line = [&](double x0, double y0, double x1, double y1, const unsigned char* c) {
    const int n = int(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
    for (int i = 0; i <= n; ++i) put(int(x0 + (x1 - x0) * i / n), int(y0 + (y1 - y0) * i / n), c);
  };
  const unsigned char black[3] = {0, 0, 0}, grey[3] = {210, 210, 210};
  for (double d = xmin; d <= xmax * 1.001; d *= 10) line(X(d), m, X(d), H - m, grey);
  for (double d = ymin; d <= ymax * 1.001; d *= 10) line(m, Y(d), W - m, Y(d), grey);
  line(m, H - m, W - m, H - m, black);
  line(m, m, m, H - m, black);
  const std::map<std::string, std::array<unsigned char, 3>> col = {
      {"pt", {0, 0, 0}}, {"aric", {220, 30, 30}}, {"mdic", {30, 90, 220}}, {"hmdic", {30, 170, 60}}};
  for (const auto& [meth, c] : col) {
    double px = -1, py = -1;
    for (const Row& r : rows) {
      if (r.scene != scene || r.method != meth || !(r.err > 0)) continue;
      const double x = X(r.total), y = Y(r.err);
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) put(int(x) + dx, int(y) + dy, c.data());
      if (px >= 0) line(px, py, x, y, c.data());
      px = x, py = y;
    }
  }
  writePngRgb8(rgb, W, H, path);
}
}  // namespace

int main(int argc, char** argv) {
  int size = 96, ref_spp = 1024, threads = 0, cache_spp = 16;
  std::string out = ".", scenes = "cornell,spot";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--ref-spp")) ref_spp = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--cache-spp")) cache_spp = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    if (!std::strcmp(argv[i], "--scenes")) scenes = argv[i + 1];
  }
  std::vector<Row> rows;
  std::ofstream csv(out + "/cache_vs_error.csv");
  csv << "scene,method,setting,records,fill_s,render_s,total_s,lum_relrmse,lum_relrmse_away_from_emitters\n";
  for (const std::string name : {"cornell", "spot"}) {
    if (scenes.find(name) == std::string::npos) continue;
    Scene scene = name == "cornell" ? loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json")
                                    : spotScene(size);
    if (name == "cornell") scene.camera.width = scene.camera.height = size;
    RayTracer tracer(scene);
    const std::vector<uint8_t> near = nearEmitters(scene, tracer);
    RenderSettings rs;
    rs.threads = threads;
    rs.seed = 11;
    rs.spp = ref_spp;
    const std::string ref_path = out + "/ref_" + name + "_" + std::to_string(size) + "_" + std::to_string(ref_spp) + ".exr";
    Image ref;
    {
      std::ifstream f(ref_path);
      if (f.good()) ref = readSpectralExr(ref_path);
    }
    if (ref.pixels.empty()) {
      RenderSettings r2 = rs;
      r2.seed = 99;
      ref = renderWithMethod("pt", scene, tracer, scene.camera, r2, CacheParams{}).image;
      writeSpectralExr(ref, ref_path);
    }
    auto run = [&](const std::string& m, const std::string& setting, int spp, CacheParams p) {
      RenderSettings r = rs;
      r.spp = spp;
      const MethodResult res = renderWithMethod(m, scene, tracer, scene.camera, r, p);
      Row row;
      row.scene = name;
      row.method = m;
      row.setting = setting;
      row.records = res.stats.value("records", 0.0);
      row.fill = res.stats.value("fill_seconds", 0.0);
      row.render = res.stats.value("render_seconds", res.stats.value("wall_seconds", 0.0));
      row.total = res.stats.value("wall_seconds", 0.0);
      row.err = relRmse(res.image, ref);
      row.err_ne = relRmseMasked(res.image, ref, near);
      rows.push_back(row);
      csv << name << ',' << m << ',' << setting << ',' << row.records << ',' << row.fill << ',' << row.render << ','
          << row.total << ',' << row.err << ',' << row.err_ne << std::endl;
      std::printf(
          "%-8s %-6s %-16s records %6.0f fill %7.2f s render %7.2f s total %7.2f s relRMSE %.4f (away from emitters "
          "%.4f)\n",
          name.c_str(), m.c_str(), setting.c_str(), row.records, row.fill, row.render, row.total, row.err, row.err_ne);
      std::fflush(stdout);
    };
    for (int spp : {4, 16, 64, 256, 1024}) run("pt", "spp=" + std::to_string(spp), spp, CacheParams{});
    for (double rho : {0.4, 0.2, 0.1, 0.05, 0.02}) {
      CacheParams p;
      p.rho = rho;
      run("aric", "rho=" + std::to_string(rho).substr(0, 4), cache_spp, p);
    }
    for (const std::string m : {"mdic", "hmdic"})
      for (double a : {0.6, 0.4, 0.25, 0.15, 0.1}) {
        CacheParams p;
        p.a = a;
        run(m, "a=" + std::to_string(a).substr(0, 4), cache_spp, p);
      }
    plot(rows, name, out + "/cache_vs_error_" + name + ".png", false);
    plot(rows, name, out + "/cache_vs_error_" + name + "_away_from_emitters.png", true);
  }
  return 0;
}
