// Engine::save / Engine::load: binary state for checkpoints and cached benchmark beds.
#include <cmath>
#include <cstring>
#include <string>
#include <istream>
#include <ostream>

#include "binary_io.h"
#include "engine.h"

namespace tiledem {

namespace {

const char kMagic[16] = "TILEDEM-STATE-1";

using binary::put;
using binary::put_vec;
template <class T>
void get(std::istream& i, T& v) { binary::get(i, v, "state file"); }
template <class T>
void get_vec(std::istream& i, std::vector<T>& v) { binary::get_vec(i, v, "state file"); }

// A field of the state file that fails validation: the message names it.
[[noreturn]] void bad(const std::string& field, const std::string& what) {
  throw std::runtime_error("state field `" + field + "` is invalid: " + what);
}

// A CSR offset array `row` over `m` rows into `len` entries: row[0] = 0, non-decreasing, row[m] = len.
void check_csr(const std::vector<std::int32_t>& row, std::size_t m, std::size_t len, const std::string& field) {
  if (row.size() != m + 1) bad(field, std::to_string(row.size()) + " offsets for " + std::to_string(m) + " granules");
  if (row[0] != 0) bad(field, "the first offset is " + std::to_string(row[0]) + ", not 0");
  for (std::size_t k = 0; k < m; ++k)
    if (row[k + 1] < row[k])
      bad(field, "offset " + std::to_string(k + 1) + " (" + std::to_string(row[k + 1]) + ") is below the one before it");
  if (static_cast<std::size_t>(row[m]) != len)
    bad(field, "the last offset is " + std::to_string(row[m]) + " but there are " + std::to_string(len) + " entries");
}

}  // namespace

void Engine::save(std::ostream& o) const {
  o.write(kMagic, sizeof kMagic);
  put(o, (std::int32_t)model_.material_count());
  put(o, (std::int32_t)model_.history_size());
  put(o, (std::int32_t)walls_.size());
  put(o, time_); put(o, steps_); put(o, removed_); put(o, next_id_); put(o, s_.dt);
  put(o, (char)dirty_);
  // Granules
  put_vec(o, p_.x); put_vec(o, p_.v); put_vec(o, p_.w); put_vec(o, p_.f); put_vec(o, p_.t);
  put_vec(o, p_.radius); put_vec(o, p_.inv_mass); put_vec(o, p_.inv_inertia);
  put_vec(o, p_.material); put_vec(o, p_.size_class); put_vec(o, p_.id); put_vec(o, p_.coordination);
  put_vec(o, p_.wall_contacts);
  // Neighbour list with histories
  put_vec(o, nl_.row); put_vec(o, nl_.nbr); put_vec(o, nl_.hist); put_vec(o, nl_.slab);
  put(o, nl_.hist_size); put(o, nl_.builds); put(o, nl_.cell_edge);
  put_vec(o, x_build_); put_vec(o, wall_build_); put_vec(o, wall_row_); put_vec(o, wall_cand_);
  // Granule-wall contacts
  put(o, (std::uint64_t)wc_prev_.size());
  for (const auto& c : wc_prev_) {
    put_vec(o, c.granule); put_vec(o, c.wall); put_vec(o, c.hist);
  }
  // Walls
  for (const auto& w : walls_) {
    w->save_state(o);  // pose, load, motion
  }
  put(o, touching_);
  if (!o) throw std::runtime_error("could not write the state");
}

void Engine::load(std::istream& i) {
  char magic[16];
  i.read(magic, sizeof magic);
  if (!i || std::memcmp(magic, kMagic, sizeof kMagic) != 0) throw std::runtime_error("not a tiledem state file");
  std::int32_t nm, hs, nw;
  get(i, nm); get(i, hs); get(i, nw);
  if (nm != model_.material_count() || hs != model_.history_size() || nw != (std::int32_t)walls_.size())
    throw std::runtime_error("state file was written by a different case (materials " + std::to_string(nm) +
                             ", history " + std::to_string(hs) + ", walls " + std::to_string(nw) + ")");
  char dirty;
  get(i, time_); get(i, steps_); get(i, removed_); get(i, next_id_); get(i, s_.dt);
  get(i, dirty);
  dirty_ = dirty != 0;
  get_vec(i, p_.x); get_vec(i, p_.v); get_vec(i, p_.w); get_vec(i, p_.f); get_vec(i, p_.t);
  get_vec(i, p_.radius); get_vec(i, p_.inv_mass); get_vec(i, p_.inv_inertia);
  get_vec(i, p_.material); get_vec(i, p_.size_class); get_vec(i, p_.id); get_vec(i, p_.coordination);
  get_vec(i, p_.wall_contacts);
  get_vec(i, nl_.row); get_vec(i, nl_.nbr); get_vec(i, nl_.hist); get_vec(i, nl_.slab);
  get(i, nl_.hist_size); get(i, nl_.builds); get(i, nl_.cell_edge);
  get_vec(i, x_build_); get_vec(i, wall_build_); get_vec(i, wall_row_); get_vec(i, wall_cand_);
  update_build_box();
  wall_memo_stale_ = true;  // the memos are not saved: the first step samples every candidate
  std::uint64_t nc;
  get(i, nc);
  if (nc > (1ull << 32)) bad("wall_contacts", std::to_string(nc) + " chunks");
  // One chunk at a time, so that a corrupt count in a short file ends in "truncated", not in an allocation
  wc_prev_.clear();
  for (std::uint64_t k = 0; k < nc; ++k) {
    auto& c = wc_prev_.emplace_back();
    get_vec(i, c.granule); get_vec(i, c.wall); get_vec(i, c.hist);
  }
  wc_cur_.assign(wc_prev_.size(), {});
  for (auto& w : walls_) {
    w->load_state(i);
  }
  get(i, touching_);
  // Every index and count, so that a corrupt file is refused here rather than read out of range later
  using std::to_string;
  const std::size_t n = p_.x.size();
  const std::int32_t n_mat = model_.material_count();
  const std::size_t n_wall = walls_.size();
  auto same_size = [&](std::size_t size, const char* field) {
    if (size != n) bad(field, to_string(size) + " entries for " + to_string(n) + " granules");
  };
  same_size(p_.v.size(), "v"); same_size(p_.w.size(), "w"); same_size(p_.f.size(), "f"); same_size(p_.t.size(), "t");
  same_size(p_.radius.size(), "radius"); same_size(p_.inv_mass.size(), "inv_mass");
  same_size(p_.inv_inertia.size(), "inv_inertia"); same_size(p_.material.size(), "material");
  same_size(p_.size_class.size(), "size_class"); same_size(p_.id.size(), "id");
  same_size(p_.coordination.size(), "coordination"); same_size(p_.wall_contacts.size(), "wall_contacts");
  for (std::size_t k = 0; k < n; ++k) {
    const std::string g = " of granule " + to_string(k);
    if (p_.material[k] < 0 || p_.material[k] >= n_mat)
      bad("material", "material index " + to_string(p_.material[k]) + g + " (the case has " + to_string(n_mat) + ")");
    if (!(p_.radius[k] > 0) || !std::isfinite(p_.radius[k])) bad("radius", "radius " + to_string(p_.radius[k]) + " m" + g);
    if (!(p_.inv_mass[k] >= 0) || !std::isfinite(p_.inv_mass[k]))
      bad("inv_mass", "inverse mass " + to_string(p_.inv_mass[k]) + " 1/kg" + g);
    if (!(p_.inv_inertia[k] >= 0) || !std::isfinite(p_.inv_inertia[k]))
      bad("inv_inertia", "inverse moment of inertia " + to_string(p_.inv_inertia[k]) + " 1/(kg m^2)" + g);
    if (p_.size_class[k] < 0) bad("size_class", "size class " + to_string(p_.size_class[k]) + g);
  }
  // The neighbour list: after insertions (dirty) it may cover fewer granules; the next step rebuilds it
  if (!nl_.row.empty() || !dirty_) {
    const std::size_t m = nl_.row.empty() ? 0 : nl_.row.size() - 1;
    if (dirty_ ? m > n : m != n) bad("row", "the neighbour list covers " + to_string(m) + " of " + to_string(n) + " granules");
    check_csr(nl_.row, m, nl_.nbr.size(), "row");
    if (nl_.hist_size != model_.history_size())
      bad("hist_size", to_string(nl_.hist_size) + " doubles per pair, the contact law keeps " + to_string(model_.history_size()));
    if (nl_.hist.size() != nl_.nbr.size() * static_cast<std::size_t>(nl_.hist_size))
      bad("hist", to_string(nl_.hist.size()) + " history values for " + to_string(nl_.nbr.size()) + " pairs");
    // Slabs: granule ranges [slab[s], slab[s+1]) covering 0..m; a pair's j lies in i's slab or the next
    if (!nl_.slab.empty() || !dirty_) {
      if (nl_.slab.size() < 2 || nl_.slab.front() != 0 || static_cast<std::size_t>(nl_.slab.back()) != m)
        bad("slab", to_string(nl_.slab.size()) + " entries do not span granules 0.." + to_string(m));
      for (std::size_t s = 0; s + 1 < nl_.slab.size(); ++s)
        if (nl_.slab[s + 1] < nl_.slab[s]) bad("slab", "entry " + to_string(s + 1) + " is below the one before it");
    }
    const std::size_t ns = nl_.slab.size() >= 2 ? nl_.slab.size() - 1 : 0;
    std::size_t s = 0;
    for (std::size_t g = 0; g < m; ++g) {
      while (ns && s + 1 < ns && static_cast<std::size_t>(nl_.slab[s + 1]) <= g) ++s;
      const std::size_t limit = ns ? static_cast<std::size_t>(nl_.slab[std::min(s + 2, ns)]) : m;
      for (std::int32_t k = nl_.row[g]; k < nl_.row[g + 1]; ++k) {
        const std::int32_t j = nl_.nbr[static_cast<std::size_t>(k)];
        if (j <= static_cast<std::int32_t>(g) || static_cast<std::size_t>(j) >= limit)
          bad("nbr", "neighbour index " + to_string(j) + " of granule " + to_string(g) + " (entry " + to_string(k) +
                         "; it must lie after the granule, in its slab or the next, below " + to_string(limit) + ")");
      }
    }
  }
  if (!x_build_.empty() && x_build_.size() != n) bad("x_build", to_string(x_build_.size()) + " positions for " + to_string(n) + " granules");
  if (wall_build_.size() > n_wall) bad("wall_build", to_string(wall_build_.size()) + " wall poses for " + to_string(n_wall) + " walls");
  if (!wall_row_.empty() || !dirty_) {
    check_csr(wall_row_, wall_row_.empty() ? 0 : wall_row_.size() - 1, wall_cand_.size(), "wall_row");
    if (wall_row_.size() - 1 != n && !dirty_) bad("wall_row", to_string(wall_row_.size() - 1) + " rows for " + to_string(n) + " granules");
    if (wall_row_.size() - 1 > n) bad("wall_row", to_string(wall_row_.size() - 1) + " rows for " + to_string(n) + " granules");
    for (std::size_t k = 0; k < wall_cand_.size(); ++k)
      if (wall_cand_[k] < 0 || static_cast<std::size_t>(wall_cand_[k]) >= n_wall)
        bad("wall_cand", "wall index " + to_string(wall_cand_[k]) + " at entry " + to_string(k) + " (the case has " + to_string(n_wall) + " walls)");
  }
  const std::size_t H = static_cast<std::size_t>(model_.history_size());
  for (std::size_t c = 0; c < wc_prev_.size(); ++c) {
    const WallContacts& w = wc_prev_[c];
    const std::string chunk = " in wall-contact chunk " + to_string(c);
    if (w.wall.size() != w.granule.size() || w.hist.size() != w.granule.size() * H)
      bad("wall_contacts", to_string(w.granule.size()) + " granules, " + to_string(w.wall.size()) + " walls and " +
                               to_string(w.hist.size()) + " history values" + chunk);
    for (std::size_t k = 0; k < w.granule.size(); ++k) {
      if (w.granule[k] < 0 || static_cast<std::size_t>(w.granule[k]) >= n)
        bad("wall_contacts.granule", "granule index " + to_string(w.granule[k]) + chunk + " (" + to_string(n) + " granules)");
      if (w.wall[k] < 0 || static_cast<std::size_t>(w.wall[k]) >= n_wall)
        bad("wall_contacts.wall", "wall index " + to_string(w.wall[k]) + chunk + " (" + to_string(n_wall) + " walls)");
    }
  }
  if (!std::isfinite(time_) || time_ < 0) bad("time", to_string(time_) + " s");
  if (!(s_.dt > 0) || !std::isfinite(s_.dt)) bad("dt", to_string(s_.dt) + " s");
  if (steps_ < 0 || removed_ < 0) bad("steps", to_string(steps_) + " steps, " + to_string(removed_) + " removed");
  single_granule_material_ = n ? p_.material[0] : -1;
  for (std::int32_t m : p_.material)
    if (m != single_granule_material_) { single_granule_material_ = -1; break; }
}

}  // namespace tiledem
