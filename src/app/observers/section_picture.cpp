// Observer `section_picture`: granules_section.png at the end of a completed run, the picture a
// newcomer opens: the granules cut by the vertical plane y = mean granule y, drawn as the circles of
// the cut (anti-aliased discs, src/app/granule_picture.h) and coloured by granule diameter (mm, colour
// bar over the cut granules' range), the walls drawn where the plane cuts them (section_segments, one
// colour per case wall, with a key), the section's extent plus 3 %.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "observer.h"
#include "granule_picture.h"
#include "plot.h"
#include "run_context.h"
#include "runner.h"
#include "vtk_writer.h"

namespace tiledem {

namespace {

// The section picture of `p` at time t_s (s) into `path`, with the walls (world-frame drawings, one
// colour each; `keys`: the key's entries, one per case wall) cut by the same plane. Returns "" when
// nothing is cut.
std::string section_picture(const Particles& p, double t_s, const std::string& path, const std::vector<SurfaceMesh>& walls,
                            const std::vector<Rgb>& colours, const std::vector<std::pair<std::string, Rgb>>& keys,
                            const std::string& colour_label) {
  if (p.size() == 0) return "";
  double yc = 0;
  for (const Vec3& x : p.x) yc += x.y;
  yc /= static_cast<double>(p.size());
  struct Cut { double x, z, rc, d; };
  std::vector<Cut> cuts;
  double x0 = INFINITY, x1 = -INFINITY, z0 = INFINITY, z1 = -INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i], dy = p.x[i].y - yc;
    if (std::fabs(dy) >= r) continue;
    const double rc = std::sqrt(r * r - dy * dy);
    cuts.push_back({p.x[i].x, p.x[i].z, rc, 2 * r});
    x0 = std::min(x0, p.x[i].x - r), x1 = std::max(x1, p.x[i].x + r);
    z0 = std::min(z0, p.x[i].z - r), z1 = std::max(z1, p.x[i].z + r);
  }
  if (cuts.empty() || !(x1 > x0) || !(z1 > z0)) return "";
  // The cut circles as anti-aliased discs (granule_picture.h) on the section's extent plus 3 %, 1200
  // pixels along its longer side, coloured by diameter over the cut granules' range
  const double margin = 0.03 * std::max(x1 - x0, z1 - z0);
  PictureSpec spec;
  spec.axis = ViewAxis::side_y;
  spec.width_px = 1200;
  PictureRaster pic;
  PixelFrame& f = pic.frame;
  f.u0 = x0 - margin, f.v0 = z0 - margin;
  f.px_m = (std::max(x1 - x0, z1 - z0) + 2 * margin) / spec.width_px;
  f.w = std::max(1, static_cast<int>(std::lround((x1 - x0 + 2 * margin) / f.px_m)));
  f.h = std::max(1, static_cast<int>(std::lround((z1 - z0 + 2 * margin) / f.px_m)));
  pic.raster = Raster(f.w, f.h, {1, 1, 1});
  spec.d_lo_m = INFINITY, spec.d_hi_m = -INFINITY;
  for (const Cut& c : cuts) spec.d_lo_m = std::min(spec.d_lo_m, c.d), spec.d_hi_m = std::max(spec.d_hi_m, c.d);
  for (const Cut& c : cuts)
    draw_granule(pic.raster, f, c.x, c.z, c.rc, spec.d_hi_m > spec.d_lo_m ? (c.d - spec.d_lo_m) / (spec.d_hi_m - spec.d_lo_m) : 0.5);
  // The walls where the plane cuts them, over the granules (outside the frame: clipped)
  const double line_px = std::clamp(spec.width_px / 700.0, 1.5, 3.0);
  for (std::size_t w = 0; w < walls.size(); ++w)
    for (const auto& e : section_segments(walls[w], yc))
      draw_segment(pic.raster, f.i_of(e[0]), f.j_of(e[1]), f.i_of(e[2]), f.j_of(e[3]),
                   colours.empty() ? Rgb{0, 0, 0} : colours[w % colours.size()], line_px);
  PictureText text;
  text.walls = keys;
  text.colour_label = colour_label;
  text.title = "granules cut by the plane y = " + fmt("%.4g", yc * 1e3) + " mm\nt = " + fmt("%.4g", t_s) + " s, " +
               std::to_string(cuts.size()) + " of " + std::to_string(p.size()) + " granules cut";
  text.u_label = "x (mm)", text.v_label = "z (mm)";
  write_picture_png(pic, spec, text, path);
  return path;
}


class SectionPicture : public Observer {
 public:
  std::vector<std::string> files() const override { return {"granules_section.png"}; }
  void finish(RunContext& ctx, RunResult& res) override {
    if (res.status != RunStatus::completed || !ctx.plots) return;
    try {
      // The walls at their pose now, one colour per case wall (a box is six engine walls of one case wall)
      std::vector<SurfaceMesh> walls;
      std::vector<std::size_t> index;
      for (std::size_t k = 0; k < ctx.walls.size(); ++k) {
        walls.push_back(to_world(ctx.walls[k].surface, ctx.eng.walls()[k]->state()));
        index.push_back(ctx.walls[k].config_index);
      }
      std::vector<Rgb> colours;
      std::vector<std::pair<std::string, Rgb>> keys;
      wall_colours(index, [&](std::size_t k) { return ctx.wall_config_name(k); }, colours, keys);
      const double cg = ctx.cfg.coarse_grain;
      res.picture = section_picture(ctx.eng.particles(), ctx.eng.time(),
                                    (std::filesystem::path(ctx.out) / "granules_section.png").string(), walls, colours, keys,
                                    cg != 1 ? "granule diameter (mm, simulated: " + fmt("%g", cg) + " x real)"
                                            : "granule diameter (mm)");
    } catch (const std::exception& e) {
      ctx.say(std::string("warning: no section picture: ") + e.what());
    }
  }
};

}  // namespace

ObserverKind section_picture_observer() {
  return with_outputs(plain_observer_kind<SectionPicture>(
      "section_picture", "granules_section.png at the end: a vertical cut through the bed, granules coloured by diameter, the walls where the cut meets them."), no_outputs);
}

}  // namespace tiledem
