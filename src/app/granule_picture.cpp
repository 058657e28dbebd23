#include "granule_picture.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "atomic_file.h"

namespace tiledem {

namespace {

double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }

Rgb from_hex(const std::string& h) {
  auto byte = [&](int k) { return std::stoi(h.substr(1 + 2 * k, 2), nullptr, 16) / 255.0; };
  return {byte(0), byte(1), byte(2)};
}

Rgb lerp(Rgb a, Rgb b, double t) { return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}; }

// Number text for gnuplot, independent of the locale.
std::string num(double v) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s.precision(10);
  s << v;
  return s.str();
}

// A gnuplot double-quoted string: its line breaks kept (as \n), backslashes and quotes escaped.
std::string double_quoted(const std::string& t) {
  std::string r = "\"";
  for (char c : t) {
    if (c == '\n') r += "\\n";
    else if (c == '"' || c == '\\') r += '\\', r += c;
    else r += c;
  }
  return r + "\"";
}

}  // namespace

const std::vector<std::pair<double, std::string>>& viridis_stops() {
  static const std::vector<std::pair<double, std::string>> stops = [] {
    const char* hexes[] = {"#440154", "#482878", "#3e4a89", "#31688e", "#26828e",
                           "#1f9e89", "#35b779", "#6dcd59", "#b4de2c", "#fde725"};
    std::vector<std::pair<double, std::string>> s;
    for (int k = 0; k < 10; ++k) s.push_back({k / 9.0, hexes[k]});
    return s;
  }();
  return stops;
}

Rgb viridis(double t) {
  const auto& s = viridis_stops();
  t = clamp01(std::isfinite(t) ? t : 0.5);
  const double x = t * (static_cast<double>(s.size()) - 1);
  const std::size_t k = std::min(s.size() - 2, static_cast<std::size_t>(x));
  return lerp(from_hex(s[k].second), from_hex(s[k + 1].second), x - static_cast<double>(k));
}

std::string hex(Rgb c) {
  char b[8];
  auto to = [](double x) { return static_cast<int>(std::lround(clamp01(x) * 255)); };
  std::snprintf(b, sizeof b, "#%02x%02x%02x", to(c.r), to(c.g), to(c.b));
  return b;
}

const std::vector<Rgb>& wall_palette() {
  static const std::vector<Rgb> p{from_hex("#000000"), from_hex("#b2182b"), from_hex("#2166ac"),
                                  from_hex("#1b7837"), from_hex("#762a83"), from_hex("#8c510a")};
  return p;
}

Projected project(ViewAxis a, const Vec3& p) {
  switch (a) {
    case ViewAxis::plan_z: return {p.x, p.y, p.z};
    case ViewAxis::side_y: return {p.x, p.z, -p.y};
    case ViewAxis::side_x: return {p.y, p.z, p.x};
  }
  return {p.x, p.y, p.z};
}

Vec3 towards_viewer(ViewAxis a) {
  switch (a) {
    case ViewAxis::plan_z: return {0, 0, 1};
    case ViewAxis::side_y: return {0, -1, 0};
    case ViewAxis::side_x: return {1, 0, 0};
  }
  return {0, 0, 1};
}

Raster::Raster(int w, int h, Rgb bg) : w_(w), h_(h), rgb_(static_cast<std::size_t>(w) * h * 3) {
  if (w <= 0 || h <= 0) throw std::invalid_argument("raster of " + std::to_string(w) + " x " + std::to_string(h) + " pixels");
  for (std::size_t k = 0; k < rgb_.size(); k += 3)
    rgb_[k] = static_cast<float>(bg.r), rgb_[k + 1] = static_cast<float>(bg.g), rgb_[k + 2] = static_cast<float>(bg.b);
}

Rgb Raster::at(int i, int j) const {
  const std::size_t k = (static_cast<std::size_t>(j) * w_ + i) * 3;
  return {rgb_[k], rgb_[k + 1], rgb_[k + 2]};
}

void Raster::blend(int i, int j, Rgb c, double a) {
  if (i < 0 || j < 0 || i >= w_ || j >= h_ || !(a > 0)) return;
  a = std::min(a, 1.0);
  float* p = &rgb_[(static_cast<std::size_t>(j) * w_ + i) * 3];
  p[0] = static_cast<float>(p[0] * (1 - a) + c.r * a);
  p[1] = static_cast<float>(p[1] * (1 - a) + c.g * a);
  p[2] = static_cast<float>(p[2] * (1 - a) + c.b * a);
}

void draw_disc(Raster& r, double ci, double cj, double r_px, Rgb fill, Rgb rim, double rim_px) {
  if (!(r_px > 0)) return;
  const int i0 = std::max(0, static_cast<int>(std::floor(ci - r_px - 1))), i1 = std::min(r.width() - 1, static_cast<int>(std::ceil(ci + r_px + 1)));
  const int j0 = std::max(0, static_cast<int>(std::floor(cj - r_px - 1))), j1 = std::min(r.height() - 1, static_cast<int>(std::ceil(cj + r_px + 1)));
  const double inner = r_px - rim_px;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const double d = std::hypot(i + 0.5 - ci, j + 0.5 - cj);
      const double a = clamp01(r_px + 0.5 - d);
      if (a <= 0) continue;
      r.blend(i, j, rim_px > 0 ? lerp(fill, rim, clamp01(d - inner + 0.5)) : fill, a);
    }
}

void draw_granule(Raster& r, const PixelFrame& f, double u, double v, double r_m, double t) {
  const Rgb fill = viridis(t), rim{fill.r * 0.55, fill.g * 0.55, fill.b * 0.55};
  const double r_px = r_m / f.px_m;
  draw_disc(r, f.i_of(u), f.j_of(v), r_px, fill, rim, std::clamp(0.12 * r_px, 1.0, 3.0));
}

void draw_segment(Raster& r, double i0, double j0, double i1, double j1, Rgb c, double width_px) {
  const double hw = 0.5 * width_px, di = i1 - i0, dj = j1 - j0, len2 = di * di + dj * dj;
  const int a0 = std::max(0, static_cast<int>(std::floor(std::min(i0, i1) - hw - 1)));
  const int a1 = std::min(r.width() - 1, static_cast<int>(std::ceil(std::max(i0, i1) + hw + 1)));
  const int b0 = std::max(0, static_cast<int>(std::floor(std::min(j0, j1) - hw - 1)));
  const int b1 = std::min(r.height() - 1, static_cast<int>(std::ceil(std::max(j0, j1) + hw + 1)));
  for (int j = b0; j <= b1; ++j)
    for (int i = a0; i <= a1; ++i) {
      const double pi = i + 0.5 - i0, pj = j + 0.5 - j0;
      const double s = len2 > 0 ? std::clamp((pi * di + pj * dj) / len2, 0.0, 1.0) : 0.0;
      const double d = std::hypot(pi - s * di, pj - s * dj);
      r.blend(i, j, c, clamp01(hw + 0.5 - d));
    }
}

std::vector<std::array<double, 4>> outline_segments(const SurfaceMesh& m, ViewAxis a, double feature_deg, double min_len_m) {
  std::vector<std::array<double, 4>> out;
  if (m.triangles.empty()) return out;
  // Weld vertices at the same place (an STL gives each triangle its own three), to a grid of 1e-7 of
  // the mesh's size
  Vec3 lo = m.vertices.front(), hi = lo;
  for (const Vec3& v : m.vertices)
    lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)}, hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
  const double q = std::max(1e-12, 1e-7 * norm(hi - lo));
  std::map<std::array<long long, 3>, int> index;
  std::vector<int> weld(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    const Vec3& v = m.vertices[k];
    const std::array<long long, 3> key{std::llround((v.x - lo.x) / q), std::llround((v.y - lo.y) / q), std::llround((v.z - lo.z) / q)};
    weld[k] = index.emplace(key, static_cast<int>(k)).first->second;
  }
  // Edges and the triangles on them
  std::vector<Vec3> normal(m.triangles.size());
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tr = m.triangles[t];
    const Vec3 n = cross(m.vertices[tr[1]] - m.vertices[tr[0]], m.vertices[tr[2]] - m.vertices[tr[0]]);
    const double ln = norm(n);
    if (!(ln > 0)) continue;  // degenerate: no normal, no edges of its own
    normal[t] = n / ln;
    for (int e = 0; e < 3; ++e) {
      const int p = weld[tr[e]], q2 = weld[tr[(e + 1) % 3]];
      if (p != q2) edges[{std::min(p, q2), std::max(p, q2)}].push_back(static_cast<int>(t));
    }
  }
  const double cos_feature = std::cos(feature_deg * 3.14159265358979323846 / 180);
  const Vec3 view = towards_viewer(a);
  constexpr double kFacing = 1e-6;  // |n . view| below this: edge-on, neither facing nor away
  for (const auto& [e, tris] : edges) {
    bool draw = tris.size() != 2;
    if (!draw) {
      const Vec3 &n1 = normal[tris[0]], &n2 = normal[tris[1]];
      const double f1 = dot(n1, view), f2 = dot(n2, view);
      draw = dot(n1, n2) < cos_feature || (f1 > kFacing && f2 < -kFacing) || (f1 < -kFacing && f2 > kFacing);
    }
    if (!draw) continue;
    const Projected p0 = project(a, m.vertices[e.first]), p1 = project(a, m.vertices[e.second]);
    if (std::hypot(p1.u - p0.u, p1.v - p0.v) <= min_len_m) continue;
    out.push_back({p0.u, p0.v, p1.u, p1.v});
  }
  return out;
}

void wall_colours(const std::vector<std::size_t>& config_index, const std::function<std::string(std::size_t)>& name,
                  std::vector<Rgb>& colours, std::vector<std::pair<std::string, Rgb>>& keys) {
  std::vector<std::size_t> cases;
  for (std::size_t k = 0; k < config_index.size(); ++k) {
    const std::size_t n = static_cast<std::size_t>(std::find(cases.begin(), cases.end(), config_index[k]) - cases.begin());
    if (n == cases.size()) {
      cases.push_back(config_index[k]);
      keys.push_back({name(k), wall_palette()[n % wall_palette().size()]});
    }
    colours.push_back(keys[n].second);
  }
}

std::vector<std::array<double, 4>> section_segments(const SurfaceMesh& m, double y0) {
  std::vector<std::array<double, 4>> out;
  for (const auto& t : m.triangles) {
    // Points where the edges cross from one side to the other (a vertex on the plane counts on the +
    // side, so that a triangle with one vertex on it and the others on either side gives one segment)
    double pts[2][2];
    int n = 0;
    for (int e = 0; e < 3 && n < 2; ++e) {
      const Vec3& a = m.vertices[t[e]];
      const Vec3& b = m.vertices[t[(e + 1) % 3]];
      const double sa = a.y - y0, sb = b.y - y0;
      if ((sa >= 0) == (sb >= 0)) continue;
      const double f = sa / (sa - sb);
      pts[n][0] = a.x + f * (b.x - a.x), pts[n][1] = a.z + f * (b.z - a.z);
      ++n;
    }
    if (n == 2) out.push_back({pts[0][0], pts[0][1], pts[1][0], pts[1][1]});
  }
  return out;
}

PictureRaster render_picture(const Particles& p, const std::vector<SurfaceMesh>& walls, const PictureSpec& s,
                             const std::vector<Rgb>& wall_colors) {
  const Projected lo = project(s.axis, s.lo), hi = project(s.axis, s.hi);
  const double u0 = std::min(lo.u, hi.u), u1 = std::max(lo.u, hi.u), v0 = std::min(lo.v, hi.v), v1 = std::max(lo.v, hi.v);
  if (!(u1 > u0) || !(v1 > v0) || s.width_px < 1) throw std::invalid_argument("picture of an empty region");
  PictureRaster pic;
  PixelFrame& f = pic.frame;
  f.px_m = std::max(u1 - u0, v1 - v0) / s.width_px;
  f.u0 = u0, f.v0 = v0;
  f.w = std::max(1, static_cast<int>(std::lround((u1 - u0) / f.px_m)));
  f.h = std::max(1, static_cast<int>(std::lround((v1 - v0) / f.px_m)));
  pic.raster = Raster(f.w, f.h, {1, 1, 1});

  // Granules inside the region, the farthest first (ties: by index, so the picture is reproducible)
  std::vector<std::size_t> order;
  std::vector<Projected> pr(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    if (x.x < s.lo.x || x.x > s.hi.x || x.y < s.lo.y || x.y > s.hi.y || x.z < s.lo.z || x.z > s.hi.z) continue;
    pr[i] = project(s.axis, x);
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pr[a].near < pr[b].near; });
  const double span = s.d_hi_m - s.d_lo_m;
  for (std::size_t i : order) {
    const double d = 2 * p.radius[i];
    draw_granule(pic.raster, f, pr[i].u, pr[i].v, p.radius[i], span > 0 ? (d - s.d_lo_m) / span : 0.5);
  }
  pic.granules_drawn = static_cast<int>(order.size());

  // The walls' outlines over the granules
  const double line_px = std::clamp(s.width_px / 700.0, 1.5, 3.0);
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Rgb c = wall_colors.empty() ? Rgb{0, 0, 0} : wall_colors[w % wall_colors.size()];
    for (const auto& e : outline_segments(walls[w], s.axis, s.feature_deg, 0.25 * f.px_m))
      draw_segment(pic.raster, f.i_of(e[0]), f.j_of(e[1]), f.i_of(e[2]), f.j_of(e[3]), c, line_px);
  }
  return pic;
}

void write_picture_png(const PictureRaster& pic, const PictureSpec& spec, const PictureText& text,
                       const std::string& png_path, const PlotOptions& options) {
  const PixelFrame& f = pic.frame;
  const int W = f.w, H = f.h, L = 90, R = 190, T = 84, B = 64, TW = W + L + R, TH = H + T + B;
  plot_with_script(png_path, options, [&](const std::string& temp_png, const std::function<std::string(const std::string&)>& temp) {
    // The raster as bytes, bottom row first (gnuplot's array runs up the y axis)
    const std::string data = temp(".rgb");
    std::string bytes;
    bytes.reserve(static_cast<std::size_t>(W) * H * 3);
    for (int j = H - 1; j >= 0; --j)
      for (int i = 0; i < W; ++i) {
        const Rgb c = pic.raster.at(i, j);
        for (double x : {c.r, c.g, c.b}) bytes.push_back(static_cast<char>(static_cast<unsigned char>(std::lround(clamp01(x) * 255))));
      }
    write_file_atomic(data, bytes);
    const double mm = 1e3, px = f.px_m * mm, x0 = f.u0 * mm, y0 = f.v0 * mm;
    double lo = spec.d_lo_m * mm, hi = spec.d_hi_m * mm;
    if (!(hi > lo)) lo -= 0.05 * std::max(lo, 1e-3), hi += 0.05 * std::max(hi, 1e-3);
    std::ostringstream s;
    s << "set terminal pngcairo noenhanced size " << TW << "," << TH << " font 'sans,12'\n"
      << "set output " << gnuplot_quote(temp_png) << "\n"
      << "set lmargin at screen " << num(static_cast<double>(L) / TW) << "\nset rmargin at screen " << num(static_cast<double>(L + W) / TW) << "\n"
      << "set bmargin at screen " << num(static_cast<double>(B) / TH) << "\nset tmargin at screen " << num(static_cast<double>(B + H) / TH) << "\n"
      << "set xrange [" << num(x0) << ":" << num(x0 + W * px) << "] noextend\n"
      << "set yrange [" << num(y0) << ":" << num(y0 + H * px) << "] noextend\n"
      << "set xlabel " << gnuplot_quote(text.u_label) << "\nset ylabel " << gnuplot_quote(text.v_label) << "\n"
      << "set tics out nomirror\nset border lw 1\n"
      << "set title " << double_quoted(text.title) << "\n"
      << "set cblabel " << gnuplot_quote(text.colour_label) << "\n"
      << "set cbrange [" << num(lo) << ":" << num(hi) << "]\nset cbtics out\n"
      << "set colorbox user origin screen " << num(static_cast<double>(L + W + 30) / TW) << "," << num(static_cast<double>(B) / TH)
      << " size screen " << num(24.0 / TW) << "," << num(static_cast<double>(H) / TH) << "\n"
      << "set palette defined (";
    const auto& st = viridis_stops();
    for (std::size_t k = 0; k < st.size(); ++k) s << (k ? ", " : "") << num(st[k].first) << " '" << st[k].second << "'";
    s << ")\n"
      << "set key at screen " << num(static_cast<double>(L + W) / TW) << "," << num(static_cast<double>(B + H + 6) / TH)
      << " right bottom horizontal samplen 2 noautotitle\n"
      << "plot " << gnuplot_quote(data) << " binary array=(" << W << "," << H << ") format='%uchar%uchar%uchar' dx=" << num(px)
      << " dy=" << num(px) << " origin=(" << num(x0 + 0.5 * px) << "," << num(y0 + 0.5 * px) << ") using 1:2:3 with rgbimage notitle";
    // An invisible element in palette colours, so that the colour bar is drawn
    s << ", '+' using (" << num(x0 - 1e6) << "):(" << num(y0) << "):(" << num(lo) << ") every ::0::0 with points pt 7 ps 0 lc palette notitle";
    for (const auto& [name, c] : text.walls) s << ", NaN with lines lw 3 lc rgb '" << hex(c) << "' title " << gnuplot_quote(name);
    s << "\nset output\n";
    return s.str();
  });
}

}  // namespace tiledem
