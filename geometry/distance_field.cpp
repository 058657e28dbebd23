// Distance fields through OpenVDB: build (meshToVolume), sample (trilinear, thread-local accessors) and
// the on-disk cache (.vdb keyed by an FNV-1a hash of the mesh and the options).
#include "distance_field.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/math/Proximity.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <openvdb/tree/ValueAccessor.h>
#include <openvdb/util/NullInterrupter.h>
#include <openvdb/util/logging.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "format.h"
#include "input_file.h"
#include "interrupt.h"

namespace tiledem {

namespace {

using FloatGrid = openvdb::FloatGrid;
using FloatTree = openvdb::FloatTree;
// Unregistered ("unsafe") accessor: it never touches the tree's accessor registry, so a thread-local
// one outliving its field is harmless as long as it is never used again (ids below are never reused).
using ConstAccessor = openvdb::tree::ValueAccessor<const FloatTree, false>;

constexpr const char* kGridName = "sdf";
constexpr const char* kFormatTag = "tiledem-sdf-1";

// Gradient shorter than this (the interpolant's slope, 1 on a true distance field) means a ridge.
constexpr double kRidgeGradient = 0.25;
// Below this length no direction is trusted at all.
constexpr double kNoGradient = 1e-6;

// ---- One-time library set-up --------------------------------------------------------------------

void init_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] {
    openvdb::initialize();
    // OpenVDB logs through log4cplus: give it its console appender (else "No appenders" on each
    // warning) and keep it to warnings and errors.
    openvdb::logging::initialize(/*useColor=*/false);
    openvdb::logging::setLevel(openvdb::logging::Level::Warn);
  });
}

// ---- Hashes ---------------------------------------------------------------------------------------

constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= kFnvPrime;
  }
  return h;
}
template <class T>
std::uint64_t fnv1a_value(const T& v, std::uint64_t h) {
  static_assert(std::is_trivially_copyable<T>::value, "hash raw bytes of plain values only");
  return fnv1a(&v, sizeof(T), h);
}

// Word-wise FNV-style checksum for the (large) voxel data: 8 bytes per multiply.
struct WordHash {
  std::uint64_t h = kFnvOffset;
  void add(const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, b + i, 8);
      h = (h ^ w) * kFnvPrime;
      h ^= h >> 29;
    }
    for (; i < n; ++i) h = (h ^ b[i]) * kFnvPrime;
  }
  template <class T>
  void add_value(const T& v) { add(&v, sizeof(T)); }
};

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// Interior band actually used (0 in the options means "same as the open side").
double interior_voxels(const SdfOptions& opt) {
  if (opt.shell) return 0;
  return opt.interior_band_voxels > 0 ? opt.interior_band_voxels : opt.half_band_voxels;
}

// Cache key: everything the voxel values depend on.
std::uint64_t cache_key(const TriMesh& mesh, const SdfOptions& opt) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  static_assert(sizeof(std::array<int, 3>) == 3 * sizeof(int), "triangles must be three packed ints");
  std::uint64_t h = fnv1a(kFormatTag, std::strlen(kFormatTag), kFnvOffset);
  h = fnv1a_value(static_cast<std::int64_t>(OPENVDB_LIBRARY_VERSION_NUMBER), h);
  h = fnv1a_value(static_cast<std::uint64_t>(mesh.vertices.size()), h);
  h = fnv1a_value(static_cast<std::uint64_t>(mesh.triangles.size()), h);
  if (!mesh.vertices.empty()) h = fnv1a(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3), h);
  if (!mesh.triangles.empty())
    h = fnv1a(mesh.triangles.data(), mesh.triangles.size() * sizeof(std::array<int, 3>), h);
  h = fnv1a_value(opt.voxel_m, h);
  h = fnv1a_value(opt.half_band_voxels, h);
  h = fnv1a_value(interior_voxels(opt), h);
  h = fnv1a_value(static_cast<std::uint8_t>(opt.shell ? 1 : 0), h);
  h = fnv1a_value(opt.shell ? opt.thickness_m : 0.0, h);
  h = fnv1a_value(static_cast<std::uint8_t>(opt.renormalize && !opt.shell ? 1 : 0), h);
  h = fnv1a_value(static_cast<std::uint8_t>(opt.exact_distances ? 1 : 0), h);
  return h;
}

// Checksum of a tree's content: leaf origins, masks and values, then tiles and background.
std::uint64_t tree_checksum(const FloatTree& tree) {
  WordHash wh;
  wh.add_value(tree.background());
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord o = leaf->origin();
    wh.add(o.data(), 3 * sizeof(openvdb::Int32));
    const auto& mask = leaf->getValueMask();
    for (openvdb::Index w = 0; w < mask.WORD_COUNT; ++w) wh.add_value(mask.getWord<openvdb::Index64>(w));
    wh.add(leaf->buffer().data(), FloatTree::LeafNodeType::SIZE * sizeof(float));
  }
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);  // tiles only, no voxels
  for (; tile; ++tile) {
    const openvdb::Coord c = tile.getCoord();
    wh.add(c.data(), 3 * sizeof(openvdb::Int32));
    wh.add_value(static_cast<std::int32_t>(tile.getDepth()));
    wh.add_value(*tile);
    wh.add_value(static_cast<std::uint8_t>(tile.isValueOn()));
  }
  return wh.h;
}

// ---- Mesh adapter for meshToVolume: index-space points straight from the double vertices ----------

struct MeshAdapter {
  const TriMesh* mesh;
  double inv_voxel;
  std::size_t polygonCount() const { return mesh->triangles.size(); }
  std::size_t pointCount() const { return mesh->vertices.size(); }
  std::size_t vertexCount(std::size_t) const { return 3; }
  void getIndexSpacePoint(std::size_t n, std::size_t v, openvdb::Vec3d& pos) const {
    const Vec3& p = mesh->vertices[static_cast<std::size_t>(mesh->triangles[n][v])];
    pos = openvdb::Vec3d(p.x * inv_voxel, p.y * inv_voxel, p.z * inv_voxel);
  }
};

// ---- Exact nearest-triangle distances (bounding-volume hierarchy in index space) -----------------

// Triangles in index space, each with its box and plane, in a median-split bounding-volume tree.
class TriangleBvh {
 public:
  TriangleBvh(const TriMesh& mesh, double inv_voxel) {
    const std::size_t n = mesh.triangles.size();
    std::vector<Tri> tris(n);
    std::vector<int> order(n);
    for (std::size_t i = 0; i < n; ++i) {
      Tri& t = tris[i];
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = mesh.vertices[static_cast<std::size_t>(mesh.triangles[i][k])];
        t.v[k] = openvdb::Vec3d(p.x * inv_voxel, p.y * inv_voxel, p.z * inv_voxel);
      }
      for (int k = 0; k < 3; ++k) {
        t.lo[k] = std::min({t.v[0][k], t.v[1][k], t.v[2][k]});
        t.hi[k] = std::max({t.v[0][k], t.v[1][k], t.v[2][k]});
      }
      const openvdb::Vec3d nrm = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
      const double len = nrm.length();
      t.has_plane = len > 0;  // degenerate triangles: no plane test
      t.n = t.has_plane ? nrm / len : openvdb::Vec3d(0, 0, 0);
      t.off = t.n.dot(t.v[0]);
      order[i] = static_cast<int>(i);
    }
    tri_.swap(tris);
    nodes_.reserve(2 * n / kLeafSize + 2);
    build(order, 0, static_cast<int>(n));
    // Triangles in leaf order
    std::vector<Tri> sorted(n);
    for (std::size_t i = 0; i < n; ++i) sorted[i] = tri_[static_cast<std::size_t>(order[i])];
    tri_.swap(sorted);
  }

  // Indices of the triangles whose boxes come closer than r (index units) to the box [lo, hi].
  void gather(const openvdb::Vec3d& lo, const openvdb::Vec3d& hi, double r, std::vector<int>& out) const {
    out.clear();
    const double r2 = r * r;
    std::vector<int> stack{0};
    while (!stack.empty()) {
      const int id = stack.back();
      stack.pop_back();
      const Node& nd = nodes_[static_cast<std::size_t>(id)];
      if (box_box_dist2(nd.lo, nd.hi, lo, hi) >= r2) continue;
      if (nd.count > 0) {
        for (int i = nd.start; i < nd.start + nd.count; ++i) {
          const Tri& t = tri_[static_cast<std::size_t>(i)];
          if (box_box_dist2(t.lo, t.hi, lo, hi) < r2) out.push_back(i);
        }
      } else {
        stack.push_back(id + 1);   // left child follows its parent
        stack.push_back(nd.start); // right child
      }
    }
  }

  // Squared distance (index units^2) from p to the nearest of the `cands`, if below bound2; else bound2.
  double nearest2(const openvdb::Vec3d& p, const std::vector<int>& cands, double bound2) const {
    double best = bound2;
    openvdb::Vec3d uvw;
    for (int i : cands) {
      const Tri& t = tri_[static_cast<std::size_t>(i)];
      if (t.has_plane) {
        const double dp = t.n.dot(p) - t.off;  // the plane is never farther than the triangle
        if (dp * dp >= best) continue;
      }
      const double d2 = (p - openvdb::math::closestPointOnTriangleToPoint(t.v[0], t.v[1], t.v[2], p, uvw)).lengthSqr();
      best = std::min(best, d2);
    }
    return best;
  }

 private:
  static constexpr int kLeafSize = 4;
  struct Tri {
    openvdb::Vec3d v[3];
    double lo[3], hi[3];
    openvdb::Vec3d n;  // unit normal (zero if degenerate)
    double off = 0;    // n . v0
    bool has_plane = false;
  };
  struct Node {
    double lo[3], hi[3];
    int start = 0;  // leaf: first triangle; inner: index of the right child (the left one follows)
    int count = 0;  // leaf: number of triangles; inner: 0
  };

  template <class A, class B>
  static double box_box_dist2(const A& alo, const A& ahi, const B& blo, const B& bhi) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::max({0.0, blo[k] - ahi[k], alo[k] - bhi[k]});
      d2 += d * d;
    }
    return d2;
  }

  // Node over order[b, e): box of its triangles, split at the median centre on the widest axis.
  int build(std::vector<int>& order, int b, int e) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Node nd;
    double clo[3], chi[3];
    for (int k = 0; k < 3; ++k) {
      nd.lo[k] = clo[k] = std::numeric_limits<double>::max();
      nd.hi[k] = chi[k] = -std::numeric_limits<double>::max();
    }
    auto centre = [&](int i, int k) {
      const Tri& t = tri_[static_cast<std::size_t>(i)];
      return 0.5 * (t.lo[k] + t.hi[k]);
    };
    for (int i = b; i < e; ++i) {
      const Tri& t = tri_[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      for (int k = 0; k < 3; ++k) {
        nd.lo[k] = std::min(nd.lo[k], t.lo[k]);
        nd.hi[k] = std::max(nd.hi[k], t.hi[k]);
        clo[k] = std::min(clo[k], centre(order[static_cast<std::size_t>(i)], k));
        chi[k] = std::max(chi[k], centre(order[static_cast<std::size_t>(i)], k));
      }
    }
    if (e - b <= kLeafSize) {
      nd.start = b;
      nd.count = e - b;
      nodes_[static_cast<std::size_t>(id)] = nd;
      return id;
    }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    const int mid = b + (e - b) / 2;
    std::nth_element(order.begin() + b, order.begin() + mid, order.begin() + e,
                     [&](int x, int y) { return centre(x, axis) < centre(y, axis); });
    build(order, b, mid);  // left child: id + 1
    nd.start = build(order, mid, e);
    nd.count = 0;
    nodes_[static_cast<std::size_t>(id)] = nd;
    return id;
  }

  std::vector<Node> nodes_;
  std::vector<Tri> tri_;
};

// Replace each active value by the exact distance to the nearest triangle (keeping OpenVDB's sign), then
// deactivate voxels beyond the requested band (world units: keep_out outside, keep_in inside), setting
// them to the background values +-bg_out / bg_in, and prune.
// SdfOptions::progress, one call at a time, each percent once: a build's passes report through it.
class BuildProgress {
 public:
  BuildProgress(const SdfOptions& opt, std::string phase) : opt_(opt), phase_(std::move(phase)) {}
  void report(double fraction) {
    if (!opt_.progress) return;
    const int pct = static_cast<int>(std::floor(100 * std::clamp(fraction, 0.0, 1.0)));
    if (pct <= last_.load(std::memory_order_relaxed)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (pct <= last_.load()) return;
    last_ = pct;
    opt_.progress(phase_, 0.01 * pct);
  }

 private:
  const SdfOptions& opt_;
  std::string phase_;
  std::atomic<int> last_{-1};
  std::mutex mutex_;
};

// OpenVDB's voxelisation asks wasInterrupted(percent) between its passes (on the calling thread;
// without a percent from its workers): the percentages go to the build's progress.
struct ProgressInterrupter : openvdb::util::NullInterrupter {
  explicit ProgressInterrupter(BuildProgress& p) : progress(p) {}
  bool wasInterrupted(int percent = -1) override {
    if (percent >= 0) progress.report(0.01 * percent);
    return false;
  }
  BuildProgress& progress;
};

void exact_correction(FloatGrid& grid, const TriMesh& mesh, double h, float keep_out, float keep_in,
                      float bg_out, float bg_in, BuildProgress& progress) {
  const TriangleBvh bvh(mesh, 1.0 / h);
  using Leaf = FloatTree::LeafNodeType;
  openvdb::tree::LeafManager<FloatTree> leaves(grid.tree());
  const double n_leaves = static_cast<double>(std::max<std::size_t>(1, leaves.leafCount()));
  std::atomic<std::size_t> done{0};
  progress.report(0);
  leaves.foreach([&](Leaf& leaf, std::size_t) {
    struct Count {  // this leaf counts as done however the body returns
      std::atomic<std::size_t>& done;
      BuildProgress& progress;
      double n;
      ~Count() { progress.report(static_cast<double>(++done) / n); }
    } count{done, progress, n_leaves};
    // Candidates for the whole 8^3 leaf: OpenVDB's value is the (float) distance to *some* triangle, an
    // upper bound of the nearest one, so only triangles within the largest value of the leaf matter
    if (leaf.getValueMask().isOff() || interrupt_requested()) return;
    double r_max = 0;
    for (auto it = leaf.cbeginValueOn(); it; ++it) r_max = std::max(r_max, std::fabs(double(*it)) / h);
    const openvdb::Coord o = leaf.origin();
    const openvdb::Vec3d lo(o.x(), o.y(), o.z()), hi = lo + openvdb::Vec3d(Leaf::DIM - 1);
    thread_local std::vector<int> cands;
    bvh.gather(lo, hi, r_max * (1 + 1e-5) + 1e-6, cands);

    for (auto it = leaf.beginValueOn(); it; ++it) {
      const float v = *it;
      const openvdb::Coord ijk = it.getCoord();
      const double ub = std::fabs(v) / h * (1 + 1e-5) + 1e-6;
      const double d2 = bvh.nearest2(openvdb::Vec3d(ijk.x(), ijk.y(), ijk.z()), cands, ub * ub);
      const double d = d2 < ub * ub ? std::sqrt(d2) * h : std::fabs(v);
      const bool inside = v < 0;
      const float nv = static_cast<float>(inside ? -d : d);
      if ((inside && -nv >= keep_in) || (!inside && nv >= keep_out)) {
        it.setValue(inside ? -bg_in : bg_out);
        it.setValueOff();
      } else {
        it.setValue(nv);
      }
    }
  });
  openvdb::tools::pruneLevelSet(grid.tree(), bg_out, -bg_in);
}

std::string mesh_name(const TriMesh& mesh) {
  return mesh.source.empty() ? std::string("<mesh in memory>") : mesh.source;
}

// Check the options and the mesh; returns the mesh's surface area, m^2.
double check_inputs(const TriMesh& mesh, const SdfOptions& opt) {
  // Options
  if (!(opt.voxel_m > 0) || !std::isfinite(opt.voxel_m))
    throw std::invalid_argument("distance field: voxel size must be > 0 m (got " +
                                std::to_string(opt.voxel_m) + ")");
  if (!(opt.half_band_voxels >= 2) || !std::isfinite(opt.half_band_voxels))
    throw std::invalid_argument("distance field: half band must be >= 2 voxels (got " +
                                std::to_string(opt.half_band_voxels) + ")");
  if (!(opt.interior_band_voxels >= 0) || !std::isfinite(opt.interior_band_voxels) ||
      (opt.interior_band_voxels > 0 && opt.interior_band_voxels < 2))
    throw std::invalid_argument("distance field: interior band must be 0 (same as the half band) or "
                                ">= 2 voxels (got " + std::to_string(opt.interior_band_voxels) + ")");
  if (opt.shell && (!(opt.thickness_m >= 0) || !std::isfinite(opt.thickness_m)))
    throw std::invalid_argument("distance field: shell thickness must be >= 0 m");

  // Mesh
  const std::string name = mesh_name(mesh);
  if (mesh.vertices.empty() || mesh.triangles.empty())
    throw MeshError(name + ": no triangles to build a distance field from");
  for (const Vec3& p : mesh.vertices)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw MeshError(name + ": vertex with a non-finite coordinate");
  const int nv = static_cast<int>(mesh.vertices.size());
  double area = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k)
      if (tri[k] < 0 || tri[k] >= nv)
        throw MeshError(name + ": triangle " + std::to_string(t) + " has vertex index " +
                        std::to_string(tri[k]) + " outside 0.." + std::to_string(nv - 1));
    const Vec3& a = mesh.vertices[tri[0]];
    area += 0.5 * norm(cross(mesh.vertices[tri[1]] - a, mesh.vertices[tri[2]] - a));
  }

  return area;
}

// The corners of the bounding box of a mesh's vertices, m.
Vec3 mesh_lo(const TriMesh& m) {
  Vec3 lo{INFINITY, INFINITY, INFINITY};
  for (const Vec3& p : m.vertices)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]);
  return lo;
}
Vec3 mesh_hi(const TriMesh& m) {
  Vec3 hi{-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3& p : m.vertices)
    for (int a = 0; a < 3; ++a) hi[a] = std::max(hi[a], p[a]);
  return hi;
}

// Peak bytes of a build over a mesh of surface `area_m2` and bounding box [lo, hi] (m)
// (DistanceField::estimate_build_bytes).
double build_bytes(double area_m2, const Vec3& lo, const Vec3& hi, const SdfOptions& opt) {
  const double h = opt.voxel_m;
  // The band's voxel layers (both sides), one voxel more each side with exact distances; the band is
  // rounded out to whole 8^3 leaves, on average half a leaf (4 layers) more on each side
  const double layers = opt.half_band_voxels + (opt.shell ? opt.half_band_voxels : interior_voxels(opt)) +
                        (opt.exact_distances ? 2 : 0) + FloatTree::LeafNodeType::DIM;
  const double voxels = area_m2 / (h * h) * layers;
  // The internal nodes above the leaves (OpenVDB's 5-4-3 tree: 128^3 and 4096^3 voxels each, ~33 KiB
  // and ~270 KiB): those the band's bounding box spans, at most about two per node-sized patch of
  // surface (a surface crosses a grid of cubes obliquely) plus eight (a small mesh across node corners)
  const double band = (opt.half_band_voxels + 1) * h;
  auto nodes = [&](double edge_voxels) {
    double span = 1;
    for (int a = 0; a < 3; ++a)
      span *= std::floor((hi[a] + band) / (edge_voxels * h)) - std::floor((lo[a] - band) / (edge_voxels * h)) + 1;
    return std::min(span, 2 * area_m2 / (edge_voxels * h * edge_voxels * h) + 8);
  };
  using Lower = FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
  using Upper = FloatTree::RootNodeType::ChildNodeType;
  const double tree = voxels * double(sizeof(FloatTree::LeafNodeType)) / FloatTree::LeafNodeType::SIZE +
                      nodes(Lower::DIM) * double(sizeof(Lower)) + nodes(Upper::DIM) * double(sizeof(Upper));
  // During the build OpenVDB's int32 index grid of the same topology (same node sizes) stands beside
  // the distance grid
  return 2 * tree;
}

// Refuse a field whose build would not fit in the memory this machine has now (MemAvailable).
void check_size(const TriMesh& mesh, double area, const SdfOptions& opt) {
  const double need = build_bytes(area, mesh_lo(mesh), mesh_hi(mesh), opt);
  const double have = available_memory_bytes();
  if (have > 0 && need > have)
    throw std::invalid_argument("distance field of " + mesh_name(mesh) + ": about " + format_bytes(need) +
                                " at voxel " + fmt_length(opt.voxel_m) + " (band " + fmt("%.3g", opt.half_band_voxels) +
                                " voxels), more than the " + format_bytes(have) +
                                " of memory available; take a coarser voxel or a thinner band");
}

// OpenVDB's transforms refuse voxel sizes whose cube is near 0 ("Non-zero scale values required",
// below about 1e-5 m): it builds in a unit 2^k times larger, and the values are scaled back by 2^-k,
// which is exact in binary floating point (every OpenVDB operation of the build scales with the unit).
int unit_exponent(double voxel_m) {
  constexpr double kMinTransformVoxel = 1e-3;
  int k = 0;
  while (std::ldexp(voxel_m, k) < kMinTransformVoxel) ++k;
  return k;
}

// Polls the interrupt flag for OpenVDB (thread-safe: an atomic load).
struct FieldInterrupter : openvdb::util::NullInterrupter {
  bool wasInterrupted(int = -1) override { return interrupt_requested(); }
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::atomic<std::uint64_t> g_next_field_id{1};

}  // namespace

// ---- Implementation object -----------------------------------------------------------------------

struct DistanceField::Impl {
  FloatGrid::Ptr grid;
  SdfOptions opt;
  double h = 0, inv_h = 0;
  double build_s = 0;
  std::uint64_t id = g_next_field_id.fetch_add(1);

  // This thread's accessor for this field: a small per-thread table of (field id, accessor).
  const ConstAccessor& accessor() const;
  // Trilinear value and index-space gradient at index-space point (x, y, z); false when any of the
  // eight stencil voxels is inactive (outside the band); `clamped` then gets the nearest voxel's value.
  // With `cell`: the 8 values from it when (x, y, z) lies in its cell, and the cell read left in it.
  bool interpolate(const ConstAccessor& acc, double x, double y, double z, double& value, double g[3],
                   double& clamped, SdfCell* cell = nullptr) const;
  bool sample(const Vec3& p_body, double& phi_m, Vec3& normal, SdfCell* cell) const;
  void finish_setup(const SdfOptions& o) {
    opt = o;
    h = o.voxel_m;
    inv_h = 1.0 / o.voxel_m;
  }
};

namespace {
constexpr int kSlots = 8;
struct AccessorCache {
  std::array<std::uint64_t, kSlots> id{};                // 0: empty slot
  std::array<std::optional<ConstAccessor>, kSlots> acc;
  int last = 0, next = 0;
};
thread_local AccessorCache t_accessors;
}  // namespace

const ConstAccessor& DistanceField::Impl::accessor() const {
  AccessorCache& c = t_accessors;
  // Hit on the field this thread used last
  if (c.id[c.last] == id) return *c.acc[c.last];
  for (int i = 0; i < kSlots; ++i)
    if (c.id[i] == id) {
      c.last = i;
      return *c.acc[i];
    }
  // Miss: take the next slot round-robin (more than kSlots fields per thread only costs rebuilding)
  const int i = c.next;
  c.next = (c.next + 1) % kSlots;
  c.acc[i].emplace(grid->constTree());
  c.id[i] = id;
  c.last = i;
  return *c.acc[i];
}

bool DistanceField::Impl::interpolate(const ConstAccessor& acc, double x, double y, double z,
                                      double& value, double g[3], double& clamped, SdfCell* cell) const {
  // Cell and position in it (voxel centres at integer index coordinates)
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  constexpr double kMaxIndex = 1e9;  // beyond the int32 index space: certainly outside the band
  if (!(std::fabs(fx) < kMaxIndex && std::fabs(fy) < kMaxIndex && std::fabs(fz) < kMaxIndex)) {
    clamped = grid->background();
    return false;
  }
  const openvdb::Coord ijk(static_cast<int>(fx), static_cast<int>(fy), static_cast<int>(fz));
  const double u = x - fx, v = y - fy, w = z - fz;

  // Eight stencil values, all of them active (as BoxSampler::probeValues, but "all", not "any"). Fast
  // path: the whole 2x2x2 cell inside one 8^3 leaf (7/8 of the cells per axis), read from its buffer
  float c[2][2][2];
  bool all_on = true;
  using Leaf = FloatTree::LeafNodeType;
  const bool one_leaf = (ijk.x() & 7) != 7 && (ijk.y() & 7) != 7 && (ijk.z() & 7) != 7;
  const bool cached = cell && cell->valid && cell->i == ijk.x() && cell->j == ijk.y() && cell->k == ijk.z();
  const Leaf* leaf = cached ? nullptr : acc.probeConstLeaf(ijk);
  if (cached) {
    std::memcpy(c, cell->c, sizeof c);  // the caller's copy of this cell (all active)
  } else if (one_leaf && !leaf) {
    // The cell lies in one 8^3 block that has no leaf: a tile (or the background) covers all eight
    // voxels with one value and one state. Outside the band (the common case for a granule far from
    // the wall) this is the answer with a single probe instead of eight tree walks.
    float t = 0;
    if (!acc.probeValue(ijk, t)) {
      clamped = t;  // the value of every voxel of the cell, the one lround() picks included
      return false;
    }
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = t;  // an active tile: eight equal values
  } else if (one_leaf) {
    const openvdb::Index o = Leaf::coordToOffset(ijk);
    const auto& mask = leaf->getValueMask();
    const float* data = leaf->buffer().data();
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const openvdb::Index n = o + (i << 6) + (j << 3) + k;  // Leaf::coordToOffset layout: x*64 + y*8 + z
          c[i][j][k] = data[n];
          all_on &= mask.isOn(n);
        }
  } else {
    // The cell straddles two, four or eight leaves (1 - (7/8)^3 = 33 % of the cells): look each leaf
    // up once and read its buffer, instead of a tree walk per voxel through the accessor, whose
    // one-leaf cache misses at every other voxel here. A corner in a block without a leaf reads the
    // tile through the accessor as before.
    openvdb::Coord origin[8];
    const Leaf* leaves[8];
    int nl = 0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const openvdb::Coord q = ijk.offsetBy(i, j, k);
          const openvdb::Coord qo(q.x() & ~7, q.y() & ~7, q.z() & ~7);
          const Leaf* lf = nullptr;
          int m = 0;
          while (m < nl && origin[m] != qo) ++m;
          if (m < nl) lf = leaves[m];
          else lf = leaves[nl] = (q == ijk ? leaf : acc.probeConstLeaf(q)), origin[nl++] = qo;
          if (lf) {
            const openvdb::Index n = Leaf::coordToOffset(q);
            c[i][j][k] = lf->buffer().data()[n];
            all_on &= lf->getValueMask().isOn(n);
          } else {
            all_on &= acc.probeValue(q, c[i][j][k]);
          }
        }
  }
  if (!all_on) {
    clamped = acc.getValue(openvdb::Coord(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)),
                                          static_cast<int>(std::lround(z))));
    return false;
  }
  if (cell && !cached) {
    cell->i = ijk.x(), cell->j = ijk.y(), cell->k = ijk.z();
    cell->valid = 1;
    static_assert(sizeof cell->c == sizeof c, "8 floats");
    std::memcpy(cell->c, c, sizeof c);
  }

  // Trilinear value (BoxSampler::trilinearInterpolation) and its exact derivative in index units
  const double c00 = c[0][0][0] + (c[0][0][1] - c[0][0][0]) * w;
  const double c01 = c[0][1][0] + (c[0][1][1] - c[0][1][0]) * w;
  const double c10 = c[1][0][0] + (c[1][0][1] - c[1][0][0]) * w;
  const double c11 = c[1][1][0] + (c[1][1][1] - c[1][1][0]) * w;
  const double c0 = c00 + (c01 - c00) * v;
  const double c1 = c10 + (c11 - c10) * v;
  value = c0 + (c1 - c0) * u;
  g[0] = c1 - c0;
  g[1] = (c01 - c00) * (1 - u) + (c11 - c10) * u;
  const double dz00 = c[0][0][1] - c[0][0][0], dz01 = c[0][1][1] - c[0][1][0];
  const double dz10 = c[1][0][1] - c[1][0][0], dz11 = c[1][1][1] - c[1][1][0];
  g[2] = (dz00 + (dz01 - dz00) * v) * (1 - u) + (dz10 + (dz11 - dz10) * v) * u;
  return true;
}

// ---- Construction --------------------------------------------------------------------------------

DistanceField::DistanceField() : impl_(std::make_unique<Impl>()) {}
DistanceField::~DistanceField() = default;
DistanceField::DistanceField(DistanceField&&) noexcept = default;
DistanceField& DistanceField::operator=(DistanceField&&) noexcept = default;

DistanceField::DistanceField(const TriMesh& mesh, const SdfOptions& opt) : impl_(std::make_unique<Impl>()) {
  init_openvdb();
  const double area = check_inputs(mesh, opt);
  check_size(mesh, area, opt);
  const auto t0 = std::chrono::steady_clock::now();
  impl_->finish_setup(opt);
  const std::string doing = "building the distance field of " + mesh_name(mesh);
  try {
    build(mesh, opt);
  } catch (const std::bad_alloc&) {
    impl_->grid.reset();
    throw MeshError(mesh_name(mesh) + ": out of memory building the distance field at voxel " + fmt_length(opt.voxel_m) +
                    " (estimated " + format_bytes(build_bytes(area, mesh_lo(mesh), mesh_hi(mesh), opt)) + "); take a coarser voxel or a thinner band");
  }
  throw_if_interrupted(doing.c_str());
  impl_->build_s = seconds_since(t0);
}

void DistanceField::build(const TriMesh& mesh, const SdfOptions& opt) {
  const std::string doing = "building the distance field of " + mesh_name(mesh);
  // Voxelise: distances to nearby triangles in the band, sign by flood fill from outside
  const int k = unit_exponent(opt.voxel_m);
  const openvdb::math::Transform::Ptr xform =
      openvdb::math::Transform::createLinearTransform(std::ldexp(opt.voxel_m, k));
  const MeshAdapter adapter{&mesh, 1.0 / opt.voxel_m};
  // With exact distances the band is built one voxel wider: OpenVDB's overestimates must not push
  // voxels that belong to the band out of it before they are corrected
  const float margin = opt.exact_distances ? 1.0f : 0.0f;
  const float ex_band = static_cast<float>(opt.half_band_voxels) + margin;
  const float in_band = static_cast<float>(interior_voxels(opt)) + (opt.shell ? 0.0f : margin);
  int flags = opt.shell ? openvdb::tools::UNSIGNED_DISTANCE_FIELD : 0;
  if (!opt.renormalize) flags |= openvdb::tools::DISABLE_RENORMALIZATION;
  BuildProgress voxelising(opt, "voxelising");
  ProgressInterrupter interrupter(voxelising);
  voxelising.report(0);
  impl_->grid = openvdb::tools::meshToVolume<FloatGrid>(interrupter, adapter, *xform, ex_band, in_band, flags);
  throw_if_interrupted(doing.c_str());
  voxelising.report(1);
  impl_->grid->setName(kGridName);
  if (k > 0) {
    // Values in the unit 2^k voxel... back to metres, exactly (a power of two)
    const float back = std::ldexp(1.0f, -k);
    FloatTree& tree = impl_->grid->tree();
    openvdb::tree::LeafManager<FloatTree>(tree).foreach([&](FloatTree::LeafNodeType& leaf, std::size_t) {
      for (openvdb::Index i = 0; i < FloatTree::LeafNodeType::SIZE; ++i) leaf.setValueOnly(i, leaf.getValue(i) * back);
    });
    auto tile = tree.beginValueAll();
    tile.setMaxDepth(FloatTree::ValueAllIter::LEAF_DEPTH - 1);  // tiles only, the voxels are done
    for (; tile; ++tile) tile.setValue(*tile * back);
    tree.root().setBackground(tree.background() * back, /*updateChildNodes=*/false);
  }
  if (opt.exact_distances) {
    const double h = opt.voxel_m;
    const float bg_out = static_cast<float>(ex_band * h);
    const float bg_in = static_cast<float>((opt.shell ? ex_band : in_band) * h);
    const float keep_out = static_cast<float>(opt.half_band_voxels * h);
    const float keep_in = static_cast<float>((opt.shell ? opt.half_band_voxels : interior_voxels(opt)) * h);
    BuildProgress exact(opt, "exact distances");
    exact_correction(*impl_->grid, mesh, h, keep_out, keep_in, bg_out, bg_in, exact);
    throw_if_interrupted(doing.c_str());
  }

  // A closed mesh must have an inside; none means the mesh is open (or smaller than a voxel)
  if (!opt.shell) {
    bool any_inside = false;
    for (auto it = impl_->grid->constTree().cbeginValueOn(); it && !any_inside; ++it) any_inside = *it < 0;
    if (!any_inside)
      throw MeshError(mesh_name(mesh) + ": the distance field has no inside (mesh not closed, or thinner "
                      "than a voxel of " + fmt_length(opt.voxel_m) + "); build it as a shell");
  }
}

double DistanceField::estimate_build_bytes(const TriMesh& mesh, const SdfOptions& opt) {
  const double area = check_inputs(mesh, opt);
  return build_bytes(area, mesh_lo(mesh), mesh_hi(mesh), opt);
}

double half_band_voxels_for(double voxel_m, double r_max_m, double range_m, double shell_thickness_m) {
  if (!(voxel_m > 0)) throw std::invalid_argument("half_band_voxels_for: voxel size must be > 0");
  const double reach = r_max_m + range_m + 0.5 * shell_thickness_m;
  return std::max(3.0, std::ceil(reach / voxel_m) + 2.0);
}

// ---- Cache ---------------------------------------------------------------------------------------

std::string DistanceField::cache_file_name(const TriMesh& mesh, const SdfOptions& opt) {
  return "sdf_" + hex16(cache_key(mesh, opt)) + ".vdb";
}

std::shared_ptr<const DistanceField> DistanceField::build_or_load(const TriMesh& mesh, const SdfOptions& opt,
                                                                  const std::string& cache_dir,
                                                                  bool* from_cache, std::string* warning) {
  namespace fs = std::filesystem;
  init_openvdb();
  if (from_cache) *from_cache = false;
  auto warn = [&](const std::string& msg) {
    if (warning) {
      if (!warning->empty()) *warning += '\n';
      *warning += msg;
    } else {
      std::cerr << "tiledem: warning: " << msg << '\n';
    }
  };
  if (cache_dir.empty()) return std::make_shared<const DistanceField>(mesh, opt);
  check_inputs(mesh, opt);

  const std::string key = hex16(cache_key(mesh, opt));
  const fs::path file = fs::path(cache_dir) / ("sdf_" + key + ".vdb");

  // Read the cached field, if any, and check that it is the one we want
  std::error_code ec;
  if (fs::exists(file, ec)) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      openvdb::io::File in(file.string());
      in.open(/*delayLoad=*/false);  // read everything now: no mapped file left behind for lazy loads
      openvdb::GridBase::Ptr base = in.readGrid(kGridName);
      in.close();
      FloatGrid::Ptr grid = openvdb::GridBase::grid<FloatGrid>(base);
      if (!grid) throw std::runtime_error("grid '" + std::string(kGridName) + "' is not a float grid");
      const auto stored_key = grid->metaValue<std::string>("tiledem_key");
      if (stored_key != key) throw std::runtime_error("stored key " + stored_key + " != " + key);
      const auto stored_sum = grid->metaValue<std::string>("tiledem_checksum");
      if (stored_sum != hex16(tree_checksum(grid->constTree())))
        throw std::runtime_error("voxel data checksum mismatch");
      // The transform's voxel: the build unit's (2^k voxel_m), or voxel_m for files written before it
      const double h = grid->voxelSize()[0], hk = std::ldexp(opt.voxel_m, unit_exponent(opt.voxel_m));
      if (std::fabs(h - opt.voxel_m) > 1e-12 * opt.voxel_m && std::fabs(h - hk) > 1e-12 * hk)
        throw std::runtime_error("voxel size differs");
      std::shared_ptr<DistanceField> f(new DistanceField());
      f->impl_->grid = grid;
      f->impl_->finish_setup(opt);
      f->impl_->build_s = seconds_since(t0);
      if (from_cache) *from_cache = true;
      return f;
    } catch (const std::exception& e) {
      warn("distance-field cache " + file.string() + " is unreadable (" + e.what() + "); rebuilding it");
    }
  }

  // Build, then write atomically: a unique temporary file in the same directory, renamed over
  auto field = std::make_shared<DistanceField>(mesh, opt);
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = fs::path(file.string() + ".tmp." + std::to_string(::getpid()) + "." +
                                std::to_string(counter.fetch_add(1)));
  try {
    fs::create_directories(cache_dir);
    FloatGrid::Ptr grid = field->impl_->grid;  // metadata only; the voxel data are unchanged
    grid->insertMeta("tiledem_key", openvdb::StringMetadata(key));
    grid->insertMeta("tiledem_checksum", openvdb::StringMetadata(hex16(tree_checksum(grid->constTree()))));
    grid->insertMeta("tiledem_mesh", openvdb::StringMetadata(mesh_name(mesh)));
    {
      openvdb::io::File out(tmp.string());
      openvdb::GridCPtrVec grids{grid};
      out.write(grids);
      out.close();
    }
    fs::rename(tmp, file);
  } catch (const std::exception& e) {
    fs::remove(tmp, ec);
    warn("could not write distance-field cache " + file.string() + ": " + e.what());
  }
  return field;
}

// ---- Sampling ------------------------------------------------------------------------------------

bool DistanceField::sample(const Vec3& p_body, double& phi_m, Vec3& normal) const {
  return impl_->sample(p_body, phi_m, normal, nullptr);
}

bool DistanceField::sample(const Vec3& p_body, double& phi_m, Vec3& normal, SdfCell& cell) const {
  return impl_->sample(p_body, phi_m, normal, &cell);
}

bool DistanceField::Impl::sample(const Vec3& p_body, double& phi_m, Vec3& normal, SdfCell* cell) const {
  const Impl& im = *this;
  const ConstAccessor& acc = im.accessor();
  const double x = p_body.x * im.inv_h, y = p_body.y * im.inv_h, z = p_body.z * im.inv_h;

  // Value and gradient of the trilinear interpolant
  double value, g[3], clamped = 0;
  if (!im.interpolate(acc, x, y, z, value, g, clamped, cell)) {
    phi_m = clamped;
    normal = Vec3{};
    return false;
  }
  phi_m = value;
  // Index-space gradient of a world-space distance: divide by h for a dimensionless slope
  Vec3 grad{g[0] * im.inv_h, g[1] * im.inv_h, g[2] * im.inv_h};
  double len = norm(grad);

  // On a ridge of the field (a cell straddling a medial surface): central difference over +-1 voxel
  if (len < kRidgeGradient) {
    double vp, vm, gd[3], cl;
    Vec3 cd;
    bool ok = true;
    for (int a = 0; a < 3 && ok; ++a) {
      const double dx = a == 0, dy = a == 1, dz = a == 2;
      ok = im.interpolate(acc, x + dx, y + dy, z + dz, vp, gd, cl) &&
           im.interpolate(acc, x - dx, y - dy, z - dz, vm, gd, cl);
      cd[a] = 0.5 * (vp - vm) * im.inv_h;
    }
    const double cd_len = ok ? norm(cd) : 0.0;
    if (cd_len > kNoGradient) {
      grad = cd;
      len = cd_len;
    }
  }
  if (len <= kNoGradient) {
    normal = Vec3{};
    return false;
  }
  normal = grad / len;
  return true;
}

// ---- Properties ----------------------------------------------------------------------------------

double DistanceField::voxel_size() const { return impl_->h; }
// The 8 voxels of a sample's cell lie within sqrt(3) voxels of the point (distance is 1-Lipschitz).
constexpr double kStencilReach = 1.7320508075688772;
double DistanceField::half_band_m() const { return (impl_->opt.half_band_voxels - kStencilReach) * impl_->h; }
double DistanceField::interior_band_m() const {
  return impl_->opt.shell ? 0.0 : (interior_voxels(impl_->opt) - kStencilReach) * impl_->h;
}
bool DistanceField::shell() const { return impl_->opt.shell; }
double DistanceField::thickness_m() const { return impl_->opt.shell ? impl_->opt.thickness_m : 0.0; }
const SdfOptions& DistanceField::options() const { return impl_->opt; }
std::uint64_t DistanceField::active_voxels() const { return impl_->grid->activeVoxelCount(); }
std::uint64_t DistanceField::memory_bytes() const { return impl_->grid->memUsage(); }
double DistanceField::build_seconds() const { return impl_->build_s; }

void DistanceField::bounds(Vec3& lo_m, Vec3& hi_m) const {
  const openvdb::CoordBBox b = impl_->grid->evalActiveVoxelBoundingBox();
  if (b.empty()) {
    lo_m = Vec3{1, 1, 1};
    hi_m = Vec3{-1, -1, -1};
    return;
  }
  const double h = impl_->h;
  lo_m = Vec3{b.min().x() * h, b.min().y() * h, b.min().z() * h};
  hi_m = Vec3{b.max().x() * h, b.max().y() * h, b.max().z() * h};
}

// ---- Dense fields as OpenVDB grids ----------------------------------------------------------------

void write_dense_vdb(const std::string& path, int nx, int ny, int nz, const Vec3& origin_m, const Vec3& spacing_m,
                     const std::vector<std::pair<std::string, const std::vector<double>*>>& fields) {
  init_openvdb();
  const std::size_t n = static_cast<std::size_t>(nx) * ny * nz;
  // Index (i, j, k) -> world: scale by the spacing, then translate to the first cell centre
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.preScale(openvdb::Vec3d(spacing_m.x, spacing_m.y, spacing_m.z));
  m.postTranslate(openvdb::Vec3d(origin_m.x + 0.5 * spacing_m.x, origin_m.y + 0.5 * spacing_m.y, origin_m.z + 0.5 * spacing_m.z));
  const openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(m);
  openvdb::GridPtrVec grids;
  for (const auto& [name, values] : fields) {
    if (!values || values->size() != n)
      throw std::invalid_argument("write_dense_vdb '" + path + "': field `" + name + "` has " +
                                  std::to_string(values ? values->size() : 0) + " values for " + std::to_string(n) + " cells");
    FloatGrid::Ptr g = FloatGrid::create(0.0f);
    g->setName(name);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    g->setTransform(xform->copy());
    auto acc = g->getAccessor();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const double v = (*values)[(static_cast<std::size_t>(k) * ny + j) * nx + i];
          if (v != 0) acc.setValue(openvdb::Coord(i, j, k), static_cast<float>(v));
        }
    grids.push_back(g);
  }
  try {
    openvdb::io::File out(path);
    out.write(grids);
    out.close();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write the OpenVDB file '" + path + "': " + e.what());
  }
}

std::vector<double> read_dense_vdb(const std::string& path, const std::string& name, int nx, int ny, int nz) {
  init_openvdb();
  FloatGrid::Ptr g;
  try {
    openvdb::io::File in(path);
    in.open(/*delayLoad=*/false);
    if (!in.hasGrid(name)) throw std::runtime_error("no grid `" + name + "`");
    g = openvdb::GridBase::grid<FloatGrid>(in.readGrid(name));
    in.close();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read the OpenVDB file '" + path + "': " + e.what());
  }
  if (!g) throw std::runtime_error("'" + path + "': grid `" + name + "` is not a float grid");
  std::vector<double> v(static_cast<std::size_t>(nx) * ny * nz);
  auto acc = g->getConstAccessor();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) v[(static_cast<std::size_t>(k) * ny + j) * nx + i] = acc.getValue(openvdb::Coord(i, j, k));
  return v;
}

}  // namespace tiledem
