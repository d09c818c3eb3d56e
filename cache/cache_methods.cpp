#include <sstream>

#include "cache/cache_job.h"
#include "core/error.h"

namespace smokevis {

// [choice] docs/method.md "Surface records in smoke": in a scene with media a surface record traces
// this many times --record-samples hemisphere paths. Those paths cross the smoke, and their
// radiance carries its in-scattering (a heavy-tailed estimate): at 256 the surface records' noise
// was most of the smoke corridor's error away from the emitters (0.19 -> 0.12 with 1024), at about
// 1.5 s more of a ~25 s fill that the volume records dominate.
constexpr int kMediumSurfaceSampleFactor = 4;
// [choice] docs/method.md "Surface records in smoke": and their rho test checks against this fraction
// of --rho. Their irradiance is mostly the smoke's in-scattering, which falls off steeply beside a
// luminaire in the smoke layer; at the full rho the ceiling records there extrapolated it (+14 % on
// the smoke corridor's ceiling beside the near panel, mean of 6 renders), at half of it +5.5 %
// (6 renders); away from the emitters relRMSE 0.101 -> 0.083 over 6 seeds, fill +11-13 %.
constexpr float kMediumSurfaceRhoFactor = 0.5f;

AricSettings aricSettingsFor(const Scene& scene, const CacheParams& p, uint64_t seed) {
  AricSettings s;
  s.rho = float(p.rho) * (scene.media.empty() ? 1.0f : kMediumSurfaceRhoFactor);
  s.alpha_max = float(p.alpha_max_deg) * kPi / 180.0f;
  defaultRadii(scene, p.rmin, p.rmax, &s.rmin, &s.rmax);
  s.samples = std::max(12, p.record_samples) * (scene.media.empty() ? 1 : kMediumSurfaceSampleFactor);
  s.direct_samples = std::max(8, p.record_samples / 4);
  s.seed = seed;
  return s;
}

WardSettings wardSettingsFor(const Scene& scene, const CacheParams& p, uint64_t seed, WardVariant v) {
  WardSettings s;
  s.variant = v;
  s.a = float(p.a);
  defaultRadii(scene, p.rmin, p.rmax, &s.rmin, &s.rmax);
  s.samples = std::max(12, p.record_samples);
  s.seed = seed;
  return s;
}

namespace {
void validate(const CacheParams& p) {
  if (!(p.rho > 0) || !std::isfinite(p.rho)) throw InputError("", "rho", "must be a finite number > 0 (e.g. 0.1)");
  if (!(p.alpha_max_deg > 0 && p.alpha_max_deg < 90))
    throw InputError("", "alpha-max", "must be in (0, 90) degrees (e.g. 20)");
  if (!(p.a > 0) || !std::isfinite(p.a)) throw InputError("", "a", "must be a finite number > 0 (e.g. 0.2)");
  if (p.record_samples < 12) throw InputError("", "record-samples", "need at least 12 hemisphere samples per record");
  if (p.rmin > 0 && p.rmax > 0 && p.rmax < p.rmin) throw InputError("", "rmax", "must be >= rmin");
  if (!(p.chi > 0) || !std::isfinite(p.chi)) throw InputError("", "chi", "must be a finite number > 0 (e.g. 0.05)");
  if (p.volume_zone > VolumeZone::SphereHarmonic)
    throw InputError("", "volume-zone", std::string("must be one of ") + kVolumeZoneNames);
}

std::string keyOf(const std::string& m, const CacheParams& p, uint64_t seed) {
  std::ostringstream o;
  o << m << ' ' << p.rho << ' ' << p.alpha_max_deg << ' ' << p.rmin << ' ' << p.rmax << ' ' << p.record_samples << ' '
    << p.a << ' ' << seed;
  return o.str();
}

WardCache& wardOf(CacheState& st, const std::string& method, const Scene& scene, const CacheParams& p, uint64_t seed) {
  const bool h = method == "hmdic";
  auto& c = h ? st.hmdic : st.mdic;
  auto& key = h ? st.hmdic_key : st.mdic_key;
  const std::string k = keyOf(method, p, seed);
  if (!c || key != k) {
    c = std::make_unique<WardCache>(scene, wardSettingsFor(scene, p, seed, h ? WardVariant::HMDIC : WardVariant::MDIC));
    key = k;
  }
  return *c;
}
}  // namespace

void validateCacheParams(const CacheParams& p) { validate(p); }

// The key names what shapes the surface records and nothing else (not Ward's a, not chi, not the
// volume zones), so that renderCached, irradianceCached and renderAricWithMedia share one cache. In
// a scene with media the records' paths see the smoke at settings.time, and the key says which. It
// also names the rho and sample count the records are made with (in smoke: a fraction / multiple of
// the parameters), so that a snapshot of records made under other factors is not taken for these.
AricCache& aricOf(CacheState& st, const Scene& scene, const CacheParams& p, const RenderSettings& settings) {
  AricSettings as = aricSettingsFor(scene, p, settings.seed);
  std::ostringstream o;
  o << "aric " << p.rho << ' ' << p.alpha_max_deg << ' ' << p.rmin << ' ' << p.rmax << ' ' << p.record_samples << ' '
    << settings.seed << " surface " << as.rho << ' ' << as.samples << smokeStateKey(scene, settings.time);
  const std::string k = o.str();
  if (!st.aric || st.aric_key != k) {
    if (!scene.media.empty()) as.time = settings.time;
    st.aric = std::make_unique<AricCache>(scene, as);
    st.aric_key = k;
  }
  return *st.aric;
}

MethodResult renderCached(const std::string& method, const Scene& scene, const RayTracer& tracer,
                          const Camera& camera, const RenderSettings& settings, const CacheParams& params,
                          CacheState* state, const ProgressCallback& progress) {
  CacheJob job(params, state, settings);
  tbb::task_arena& arena = job.arena();
  MethodResult r;
  CacheRenderStats rst;
  uint64_t fill_rays = 0, nonfinite = 0, axes_cut = 0;
  FillStats fs;
  double fill_s = 0;
  size_t records = 0, bytes_per = 0, mem = 0, reused = 0;
  // Progress: fill 0..0.5 (pixel centres, then the render's samples), render 0.5..1.
  auto half = [&](double a) -> ProgressCallback {
    if (!progress) return {};
    return [&progress, a](double f) { return progress(a + 0.5 * f); };
  };
  auto quarter = [&](double a) -> ProgressCallback {
    if (!progress) return {};
    return [&progress, a](double f) { return progress(a + 0.25 * f); };
  };
  auto add = [](FillStats& a, const FillStats& b) {
    a.candidates += b.candidates;
    a.computed += b.computed;
    a.inserted += b.inserted;
    a.rejected += b.rejected;
  };
  if (method == "aric") {
    AricCache& c = aricOf(job.state(), scene, params, settings);
    reused = c.records().size();
    AricCreateStats cs;
    fs = c.fillFromCamera(scene, tracer, camera, arena, &cs, quarter(0.0));
    add(fs, c.fillFromRenderSamples(scene, tracer, camera, settings, arena, &cs, quarter(0.25)));
    fill_s = job.seconds();
    fill_rays = cs.rays;
    nonfinite = cs.nonfinite;
    axes_cut = cs.axes_cut;
    r.image = c.render(scene, tracer, camera, settings, arena, &rst, half(0.5));
    if (!params.records_png.empty()) c.writeRecordsPng(r.image, camera, tracer, params.records_png);
    records = c.records().size();
    bytes_per = sizeof(AricRecord);
    mem = c.memoryBytes();
  } else {
    WardCache& c = wardOf(job.state(), method, scene, params, settings.seed);
    reused = c.records().size();
    fs = c.fillFromCamera(scene, tracer, camera, arena, &fill_rays, quarter(0.0));
    add(fs, c.fillFromRenderSamples(scene, tracer, camera, settings, arena, &fill_rays, quarter(0.25)));
    fill_s = job.seconds();
    r.image = c.render(scene, tracer, camera, settings, arena, &rst, half(0.5));
    if (!params.records_png.empty()) c.writeRecordsPng(r.image, camera, tracer, params.records_png);
    records = c.records().size();
    bytes_per = sizeof(WardRecord);
    mem = c.memoryBytes();
  }
  r.stats = {{"method", method},
             {"wall_seconds", job.seconds()},
             {"fill_seconds", fill_s},
             {"render_seconds", rst.seconds},
             {"rays", fill_rays + rst.rays},
             {"fill_rays", fill_rays},
             {"render_rays", rst.rays},
             {"records", records},
             {"records_created", fs.inserted},
             {"records_reused", reused},  // held before this call (earlier frames or jobs), looked up again
             {"records_discarded", fs.computed - fs.inserted - fs.rejected},
             {"bytes_per_record", bytes_per},
             {"cache_memory_bytes", mem},
             {"render_misses", rst.misses},
             {"render_edge_pixels", rst.edge_pixels},
             {"render_edge_samples", rst.edge_samples},
             // ARIC's cs.nonfinite already counts the records its make() refused (fs.rejected) next
             // to its rejected hemisphere samples: once each. Ward's make() counts nothing itself.
             {"nonfinite_rejected", nonfinite + (method == "aric" ? 0 : fs.rejected) + rst.nonfinite}};
  if (method == "aric") r.stats["axes_cut_by_rho"] = axes_cut;
  return r;
}

std::vector<SensorResult> irradianceCached(const std::string& method, const Scene& scene, const RayTracer& tracer,
                                           const std::vector<Sensor>& sensors, int samples,
                                           const RenderSettings& settings, const CacheParams& params,
                                           CacheState* state, nlohmann::json* stats) {
  CacheJob job(params, state, settings);
  tbb::task_arena& arena = job.arena();
  std::vector<Vec3> P, N;
  for (const Sensor& s : sensors) {
    P.push_back(s.p);
    N.push_back(normalize(s.n));
  }
  std::vector<SensorResult> out(sensors.size());
  uint64_t rays = 0, nonfinite = 0;
  size_t records = 0;
  if (method == "aric") {
    AricCache& c = aricOf(job.state(), scene, params, settings);
    AricCreateStats cs;
    c.fillAtPoints(scene, tracer, P, N, arena, &cs);
    rays = cs.rays;
    nonfinite = cs.nonfinite;
    for (size_t i = 0; i < sensors.size(); ++i) {
      Spectrum e(0.0f);
      if (!c.lookup(P[i], N[i], &e)) ++nonfinite;
      out[i].irradiance = e;
      out[i].lux = photometric(e);
      // Standard error: the record created at the sensor (when there is one).
      for (const AricRecord& R : c.records())
        if (R.p == P[i] && R.n == N[i]) out[i].lux_stderr = R.E_stderr_lux;
    }
    records = c.records().size();
  } else {
    WardCache& c = wardOf(job.state(), method, scene, params, settings.seed);
    c.fillAtPoints(scene, tracer, P, N, arena, &rays);
    const PathTracer pt(scene, tracer);
    const int nd = std::max(1, samples);
    std::atomic<uint64_t> r2{0};
    arena.execute([&] {
      tbb::parallel_for(size_t(0), sensors.size(), [&](size_t i) {
        Spectrum ind(0.0f);
        c.lookup(P[i], N[i], &ind);
        Sampler sampler(settings.seed);
        uint64_t r = 0;
        std::array<double, kSpectrumBands> acc{};
        for (int s = 0; s < nd; ++s) {
          sampler.startStream(hashCombine(0xd12ec7ull, i), uint32_t(s));
          const Spectrum d = pt.directIrradiance(P[i], N[i], sampler, &r);
          if (!d.isFinite()) continue;
          for (int b = 0; b < kSpectrumBands; ++b) acc[b] += d[b];
        }
        Spectrum e = ind;
        for (int b = 0; b < kSpectrumBands; ++b) e[b] += float(acc[b] / nd);
        out[i].irradiance = e;
        out[i].lux = photometric(e);
        r2 += r;
      });
    });
    rays += r2;
    records = c.records().size();
  }
  if (stats) {
    (*stats)["method"] = method;
    (*stats)["sensors"] = sensors.size();
    (*stats)["records"] = records;
    (*stats)["rays"] = rays;
    (*stats)["nonfinite_rejected"] = nonfinite;
    (*stats)["wall_seconds"] = job.seconds();
  }
  return out;
}

}  // namespace smokevis
