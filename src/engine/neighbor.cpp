#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

namespace tiledem {

namespace {

struct Box {
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi{-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
          -std::numeric_limits<double>::max()};
};

Box bounds(const std::vector<Vec3>& x) {
  Box b;
  for (const Vec3& p : x)
    for (int d = 0; d < 3; ++d) {
      b.lo[d] = std::min(b.lo[d], p[d]);
      b.hi[d] = std::max(b.hi[d], p[d]);
    }
  return b;
}

// A dense grid of cubes of edge >= `min_edge` over `box`, at most `max_cells` cells (coarser if needed).
struct Grid {
  Vec3 lo;
  double edge[3];
  int n[3];
  void setup(const Box& box, double min_edge, std::size_t max_cells) {
    lo = box.lo;
    double e = min_edge;
    for (;;) {
      std::size_t total = 1;
      for (int d = 0; d < 3; ++d) {
        double ext = box.hi[d] - box.lo[d];
        n[d] = std::max(1, (int)std::floor(ext / e));
        edge[d] = n[d] > 1 ? ext / n[d] : std::max(ext, e);  // >= e by construction
        total *= (std::size_t)n[d];
      }
      if (total <= max_cells) break;
      e *= 1.25;
    }
  }
  int coord(const Vec3& p, int d) const {
    int c = (int)((p[d] - lo[d]) / edge[d]);
    return std::min(std::max(c, 0), n[d] - 1);
  }
  std::size_t cells() const { return (std::size_t)n[0] * n[1] * n[2]; }
};

}  // namespace

void NeighbourList::remap(const std::vector<std::int64_t>& map) {
  // Compact the stored list after removals; the map keeps order, so j > i still holds.
  std::int64_t n_new = 0;
  for (auto m : map) n_new = std::max(n_new, m + 1);
  std::vector<std::int32_t> r(n_new + 1, 0), nb;
  std::vector<double> h;
  nb.reserve(nbr.size());
  h.reserve(hist.size());
  std::size_t n_old = row.empty() ? 0 : row.size() - 1;
  for (std::size_t i = 0; i < n_old; ++i) {
    if (map[i] < 0) continue;
    for (std::int32_t k = row[i]; k < row[i + 1]; ++k) {
      std::int64_t j = map[nbr[k]];
      if (j < 0) continue;
      nb.push_back((std::int32_t)j);
      h.insert(h.end(), hist.begin() + (std::size_t)k * hist_size, hist.begin() + (std::size_t)(k + 1) * hist_size);
      ++r[map[i] + 1];
    }
  }
  for (std::int64_t i = 0; i < n_new; ++i) r[i + 1] += r[i];
  row.swap(r);
  nbr.swap(nb);
  hist.swap(h);
}

void NeighbourList::sort_granules(Particles& p, double cell, std::vector<std::int32_t>& perm) {
  const std::size_t n = p.size();
  Box b = bounds(p.x);
  // Slab axis: the longest extent of the bed
  int ax = 0;
  for (int d = 1; d < 3; ++d)
    if (b.hi[d] - b.lo[d] > b.hi[ax] - b.lo[ax]) ax = d;
  int ay = (ax + 1) % 3, az = (ax + 2) % 3;
  Grid g;
  g.setup(b, cell, 2 * n + 64);
  cell_edge = g.edge[ax];
  // Counting sort by coarse cell, slab-major
  std::vector<std::int32_t> key(n);
  std::size_t ncell = g.cells();
  std::vector<std::int32_t> count(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.x[i];
    std::int64_t k = ((std::int64_t)g.coord(x, ax) * g.n[ay] + g.coord(x, ay)) * g.n[az] + g.coord(x, az);
    key[i] = (std::int32_t)k;
    ++count[k + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  // Slab boundaries from the cell offsets
  std::size_t per_slab = (std::size_t)g.n[ay] * g.n[az];
  slab.assign(g.n[ax] + 1, 0);
  for (int s = 0; s <= g.n[ax]; ++s) slab[s] = count[(std::size_t)s * per_slab];
  perm.assign(n, 0);
  std::vector<std::int32_t> pos(count.begin(), count.end() - 1);
  for (std::size_t i = 0; i < n; ++i) perm[pos[key[i]]++] = (std::int32_t)i;
  p.permute(perm);
}

void NeighbourList::find_pairs(const Particles& p, double extra, std::vector<std::int32_t>& new_row,
                               std::vector<std::int32_t>& new_nbr) const {
  const std::size_t n = p.size();
  new_row.assign(n + 1, 0);
  new_nbr.clear();
  if (n == 0) return;
  Box b = bounds(p.x);
  // Size levels: level l holds radii in [r_min 2^l, r_min 2^(l+1))
  double rmin = *std::min_element(p.radius.begin(), p.radius.end());
  double rmax = *std::max_element(p.radius.begin(), p.radius.end());
  int nlev = std::max(1, (int)std::floor(std::log2(rmax / rmin) + 1e-9) + 1);
  nlev = std::min(nlev, 8);
  std::vector<std::int8_t> level(n);
  std::vector<double> lev_rmax(nlev, 0.0);
  std::vector<std::size_t> lev_count(nlev, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int l = std::min(nlev - 1, (int)std::floor(std::log2(p.radius[i] / rmin) + 1e-12));
    level[i] = (std::int8_t)l;
    lev_rmax[l] = std::max(lev_rmax[l], p.radius[i]);
    ++lev_count[l];
  }
  // One grid per level; cell edge covers any pair with a granule of that level. Each level keeps its
  // granules' positions and radii in cell order (`pr`), so that the candidate loop reads them in
  // sequence instead of gathering them from the granule arrays.
  struct PosR { double x, y, z, r; };
  std::vector<Grid> grid(nlev);
  std::vector<std::vector<std::int32_t>> start(nlev), items(nlev);
  std::vector<std::vector<PosR>> pr(nlev);
  std::vector<std::int32_t> cell_of(n);
  for (int l = 0; l < nlev; ++l) {
    if (lev_count[l] == 0) continue;
    grid[l].setup(b, 2 * lev_rmax[l] + extra, 4 * lev_count[l] + 64);
    std::size_t nc = grid[l].cells();
    start[l].assign(nc + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (level[i] != l) continue;
      const Vec3& x = p.x[i];
      const Grid& g = grid[l];
      cell_of[i] = (g.coord(x, 0) * g.n[1] + g.coord(x, 1)) * g.n[2] + g.coord(x, 2);
      ++start[l][cell_of[i] + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) start[l][c + 1] += start[l][c];
    items[l].resize(lev_count[l]);
    pr[l].resize(lev_count[l]);
    std::vector<std::int32_t> pos(start[l].begin(), start[l].end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (level[i] == l) {
        const std::int32_t k = pos[cell_of[i]]++;
        items[l][k] = (std::int32_t)i;
        pr[l][k] = {p.x[i].x, p.x[i].y, p.x[i].z, p.radius[i]};
      }
  }

  // Candidate pairs (a < b), gathered per thread, then put in CSR order. Within a granule's own level
  // each pair of cells is searched once: the granule's own cell (partners j > i) and the 13 cells of
  // the half stencil (offsets after (0, 0, 0) in lexicographic order); coarser levels are searched over
  // all 27 cells (a pair of two levels is found from the finer one only). The pairs found are the same
  // as with the full stencil on every level, so the list is the same. A stencil row along z is one
  // range of the cell-ordered arrays and is scanned as one loop: with 2-3 granules per cell, a loop per
  // cell spent as much on its bounds as on the distances (pour bench: the scan 0.23 -> 0.10 s of 3000 steps).
  int nt = omp_get_max_threads();
  std::vector<std::vector<std::uint64_t>> found(nt);
#pragma omp parallel if (n >= 1024)
  {
    auto& out = found[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < (std::int64_t)n; ++i) {
      const Vec3 xi = p.x[i];
      const double ri = p.radius[i];
      // Test the level-l granules k0 .. k1-1 (cell order); after_i: only partners j > i
      auto scan = [&](int l, std::int32_t k0, std::int32_t k1, bool after_i) {
        const PosR* q = pr[l].data();
        const std::int32_t* it = items[l].data();
        for (std::int32_t k = k0; k < k1; ++k) {
          if (after_i && it[k] <= i) continue;
          const double dx = xi.x - q[k].x, dy = xi.y - q[k].y, dz = xi.z - q[k].z;
          const double cut = ri + q[k].r + extra;
          if (dx * dx + dy * dy + dz * dz < cut * cut) {
            const std::int64_t j = it[k];
            std::uint64_t a = std::min<std::int64_t>(i, j), bb = std::max<std::int64_t>(i, j);
            out.push_back((a << 32) | bb);
          }
        }
      };
      // Cells (cx, cy, cz0 .. cz1) are consecutive in a level's cell order, so a row of the stencil is
      // one range of granules: scanned as one (fewer, longer loops than one per cell)
      auto row = [&](int l, const Grid& g, int cx, int cy, int cz0, int cz1) {
        cz0 = std::max(cz0, 0), cz1 = std::min(cz1, g.n[2] - 1);
        if (cx < 0 || cx >= g.n[0] || cy < 0 || cy >= g.n[1] || cz0 > cz1) return;
        const std::size_t c0 = ((std::size_t)cx * g.n[1] + cy) * g.n[2];
        scan(l, start[l][c0 + cz0], start[l][c0 + cz1 + 1], false);
      };
      for (int l = level[i]; l < nlev; ++l) {
        if (lev_count[l] == 0) continue;
        const Grid& g = grid[l];
        const int c[3] = {g.coord(xi, 0), g.coord(xi, 1), g.coord(xi, 2)};
        if (l == level[i]) {
          // The half stencil: the own cell (j > i), then (0, 0, 1), the row (0, 1, -1..1) and the
          // rows (1, -1..1, -1..1): the 13 cells after (0, 0, 0) in lexicographic order
          const std::size_t own = ((std::size_t)c[0] * g.n[1] + c[1]) * g.n[2] + c[2];
          scan(l, start[l][own], start[l][own + 1], true);
          row(l, g, c[0], c[1], c[2] + 1, c[2] + 1);
          row(l, g, c[0], c[1] + 1, c[2] - 1, c[2] + 1);
          for (int dy = -1; dy <= 1; ++dy) row(l, g, c[0] + 1, c[1] + dy, c[2] - 1, c[2] + 1);
          continue;
        }
        for (int dx = -1; dx <= 1; ++dx)
          for (int dy = -1; dy <= 1; ++dy) row(l, g, c[0] + dx, c[1] + dy, c[2] - 1, c[2] + 1);
      }
    }
  }
  std::size_t total = 0;
  for (auto& f : found) {
    total += f.size();
    for (auto v : f) ++new_row[(v >> 32) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) new_row[i + 1] += new_row[i];
  new_nbr.resize(total);
  std::vector<std::int32_t> pos(new_row.begin(), new_row.end() - 1);
  for (auto& f : found)
    for (auto v : f) new_nbr[pos[v >> 32]++] = (std::int32_t)(v & 0xffffffffu);
#pragma omp parallel for schedule(static) if (n >= 1024)
  for (std::int64_t i = 0; i < (std::int64_t)n; ++i) std::sort(new_nbr.begin() + new_row[i], new_nbr.begin() + new_row[i + 1]);
}

void NeighbourList::build(Particles& p, double extra, int hsize, std::vector<std::int32_t>& perm) {
  const std::size_t n = p.size();
  const int H = hsize;
  // Keep the old list (current indices) to carry the contact history over
  old_row_.swap(row);
  old_nbr_.swap(nbr);
  old_hist_.swap(hist);
  // Granules added since the last build were appended (Particles::add) and removals were compacted
  // into the old list (remap), so the old indices 0 .. n_old-1 are still the same granules: carry
  // their histories whenever the old list covers no more granules than there are now.
  bool carry = hist_size == H && H > 0 && !old_row_.empty() && old_row_.size() <= n + 1;
  hist_size = H;

  // Sort granules by coarse cell (slab-major); cell edge >= the largest pair cut-off
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  sort_granules(p, 2 * rmax + extra, perm);
  std::vector<std::int32_t> inv(n);
  for (std::size_t k = 0; k < n; ++k) inv[perm[k]] = (std::int32_t)k;

  find_pairs(p, extra, row, nbr);
  hist.assign(nbr.size() * (std::size_t)H, 0.0);
  ++builds;
  if (carry) carry_history(inv, H);
  // The old list's buffers are kept for the next build to fill (swapped in above): a build into
  // fresh memory paid a page fault per 4 KiB of list and history. The memory counts the list twice
  // anyway (estimate_engine_memory_bytes: the peak, during a build, holds both).
}

void NeighbourList::carry_history(const std::vector<std::int32_t>& inv, int H) {
  const std::size_t n = old_row_.size() - 1;  // granules of the old list (appended ones have none)

  // Active old contacts in new indices, oriented a < b (history negated when the pair flips)
  struct Rec { std::int32_t a, b; std::size_t k; bool flip; };
  // Ordered by (a, b): a counting sort on a (the new rows), then each row's few records by b
  std::vector<Rec> found;
  std::vector<std::int32_t> start(row.size(), 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = old_row_[i]; k < old_row_[i + 1]; ++k) {
      const double* h = &old_hist_[(std::size_t)k * H];
      bool active = false;
      for (int q = 0; q < H; ++q) active |= h[q] != 0.0;
      if (!active) continue;
      std::int32_t a = inv[i], b = inv[old_nbr_[k]];
      found.push_back(a < b ? Rec{a, b, (std::size_t)k, false} : Rec{b, a, (std::size_t)k, true});
      ++start[found.back().a + 1];
    }
  for (std::size_t a = 1; a < start.size(); ++a) start[a] += start[a - 1];
  std::vector<Rec> recs(found.size());
  {
    std::vector<std::int32_t> pos(start.begin(), start.end() - 1);
    for (const Rec& r : found) recs[pos[r.a]++] = r;
  }
  for (std::size_t a = 0; a + 1 < start.size(); ++a)
    std::sort(recs.begin() + start[a], recs.begin() + start[a + 1], [](const Rec& u, const Rec& v) { return u.b < v.b; });
  // Merge with the new rows (both sorted by b)
  std::size_t r = 0;
  while (r < recs.size()) {
    std::int32_t a = recs[r].a;
    std::int32_t k = row[a];
    for (; r < recs.size() && recs[r].a == a; ++r) {
      while (k < row[a + 1] && nbr[k] < recs[r].b) ++k;
      if (k < row[a + 1] && nbr[k] == recs[r].b) {
        const double* h = &old_hist_[recs[r].k * H];
        double s = recs[r].flip ? -1.0 : 1.0;
        for (int q = 0; q < H; ++q) hist[(std::size_t)k * H + q] = s * h[q];
      }
    }
  }
}

std::size_t NeighbourList::memory_bytes() const {
  return (row.capacity() + nbr.capacity() + slab.capacity() + old_row_.capacity() + old_nbr_.capacity()) *
             sizeof(std::int32_t) +
         (hist.capacity() + old_hist_.capacity()) * sizeof(double);
}

}  // namespace tiledem
