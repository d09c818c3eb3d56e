#include "core/media.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <new>
#include <stdexcept>
#include <vector>

#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>

#include "core/error.h"
#include "core/input_check.h"
#include "core/majorant_grid.h"

namespace smokevis {

// ---------------------------------------------------------------------------------------------
// Phase function
float henyeyGreenstein(float cos_theta, float g) {
  const float denom = 1.0f + g * g - 2.0f * g * cos_theta;
  return kInv4Pi * (1.0f - g * g) / (denom * std::sqrt(std::max(denom, 1e-12f)));
}

Vec3 sampleHenyeyGreenstein(const Vec3& d, float g, float u1, float u2, float* pdf) {
  float cos_theta;
  if (std::abs(g) < 1e-3f) {
    cos_theta = 1.0f - 2.0f * u1;
  } else {
    const float sq = (1.0f - g * g) / (1.0f + g - 2.0f * g * u1);
    cos_theta = (1.0f + g * g - sq * sq) / (2.0f * g);
  }
  cos_theta = std::clamp(cos_theta, -1.0f, 1.0f);
  const float sin_theta = std::sqrt(std::max(0.0f, 1.0f - cos_theta * cos_theta));
  const float phi = 2.0f * kPi * u2;
  const Frame f = Frame::fromZ(d);
  *pdf = henyeyGreenstein(cos_theta, g);
  return normalize(f.fromLocal(Vec3(sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta)));
}

namespace {

// Blackbody radiance table, 0..kTableMaxK in 10 K steps, band-averaged like blackbody().
constexpr int kBlackbodySteps = 800;
constexpr float kBlackbodyStepK = 10.0f;
const std::vector<Spectrum>& blackbodyTable() {
  static const std::vector<Spectrum> table = [] {
    std::vector<Spectrum> t(kBlackbodySteps + 1);
    for (int i = 1; i <= kBlackbodySteps; ++i) t[i] = blackbody(double(i) * kBlackbodyStepK);
    return t;
  }();
  return table;
}
Spectrum blackbodyLookup(float T) {
  if (!(T > 0)) return Spectrum(0.0f);
  const std::vector<Spectrum>& tab = blackbodyTable();
  const float f = T / kBlackbodyStepK;
  if (f >= float(kBlackbodySteps)) return tab[kBlackbodySteps] * 0.0f + blackbody(T);  // rare: very hot
  const int i = int(f);
  const float w = f - float(i);
  return tab[i] * (1.0f - w) + tab[i + 1] * w;
}

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

Vec3 toVec3(const openvdb::Vec3d& v) { return Vec3(float(v.x()), float(v.y()), float(v.z())); }

// World box of the active voxels of a grid, grown by one voxel (trilinear support).
Bounds3 activeWorldBounds(const openvdb::FloatGrid& grid) {
  const openvdb::CoordBBox ib = grid.evalActiveVoxelBoundingBox();
  Bounds3 w;
  const openvdb::Vec3d a = ib.min().asVec3d() - openvdb::Vec3d(1.0), b = ib.max().asVec3d() + openvdb::Vec3d(1.0);
  for (int i = 0; i < 8; ++i) {
    const openvdb::Vec3d c((i & 1) ? b.x() : a.x(), (i & 2) ? b.y() : a.y(), (i & 4) ? b.z() : a.z());
    w.expand(toVec3(grid.transform().indexToWorld(c)));
  }
  return w;
}

Bounds3 intersectBounds(const Bounds3& a, const Bounds3& b) {
  Bounds3 r;
  r.lo = vmax(a.lo, b.lo);
  r.hi = vmin(a.hi, b.hi);
  return r;
}

// Moller-Trumbore; returns t (any sign) or NaN when the line misses the triangle.
float rayTriangle(const Vec3& o, const Vec3& d, const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  const Vec3 e1 = p1 - p0, e2 = p2 - p0;
  const Vec3 pv = cross(d, e2);
  const float det = dot(e1, pv);
  if (std::abs(det) < 1e-20f) return std::numeric_limits<float>::quiet_NaN();
  const float inv = 1.0f / det;
  const Vec3 tv = o - p0;
  const float u = dot(tv, pv) * inv;
  if (u < 0.0f || u > 1.0f) return std::numeric_limits<float>::quiet_NaN();
  const Vec3 qv = cross(tv, e1);
  const float v = dot(d, qv) * inv;
  if (v < 0.0f || u + v > 1.0f) return std::numeric_limits<float>::quiet_NaN();
  return dot(e2, qv) * inv;
}

constexpr int kMaxMeshHits = 2 * Medium::kMaxIntervals + 2;

// Sorted positive crossings of the ray (to infinity) with the mesh; returns the count (truncated).
int meshCrossings(const std::vector<Vec3>& tris, const Vec3& o, const Vec3& d, float* hits, bool* odd) {
  int n = 0, total = 0;
  for (size_t i = 0; i + 2 < tris.size(); i += 3) {
    const float t = rayTriangle(o, d, tris[i], tris[i + 1], tris[i + 2]);
    if (!(t > 0.0f)) continue;
    ++total;
    if (n < kMaxMeshHits) {
      int j = n++;
      while (j > 0 && hits[j - 1] > t) { hits[j] = hits[j - 1]; --j; }
      hits[j] = t;
    } else if (t < hits[n - 1]) {  // keep the nearest ones
      int j = n - 1;
      while (j > 0 && hits[j - 1] > t) { hits[j] = hits[j - 1]; --j; }
      hits[j] = t;
    }
  }
  *odd = (total & 1) != 0;
  return n;
}

float average(const Spectrum& s) { return s.average(); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Construction
Medium::~Medium() = default;

std::shared_ptr<Medium> Medium::homogeneousBox(const std::string& name, const Bounds3& box, float extinction) {
  std::shared_ptr<Medium> m(new Medium());
  m->name_ = name;
  m->region_ = Region::Box;
  m->box_ = box;
  m->bounds_ = box;
  m->sigma_ref_const_ = extinction;
  return m;
}

std::shared_ptr<Medium> Medium::homogeneousMesh(const std::string& name, const std::vector<Vec3>& corners,
                                                float extinction) {
  std::shared_ptr<Medium> m(new Medium());
  m->name_ = name;
  m->region_ = Region::Mesh;
  m->mesh_ = corners;
  for (const Vec3& p : corners) m->bounds_.expand(p);
  m->box_ = m->bounds_;
  m->sigma_ref_const_ = extinction;
  return m;
}

std::shared_ptr<Medium> Medium::heterogeneous(const std::string& name, DensityQuantity quantity,
                                              const Bounds3& bounds) {
  std::shared_ptr<Medium> m(new Medium());
  m->name_ = name;
  m->region_ = Region::Box;
  m->box_ = bounds;
  m->quantity_ = quantity;
  m->updateScale();
  return m;
}

namespace {
// A VDB file cut short (an interrupted copy or upload, a full disk) still opens: OpenVDB reads the
// header and the topology and leaves the missing voxel values as they come, so the smoke is wrong
// without an error. And OpenVDB's reader trusts the counts and lengths in the header: a flipped
// byte there makes it allocate gigabytes (a 2 GB grid name; 4e9 metadata entries read past the end
// for half a minute). This walks the file's header, its grid descriptors and each grid's own
// metadata (the layout of OpenVDB's File::readGridDescriptors and Archive::readGrid) checking every
// count and length against the bytes the file has, and each grid's end against its size. Returns
// what is wrong, or "" (also for files written as a stream, which have no offsets to check).
class VdbHeaderWalk {
 public:
  VdbHeaderWalk(std::istream& is, uint64_t size) : is_(is), size_(size) {}
  uint64_t left() { return size_ - std::min<uint64_t>(size_, uint64_t(std::max<std::streamoff>(0, is_.tellg()))); }
  // A uint32 length (or count of items of at least `unit` bytes), within the bytes left.
  uint32_t length(const char* what, uint64_t unit = 1) {
    const std::streamoff pos = is_.tellg();
    const uint64_t at = pos < 0 ? size_ : uint64_t(pos);  // a failed stream: at the end
    uint32_t n = 0;
    is_.read(reinterpret_cast<char*>(&n), sizeof n);
    if (!is_) throw Fault(std::string(what) + " at byte " + std::to_string(at) + " is cut short");
    if (uint64_t(n) * unit > left())
      throw Fault(std::string(what) + " at byte " + std::to_string(at) + " is " + std::to_string(n) +
                  (unit > 1 ? ", more than the " + std::to_string(left()) + " bytes left in the file can hold"
                            : " bytes, more than the " + std::to_string(left()) + " bytes left in the file"));
    return n;
  }
  std::string string(const char* what) {
    std::string s(length(what), '\0');
    if (!s.empty()) is_.read(s.data(), std::streamsize(s.size()));
    return s;
  }
  void skip(uint64_t n) { is_.seekg(std::streamoff(n), std::ios::cur); }
  // A MetaMap (MetaMap::readMeta): a count, then per entry its name, its type name and its value
  // as a byte count and that many bytes (12 bytes at least).
  void metadata(const std::string& whose) {
    const uint32_t n = length((whose + " metadata count").c_str(), 12);
    for (uint32_t i = 0; i < n; ++i) {
      string((whose + " metadata name").c_str());
      string((whose + " metadata type").c_str());
      skip(length((whose + " metadata value size").c_str()));
    }
  }
  struct Fault {
    std::string what;
  };

 private:
  std::istream& is_;
  uint64_t size_;
};

std::string vdbHeaderFault(const std::string& path) {
  const uint64_t size = std::filesystem::file_size(path);
  std::ifstream is(path, std::ios::binary);
  int64_t magic = 0;
  uint32_t version = 0, library[2] = {0, 0};
  is.read(reinterpret_cast<char*>(&magic), sizeof magic);
  is.read(reinterpret_cast<char*>(&version), sizeof version);
  if (!is || magic != int64_t(openvdb::OPENVDB_MAGIC)) return "";  // not a VDB: io::File says so
  if (version < openvdb::OPENVDB_FILE_VERSION_BOOST_UUID || version > openvdb::OPENVDB_FILE_VERSION) return "";
  is.read(reinterpret_cast<char*>(library), sizeof library);
  char has_offsets = 0;
  is.read(&has_offsets, 1);
  if (version >= openvdb::OPENVDB_FILE_VERSION_SELECTIVE_COMPRESSION &&
      version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION)
    is.ignore(1);  // the file-wide compression flag of those versions
  is.ignore(36);   // the UUID, as text
  if (!is) return "the header is cut short (" + std::to_string(size) + " bytes)";
  VdbHeaderWalk walk(is, size);
  try {
    walk.metadata("the file's");  // read by io::File::open whether or not the file has offsets
    if (!has_offsets) return "";  // written as a stream: no descriptors to check
    // A descriptor (GridDescriptor::read): name, type, instance parent, three int64 offsets.
    const uint32_t grids = walk.length("the grid count", 3 * 4 + 3 * 8);
    struct Grid {
      std::string name;
      int64_t pos[3];  // grid, block, end
    };
    std::vector<Grid> gs(grids);
    for (uint32_t i = 0; i < grids; ++i) {
      gs[i].name = walk.string("a grid name");
      gs[i].name = gs[i].name.substr(0, gs[i].name.find('\x1e'));  // a unique name is "name\x1eN"
      walk.string("a grid type");
      walk.string("an instance parent name");
      is.read(reinterpret_cast<char*>(gs[i].pos), sizeof gs[i].pos);
      if (!is) return "grid " + std::to_string(i) + "'s descriptor is cut short (" + std::to_string(size) + " bytes)";
      const int64_t grid_pos = gs[i].pos[0], end = gs[i].pos[2];
      if (end < 0 || uint64_t(end) > size)
        return "grid '" + gs[i].name + "' ends at byte " + std::to_string(end) + " but the file has " +
               std::to_string(size) + " bytes";
      if (grid_pos < 0 || grid_pos > end)
        return "grid '" + gs[i].name + "' starts at byte " + std::to_string(grid_pos) + ", outside the file or after its end";
      is.seekg(end);
    }
    // Each grid's data begins with its compression flags and its own metadata (Archive::readGrid).
    const int flags = version >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION ? 4 : 0;
    for (const Grid& g : gs) {
      is.seekg(g.pos[0] + flags);
      walk.metadata("grid '" + g.name + "'");
      if (!is) return "grid '" + g.name + "' metadata is cut short";
    }
  } catch (const VdbHeaderWalk::Fault& f) {
    return f.what;
  }
  return "";
}
}  // namespace

MediumKeyframe Medium::readKeyframe(const std::string& vdb_file, const std::string& grid_name, float time) {
  initializeOpenVdb();
  const ReadingInputFile reading(vdb_file);  // names this file if reading it kills the check's child
  const std::string where = "grid '" + grid_name + "'";
  if (!std::filesystem::is_regular_file(vdb_file))
    throw InputError(vdb_file, where, "VDB file not found (paths are relative to the scene file)");
  const std::string short_by = vdbHeaderFault(vdb_file);  // plain reads: no OpenVDB call to throw
  if (!short_by.empty())
    throw InputError(vdb_file, where, "truncated or corrupt VDB file: " + short_by +
                                          " (was it written or copied completely?)");
  openvdb::io::File file(vdb_file);
  openvdb::GridBase::Ptr base;
  try {
    file.open(false);
    std::string names;
    bool found = false;
    for (auto it = file.beginName(); it != file.endName(); ++it) {
      names += (names.empty() ? "" : ", ") + it.gridName();
      if (it.gridName() == grid_name) found = true;
    }
    if (!found) {
      file.close();
      throw InputError(vdb_file, where, "no grid of that name; the file has: " + (names.empty() ? "(none)" : names));
    }
    base = file.readGrid(grid_name);
    file.close();
  } catch (const openvdb::Exception& e) {
    throw InputError(vdb_file, where, std::string("cannot read VDB file: ") + e.what());
  } catch (const std::bad_alloc&) {
    throw InputError(vdb_file, where, "cannot read VDB file: reading it needs more memory than there is "
                                      "(a corrupt count or size in the file?)");
  } catch (const std::length_error&) {
    throw InputError(vdb_file, where, "cannot read VDB file: a count or size in it is beyond any array's "
                                      "length (a corrupt file?)");
  }
  openvdb::FloatGrid::Ptr grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) throw InputError(vdb_file, where, "grid is of type " + base->valueType() + ", expected float (FloatGrid)");
  MediumKeyframe kf;
  kf.time = time;
  kf.grid = grid;
  kf.source = vdb_file + "\x1f" + grid_name;
  validateGrid(kf);
  return kf;
}

namespace {
// The file and grid a keyframe came from, for messages: kf.source is "<file>\x1f<grid>" when
// read from a file (readKeyframe), else a label, with the grid's own name.
std::pair<std::string, std::string> sourceFileAndGrid(const MediumKeyframe& kf) {
  if (const size_t s = kf.source.find('\x1f'); s != std::string::npos)
    return {kf.source.substr(0, s), kf.source.substr(s + 1)};
  return {kf.source, kf.grid ? kf.grid->getName() : ""};
}
}  // namespace

float Medium::validateGrid(const MediumKeyframe& kf) {
  const auto [file, grid] = sourceFileAndGrid(kf);
  const std::string where = "grid '" + grid + "'";
  if (!kf.grid) throw InputError(file, where, "no grid");
  if (!std::isfinite(kf.time)) throw InputError(file, where, "keyframe time must be finite");
  const openvdb::FloatGrid& g = *kf.grid;
  if (g.background() != 0.0f)
    throw InputError(file, where, "background (inactive) value is " + std::to_string(g.background()) + ", expected 0");
  if (g.tree().activeVoxelCount() == 0) throw InputError(file, where, "grid is empty (no active voxels)");
  float vmax = 0;
  for (auto it = g.tree().cbeginValueAll(); it; ++it) {
    const float v = *it;
    if (std::isfinite(v) && v >= 0.0f) {
      if (it.isValueOn()) vmax = std::max(vmax, v);
      continue;
    }
    const openvdb::Coord c = it.getCoord();
    const Vec3 w = toVec3(g.transform().indexToWorld(c));
    throw InputError(file, where,
                     std::string(std::isfinite(v) ? "negative value " + std::to_string(v) : "non-finite value (NaN/Inf)") +
                         " at voxel (" + std::to_string(c.x()) + "," + std::to_string(c.y()) + "," +
                         std::to_string(c.z()) + "), world (" + std::to_string(w.x) + "," + std::to_string(w.y) + "," +
                         std::to_string(w.z) + "); values must be finite and >= 0");
  }
  const Bounds3 b = activeWorldBounds(g);
  if (!isFinite(b.lo) || !isFinite(b.hi) || b.empty())
    throw InputError(file, where, "grid transform gives non-finite world bounds");
  if (!g.transform().isLinear()) throw InputError(file, where, "only linear (affine) grid transforms are supported");
  return vmax;
}

// A keyframe's voxel values on the index box that holds every non-zero value (leaf nodes and
// non-zero tiles); outside it the tree gives the background, 0 (validateGrid).
struct Medium::DenseVoxels {
  int lo[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  std::vector<float> v;  // x-major: ((i * n[1]) + j) * n[2] + k
  float at(int i, int j, int k) const {
    i -= lo[0], j -= lo[1], k -= lo[2];
    if (unsigned(i) >= unsigned(n[0]) || unsigned(j) >= unsigned(n[1]) || unsigned(k) >= unsigned(n[2])) return 0.0f;
    return v[(size_t(i) * size_t(n[1]) + size_t(j)) * size_t(n[2]) + size_t(k)];
  }
  // The eight voxel values of the cell whose lowest corner is (x, y, z), as c[a*4 + b*2 + d] for
  // corner (x+a, y+b, z+d) — the layout of BoxSampler's data[2][2][2].
  void corners(int x, int y, int z, float* c) const {
    const int i = x - lo[0], j = y - lo[1], k = z - lo[2];
    if (i >= 0 && j >= 0 && k >= 0 && i + 1 < n[0] && j + 1 < n[1] && k + 1 < n[2]) {
      const size_t sj = size_t(n[2]), si = size_t(n[1]) * sj;
      const float* p = v.data() + size_t(i) * si + size_t(j) * sj + size_t(k);
      c[0] = p[0], c[1] = p[1], c[2] = p[sj], c[3] = p[sj + 1];
      p += si;
      c[4] = p[0], c[5] = p[1], c[6] = p[sj], c[7] = p[sj + 1];
    } else {
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          for (int d = 0; d < 2; ++d) c[a * 4 + b * 2 + d] = at(x + a, y + b, z + d);
    }
  }
  // openvdb::tools::BoxSampler::sample(tree, ijk) on the copy: the same eight values, the same
  // interpolation.
  float sample(const openvdb::Vec3d& ip) const {
    const openvdb::Vec3i c = openvdb::tools::local_util::floorVec3(ip);
    const openvdb::Vec3d uvw = ip - c;
    float data[2][2][2];
    corners(c[0], c[1], c[2], &data[0][0][0]);
    return openvdb::tools::BoxSampler::trilinearInterpolation(data, uvw);
  }
  // The same trilinear interpolation in float (opticalDepth's march).
  float sampleFast(double x, double y, double z) const {
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const float u = float(x - fx), w = float(y - fy), s = float(z - fz);
    float c[8];
    corners(int(fx), int(fy), int(fz), c);
    auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
    return lerp(lerp(lerp(c[0], c[1], s), lerp(c[2], c[3], s), w), lerp(lerp(c[4], c[5], s), lerp(c[6], c[7], s), w), u);
  }
};

namespace {
constexpr size_t kMaxDenseVoxels = size_t(1) << 24;  // 64 MB a keyframe; larger grids keep the tree walk
}  // namespace

std::shared_ptr<const Medium::DenseVoxels> Medium::makeDense(const openvdb::FloatGrid& grid) {
  using Tree = openvdb::FloatGrid::TreeType;
  const Tree& tree = grid.tree();
  openvdb::CoordBBox box;
  tree.evalLeafBoundingBox(box);
  auto it = tree.cbeginValueAll();
  it.setMaxDepth(Tree::ValueAllCIter::LEAF_DEPTH - 1);  // tiles only
  for (; it; ++it)
    if (*it != 0.0f) box.expand(it.getBoundingBox());
  if (box.empty()) return nullptr;
  // The box's extent in 64 bits: two voxels 2^31 apart overflow CoordBBox::dim()'s int32.
  int64_t dim[3];
  for (int a = 0; a < 3; ++a) {
    dim[a] = int64_t(box.max()[a]) - int64_t(box.min()[a]) + 1;
    if (dim[a] <= 0 || dim[a] > int64_t(kMaxDenseVoxels)) return nullptr;
  }
  if (uint64_t(dim[0]) * uint64_t(dim[1]) > kMaxDenseVoxels ||
      uint64_t(dim[0]) * uint64_t(dim[1]) * uint64_t(dim[2]) > kMaxDenseVoxels)
    return nullptr;
  auto d = std::make_shared<Medium::DenseVoxels>();
  for (int a = 0; a < 3; ++a) d->lo[a] = box.min()[a], d->n[a] = int(dim[a]);
  d->v.resize(size_t(dim[0]) * size_t(dim[1]) * size_t(dim[2]));
  openvdb::FloatGrid::ConstUnsafeAccessor acc(tree);
  size_t q = 0;
  for (int i = box.min().x(); i <= box.max().x(); ++i)
    for (int j = box.min().y(); j <= box.max().y(); ++j)
      for (int k = box.min().z(); k <= box.max().z(); ++k) d->v[q++] = acc.getValue(openvdb::Coord(i, j, k));
  return d;
}

void Medium::addKeyframe(MediumKeyframe kf) {
  const float vmax = validateGrid(kf);
  // sigma_t = value x scale (x the spectral shape, <= 1 at the reference wavelength's side it is
  // normalised to) must stay where free-flight sampling advances: beyond ~1e4 1/m a step falls
  // under a float's resolution of the distance and tracking stalls (and no smoke is that dense).
  if (double(vmax) * double(scale_) * double(std::max(1.0f, shape_max_)) > kMaxExtinction) {
    const auto [file, grid] = sourceFileAndGrid(kf);
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "extinction up to %.4g 1/m (value %.4g x %.4g); at most %.0f 1/m is accepted (an optical depth of "
                  "10 per millimetre; dense smoke is below ~100 1/m)",
                  double(vmax) * scale_ * std::max(1.0f, shape_max_), double(vmax), double(scale_), kMaxExtinction);
    throw InputError(file, "grid '" + grid + "'", buf);
  }
  auto it = std::lower_bound(keyframes_.begin(), keyframes_.end(), kf.time,
                             [](const MediumKeyframe& a, float t) { return a.time < t; });
  const size_t at = size_t(it - keyframes_.begin());
  auto dense = makeDense(*kf.grid);
  if (it != keyframes_.end() && it->time == kf.time) {
    *it = std::move(kf);
    dense_[at] = std::move(dense);
  } else {
    keyframes_.insert(it, std::move(kf));
    dense_.insert(dense_.begin() + std::ptrdiff_t(at), std::move(dense));
  }
  rebuildMajorant();
}

bool Medium::removeKeyframe(float time) {
  auto it = std::find_if(keyframes_.begin(), keyframes_.end(), [&](const MediumKeyframe& k) { return k.time == time; });
  if (it == keyframes_.end()) return false;
  dense_.erase(dense_.begin() + (it - keyframes_.begin()));
  keyframes_.erase(it);
  if (keyframes_.empty())
    majorant_.reset();
  else
    rebuildMajorant();
  return true;
}

void Medium::updateScale() {
  scale_ = quantity_ == DensityQuantity::SootDensity ? mass_extinction_ : 1.0f;
  if (!keyframes_.empty()) rebuildMajorant();
}

void Medium::setSpectralExponent(float alpha, float lambda_ref_nm) {
  for (int b = 0; b < kSpectrumBands; ++b) shape_[b] = std::pow(bandCenter(b) / lambda_ref_nm, -alpha);
  shape_max_ = shape_.maxValue();
}

void Medium::setAlbedo(const Spectrum& albedo) {
  for (int b = 0; b < kSpectrumBands; ++b) albedo_[b] = std::clamp(albedo[b], 0.0f, 1.0f);
}

void Medium::setEmission(const Spectrum& radiance) {
  emission_ = radiance;
  emission_kind_ = radiance.isBlack() ? EmissionKind::None : EmissionKind::Constant;
}

void Medium::setEmissionTemperature(float kelvin) {
  emission_temperature_ = kelvin;
  emission_ = blackbodyLookup(kelvin);
  emission_kind_ = kelvin > 0 ? EmissionKind::Constant : EmissionKind::None;
}

void Medium::setEmissionTemperatureGrid(MediumKeyframe temperature) {
  validateGrid(temperature);
  blackbodyTable();
  temperature_ = std::move(temperature);
  emission_kind_ = EmissionKind::TemperatureGrid;
}

void Medium::setMajorantSuperVoxel(int voxels) {
  super_voxel_ = voxels;
  if (!keyframes_.empty()) rebuildMajorant();
}

void Medium::rebuildMajorant() {
  Bounds3 b;
  voxel_size_ = kInfinity;
  for (const MediumKeyframe& kf : keyframes_) {
    b.expand(activeWorldBounds(*kf.grid));
    const openvdb::Vec3d vs = kf.grid->voxelSize();
    voxel_size_ = std::min(voxel_size_, float(std::min(vs.x(), std::min(vs.y(), vs.z()))));
  }
  if (!box_.empty()) b = intersectBounds(b, box_);
  bounds_ = b;
  if (b.empty()) {  // grid entirely outside the clip box: an empty medium
    majorant_.reset();
    return;
  }
  majorant_ = std::make_unique<MajorantGrid>(MajorantGrid::forVoxelSize(b, voxel_size_, super_voxel_));
  for (const MediumKeyframe& kf : keyframes_) majorant_->stampGrid(majorant_->addLayer(0.0f), *kf.grid, scale_);
}

void Medium::keyframeBlend(float time, int* i0, int* i1, float* w) const {
  const int n = int(keyframes_.size());
  *i0 = *i1 = 0;
  *w = 0;
  if (n <= 1 || !(time > keyframes_[0].time)) return;
  if (time >= keyframes_[n - 1].time) {
    *i0 = *i1 = n - 1;
    return;
  }
  const auto it = std::upper_bound(keyframes_.begin(), keyframes_.end(), time,
                                   [](float t, const MediumKeyframe& k) { return t < k.time; });
  const int hi = int(it - keyframes_.begin());
  *i0 = hi - 1;
  *i1 = hi;
  *w = (time - keyframes_[hi - 1].time) / (keyframes_[hi].time - keyframes_[hi - 1].time);
}

// ---------------------------------------------------------------------------------------------
// Queries
bool Medium::inside(const Vec3& p) const {
  if (!bounds_.contains(p)) return false;
  if (region_ == Region::Box) return true;
  float hits[kMaxMeshHits];
  bool odd = false;
  meshCrossings(mesh_, p, normalize(Vec3(0.5773f, 0.5774f, 0.5775f)), hits, &odd);
  return odd;
}

int Medium::regionIntervals(const Ray& ray, float tmax, float* t0, float* t1) const {
  if (bounds_.empty()) return 0;
  Ray r = ray;
  r.tmax = tmax;
  float a, b;
  if (!bounds_.intersect(r, &a, &b)) return 0;
  if (region_ == Region::Box) {
    if (!(b > a)) return 0;
    t0[0] = a;
    t1[0] = b;
    return 1;
  }
  float hits[kMaxMeshHits];
  bool odd = false;
  const int n = meshCrossings(mesh_, ray.o, ray.d, hits, &odd);
  bool in = odd;
  float cur = 0;
  int count = 0;
  for (int i = 0; i <= n && count < kMaxIntervals; ++i) {
    const float th = i < n ? hits[i] : kInfinity;
    if (in) {
      const float lo = cur, hi = std::min(th, tmax);
      if (hi > lo) {
        t0[count] = lo;
        t1[count] = hi;
        ++count;
      }
    }
    if (th >= tmax) break;
    in = !in;
    cur = th;
  }
  return count;
}

DensityLookup::DensityLookup(const Medium& medium, float time) : medium_(&medium) {
  if (!medium.keyframes_.empty()) {
    medium.keyframeBlend(time, &i0_, &i1_, &w_);
    if (w_ < 1.0f) {
      d0_ = medium.dense_[size_t(i0_)].get();
      if (!d0_) a0_.emplace(medium.keyframes_[i0_].grid->tree());
    }
    if (w_ > 0.0f) {
      d1_ = medium.dense_[size_t(i1_)].get();
      if (!d1_) a1_.emplace(medium.keyframes_[i1_].grid->tree());
    }
  }
  if (medium.emission_kind_ == Medium::EmissionKind::TemperatureGrid) temp_.emplace(medium.temperature_.grid->tree());
}

float DensityLookup::referenceExtinction(const Vec3& p) {
  const Medium& m = *medium_;
  if (m.keyframes_.empty()) return m.inside(p) ? m.sigma_ref_const_ : 0.0f;
  if (!m.bounds_.contains(p)) return 0.0f;
  const openvdb::Vec3d wp(p.x, p.y, p.z);
  float v = 0;
  if (d0_ || a0_) {
    const openvdb::Vec3d ip = m.keyframes_[i0_].grid->transform().worldToIndex(wp);
    v += (1.0f - w_) * (d0_ ? d0_->sample(ip) : openvdb::tools::BoxSampler::sample(*a0_, ip));
  }
  if (d1_ || a1_) {
    const openvdb::Vec3d ip = m.keyframes_[i1_].grid->transform().worldToIndex(wp);
    v += w_ * (d1_ ? d1_->sample(ip) : openvdb::tools::BoxSampler::sample(*a1_, ip));
  }
  return std::max(0.0f, v * m.scale_);
}

double DensityLookup::midpointSum(const Ray& ray, float t0, float dt, int steps) {
  const Medium& m = *medium_;
  double sum = 0;
  if (m.keyframes_.empty() || a0_ || a1_) {  // homogeneous, or a keyframe without a dense copy
    for (int k = 0; k < steps; ++k) sum += referenceExtinction(ray.at(t0 + (float(k) + 0.5f) * dt));
    return sum;
  }
  struct Line {
    const Medium::DenseVoxels* d;
    float w;
    openvdb::Vec3d o, s;  // index-space point of step 0 and the step
  } lines[2];
  int nl = 0;
  // The step in double: a float p0 + d dt would be off by ~1e-7 |p0|, i.e. ~1e-5 of a step, and
  // that drift accumulates along the march.
  const Vec3 p0 = ray.at(t0 + 0.5f * dt);
  const openvdb::Vec3d w0(p0.x, p0.y, p0.z), w1 = w0 + openvdb::Vec3d(ray.d.x, ray.d.y, ray.d.z) * double(dt);
  auto line = [&](const Medium::DenseVoxels* d, int kf, float w) {
    const openvdb::math::Transform& tr = m.keyframes_[size_t(kf)].grid->transform();
    const openvdb::Vec3d a = tr.worldToIndex(w0);
    lines[nl++] = {d, w, a, tr.worldToIndex(w1) - a};  // affine transforms (validateGrid)
  };
  if (d0_) line(d0_, i0_, 1.0f - w_);
  if (d1_) line(d1_, i1_, w_);
  for (int k = 0; k < steps; ++k) {
    if (!m.bounds_.contains(ray.at(t0 + (float(k) + 0.5f) * dt))) continue;
    float v = 0;
    for (int l = 0; l < nl; ++l) {
      const Line& L = lines[l];
      const double q = double(k);
      v += L.w * L.d->sampleFast(L.o.x() + q * L.s.x(), L.o.y() + q * L.s.y(), L.o.z() + q * L.s.z());
    }
    sum += std::max(0.0f, v * m.scale_);
  }
  return sum;
}

Spectrum DensityLookup::emissionRadiance(const Vec3& p) {
  const Medium& m = *medium_;
  switch (m.emission_kind_) {
    case Medium::EmissionKind::None: return Spectrum(0.0f);
    case Medium::EmissionKind::Constant:
    case Medium::EmissionKind::Temperature: return m.emission_;
    case Medium::EmissionKind::TemperatureGrid: {
      const openvdb::Vec3d ip = m.temperature_.grid->transform().worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
      return blackbodyLookup(openvdb::tools::BoxSampler::sample(*temp_, ip));
    }
  }
  return Spectrum(0.0f);
}

MediumProperties DensityLookup::properties(const Vec3& p) {
  const Medium& m = *medium_;
  MediumProperties r;
  const float s = referenceExtinction(p);
  const Spectrum st = m.shape_ * s;
  r.sigma_s = st * m.albedo_;
  r.sigma_a = st - r.sigma_s;
  if (m.emission_kind_ != Medium::EmissionKind::None && s > 0) r.emission = emissionRadiance(p);
  return r;
}

float Medium::referenceExtinction(const Vec3& p, float time) const {
  DensityLookup l(*this, time);
  return l.referenceExtinction(p);
}
MediumProperties Medium::properties(const Vec3& p, float time) const {
  DensityLookup l(*this, time);
  return l.properties(p);
}
Spectrum Medium::emissionRadiance(const Vec3& p, float time) const {
  DensityLookup l(*this, time);
  return l.emissionRadiance(p);
}

// ---------------------------------------------------------------------------------------------
// Majorant iteration
MajorantIterator::MajorantIterator(const Medium& medium, const Ray& ray, float tmax, float time)
    : medium_(&medium), ray_(ray), time_(time) {
  count_ = medium.regionIntervals(ray, tmax, t0_, t1_);
  medium.keyframeBlend(time, &i0_, &i1_, &w_);
}

bool MajorantIterator::startInterval() {
  const MajorantGrid& g = *medium_->majorantGrid();
  t_cursor_ = t0_[current_];
  const Vec3 p = ray_.at(t_cursor_);
  g.cellOf(p, &cell_[0], &cell_[1], &cell_[2]);
  const Vec3 cs = g.cellSize();
  for (int a = 0; a < 3; ++a) {
    const float d = ray_.d[a];
    const float lo = g.bounds().lo[a] + float(cell_[a]) * cs[a];
    if (d > 0) {
      step_[a] = 1;
      t_next_[a] = (lo + cs[a] - ray_.o[a]) / d;
      t_delta_[a] = cs[a] / d;
    } else if (d < 0) {
      step_[a] = -1;
      t_next_[a] = (lo - ray_.o[a]) / d;
      t_delta_[a] = -cs[a] / d;
    } else {
      step_[a] = 0;
      t_next_[a] = kInfinity;
      t_delta_[a] = kInfinity;
    }
  }
  return true;
}

bool MajorantIterator::next(MajorantSegment* seg) {
  if (!medium_) return false;
  const float smax = medium_->shapeMax();
  for (;;) {
    if (!dda_active_) {
      if (++current_ >= count_) return false;
      if (medium_->isHomogeneous() || !medium_->majorantGrid()) {
        if (medium_->isHomogeneous()) {
          *seg = {t0_[current_], t1_[current_], medium_->homogeneousExtinction() * smax};
          return true;
        }
        continue;  // empty heterogeneous medium
      }
      startInterval();
      dda_active_ = true;
    }
    const MajorantGrid& g = *medium_->majorantGrid();
    int axis = t_next_[0] < t_next_[1] ? 0 : 1;
    if (t_next_[2] < t_next_[axis]) axis = 2;
    const float t_end = std::min(t_next_[axis], t1_[current_]);
    const float t_start = t_cursor_;
    const float value = g.value(i0_, i1_, w_, cell_[0], cell_[1], cell_[2]);
    if (t_end >= t1_[current_]) {
      dda_active_ = false;
    } else {
      cell_[axis] += step_[axis];
      t_next_[axis] += t_delta_[axis];
      t_cursor_ = std::max(t_cursor_, t_end);
      if (cell_[axis] < 0 || cell_[axis] >= g.resolution(axis)) dda_active_ = false;
    }
    if (t_end > t_start) {
      *seg = {t_start, t_end, value * smax};
      return true;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Transport
Spectrum opticalDepth(const MediaList& media, const Vec3& a, const Vec3& b, float time, float step_voxels) {
  Spectrum tau(0.0f);
  const float len = distance(a, b);
  if (!(len > 0)) return tau;
  const Ray ray{a, (b - a) / len};
  for (const auto& mp : media) {
    const Medium& m = *mp;
    float t0[Medium::kMaxIntervals], t1[Medium::kMaxIntervals];
    const int n = m.regionIntervals(ray, len, t0, t1);
    double sum = 0;
    if (m.isHomogeneous()) {
      for (int i = 0; i < n; ++i) sum += double(t1[i] - t0[i]);
      sum *= m.homogeneousExtinction();
    } else {
      DensityLookup lookup(m, time);
      const float h = std::max(step_voxels, 1e-3f) * m.voxelSize();
      for (int i = 0; i < n; ++i) {
        const float L = t1[i] - t0[i];
        const int steps = std::max(1, int(std::ceil(L / h)));
        const float dt = L / float(steps);
        sum += lookup.midpointSum(ray, t0[i], dt, steps) * dt;
      }
    }
    tau += m.extinctionShape() * float(sum);
  }
  return tau;
}

Spectrum transmittance(const Medium& m, const Ray& ray, float len, float time, TrackingRng& rng) {
  if (m.isHomogeneous()) {
    float t0[Medium::kMaxIntervals], t1[Medium::kMaxIntervals];
    const int n = m.regionIntervals(ray, len, t0, t1);
    float d = 0;
    for (int i = 0; i < n; ++i) d += t1[i] - t0[i];
    return d > 0 ? exp(m.extinctionShape() * (-m.homogeneousExtinction() * d)) : Spectrum(1.0f);
  }
  // Ratio tracking: T *= 1 - sigma_t(x) / sigma_maj at tentative collisions x ~ sigma_maj.
  Spectrum T(1.0f);
  MajorantIterator it(m, ray, len, time);
  std::optional<DensityLookup> lookup;
  MajorantSegment seg;
  const Spectrum& shape = m.extinctionShape();
  while (it.next(&seg)) {
    if (!(seg.sigma_maj > 0)) continue;
    float t = seg.t0;
    for (;;) {
      t -= std::log(1.0f - rng.uniform()) / seg.sigma_maj;
      if (t >= seg.t1) break;
      if (!lookup) lookup.emplace(m, time);
      const float s = lookup->referenceExtinction(ray.at(t)) / seg.sigma_maj;
      for (int k = 0; k < kSpectrumBands; ++k) T[k] *= 1.0f - shape[k] * s;
      const float q = T.maxValue();
      if (q < 0.1f) {  // Russian roulette on the transmittance estimate (unbiased)
        if (!(q > 0) || rng.uniform() >= q) return Spectrum(0.0f);
        T /= q;
      }
    }
  }
  return T;
}

Spectrum transmittance(const MediaList& media, const Vec3& a, const Vec3& b, float time, TrackingRng& rng) {
  Spectrum T(1.0f);
  const float len = distance(a, b);
  if (!(len > 0)) return T;
  const Ray ray{a, (b - a) / len};
  for (const auto& mp : media) {
    T *= transmittance(*mp, ray, len, time, rng);
    if (T.isBlack()) break;
  }
  return T;
}

namespace {
constexpr int kMaxTrackedMedia = 8;

struct CollisionStream {
  MajorantIterator it;
  MajorantSegment seg;
  bool has_seg = false;
  float cursor = 0;     // where the current exponential step started
  float t = kInfinity;  // next tentative collision
  float sigma_maj = 0;

  // Next tentative collision after `cursor` against the piecewise-constant majorant.
  void advance(TrackingRng& rng) {
    float tau = -std::log(1.0f - rng.uniform());
    while (has_seg) {
      cursor = std::max(cursor, seg.t0);
      if (seg.sigma_maj > 0) {
        const float dt = tau / seg.sigma_maj;
        if (cursor + dt < seg.t1) {
          t = cursor + dt;
          cursor = t;
          sigma_maj = seg.sigma_maj;
          return;
        }
        tau -= seg.sigma_maj * (seg.t1 - cursor);
      }
      has_seg = it.next(&seg);
    }
    t = kInfinity;
  }
};
}  // namespace

MediumEvent sampleFreeFlight(const MediaList& media, const Ray& ray, float tmax, float time, TrackingRng& rng,
                             Spectrum& beta, Spectrum& L) {
  MediumEvent ev;
  // Media that neither scatter nor emit only attenuate: they are not tracked, the path is weighted
  // by their transmittance up to the event instead (same expectation, less variance, no
  // collisions: "albedo 0 => no scattering work").
  const Medium* tracked[kMaxTrackedMedia];
  int n = 0;
  bool untracked = false;
  for (const auto& m : media) {
    if (!m->hasScattering() && !m->hasEmission()) untracked = true;
    else if (n < kMaxTrackedMedia) tracked[n++] = m.get();
  }
  auto attenuate = [&](float t_end) {
    if (!untracked) return;
    const float len = std::min(t_end, 1e30f);
    for (const auto& m : media)
      if (!m->hasScattering() && !m->hasEmission()) beta *= transmittance(*m, ray, len, time, rng);
  };
  CollisionStream streams[kMaxTrackedMedia];
  std::optional<DensityLookup> lookups[kMaxTrackedMedia];
  for (int i = 0; i < n; ++i) {
    streams[i].it = MajorantIterator(*tracked[i], ray, tmax, time);
    streams[i].has_seg = streams[i].it.next(&streams[i].seg);
    if (streams[i].has_seg) {
      streams[i].cursor = streams[i].seg.t0;
      streams[i].advance(rng);
    }
  }
  for (;;) {
    int k = -1;
    float tk = tmax;
    for (int i = 0; i < n; ++i)
      if (streams[i].t < tk) {
        tk = streams[i].t;
        k = i;
      }
    if (k < 0) {  // Escaped
      attenuate(tmax);
      return ev;
    }
    CollisionStream& s = streams[k];
    if (!lookups[k]) lookups[k].emplace(*tracked[k], time);
    const Vec3 p = ray.at(tk);
    const MediumProperties mp = lookups[k]->properties(p);
    const float smaj = s.sigma_maj;
    const float inv_maj = 1.0f / smaj;
    if (tracked[k]->hasEmission()) L += beta * mp.sigma_a * mp.emission * inv_maj;
    const Spectrum sigma_n = Spectrum(smaj) - mp.sigma_a - mp.sigma_s;
    // History-aware event probabilities (Kutz et al. 2017, sec. 4.2): averages of beta * sigma.
    Spectrum abs_n;
    for (int b = 0; b < kSpectrumBands; ++b) abs_n[b] = std::abs(sigma_n[b]);
    const float pa = average(beta * mp.sigma_a), ps = average(beta * mp.sigma_s), pn = average(beta * abs_n);
    const float c = pa + ps + pn;
    if (!(c > 0) || !std::isfinite(c)) {
      ev.kind = MediumEvent::Absorbed;
      ev.t = tk;
      ev.p = p;
      ev.medium = tracked[k];
      beta = Spectrum(0.0f);
      return ev;
    }
    const float u = rng.uniform() * c;
    if (u < pa) {
      ev.kind = MediumEvent::Absorbed;
      ev.t = tk;
      ev.p = p;
      ev.medium = tracked[k];
      return ev;
    }
    if (u < pa + ps) {
      beta *= mp.sigma_s * (inv_maj * c / ps);
      attenuate(tk);
      ev.kind = MediumEvent::Scattered;
      ev.t = tk;
      ev.p = p;
      ev.medium = tracked[k];
      return ev;
    }
    beta *= sigma_n * (inv_maj * c / pn);
    s.advance(rng);
  }
}

}  // namespace smokevis
