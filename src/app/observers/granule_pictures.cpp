// Observer `granule_pictures`: a PNG series of the granules seen from above (plan view, looking down
// z) and from the side (looking along y, or along x), each granule an anti-aliased disc of its true
// radius coloured by diameter (viridis, colour bar in mm), nearer granules over farther ones, the walls'
// outlines at their current pose (the die's pocket, the shoe), axes in mm and the simulated time in the
// title (src/app/granule_picture.h draws them). Written at the start, every `every_s` of simulated time
// (or `every_steps`) and at every stage end, as <prefix>_<view>_NNNNNN.png (prefix `granules` unless
// given) with <view> = plan, side_y or side_x; the frame numbers are shared by the views. Only with plots on (not under --no-plots); a
// gnuplot failure is a warning, once, and the run goes on without pictures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "binary_io.h"
#include "granule_picture.h"
#include "observer.h"
#include "run_context.h"
#include "runner.h"

namespace tiledem {

namespace {

namespace fs = std::filesystem;

struct PicturesParams : ObserverParams {
  bool has_region = false;
  Vec3 lo, hi;                           // m
  std::vector<ViewAxis> views{ViewAxis::plan_z, ViewAxis::side_y};
  int width_px = 1200;
  double d_lo_m = 0, d_hi_m = 0;         // 0, 0: from the sieve
  double feature_deg = 30;
  std::string prefix = "granules";       // of the file names
};

const char* view_name(ViewAxis a) {
  return a == ViewAxis::plan_z ? "plan" : a == ViewAxis::side_y ? "side_y" : "side_x";
}

std::vector<SchemaNode> fields() {
  return {vec3_key("lo_m", "low corner of the region shown (m): only granules whose centre lies in the box are drawn, and each "
                           "view spans the box's extent across it (a thin box along y gives a side view of a slice); default, "
                           "with hi_m left out too: the box around the walls' drawings at the start of the run, 5 % of its "
                           "largest side added on every side"),
          vec3_key("hi_m", "high corner of the region shown (m); given with lo_m"),
          list_key("views", "the pictures of each frame: plan (looking down z: x across, y up), side_y (looking along +y, "
                            "from the -y side: x across, z up), side_x (looking along -x, from the +x side: y across, z up)",
                   enum_key("", {"plan", "side_y", "side_x"}, ""))
              .def("[plan, side_y]")
              .items(1, 3),
          integer_key("width_px", "pixels along the longer side of the drawing (the frame, axes and colour bar come on top)")
              .def("1200")
              .at_least(200)
              .at_most(4000),
          list_key("diameter_range_m",
                   "[lo, hi]: granule diameters (m, simulated) at the two ends of the colour bar; default: the sieve's "
                   "smallest and largest (as simulated, after coarse-graining)",
                   number_key("", ""))
              .items(2, 2),
          string_key("prefix",
                     "the files' names begin with it: <prefix>_plan_NNNNNN.png (letters, digits, `_`), so that two entries "
                     "(a whole view and a slice) do not write over each other")
              .def("granules"),
          number_key("feature_angle_deg",
                     "a wall-mesh edge is drawn where the normals of its two triangles differ by more than this (deg); "
                     "boundary edges and the silhouette in the view are drawn always")
              .def("30")
              .above(0)
              .below(180)};
}

void read(casefile::Context& ctx, const casefile::MapReader& m, const CaseConfig&, ObserverConfig& o) {
  auto p = std::make_shared<PicturesParams>();
  if (m.has("lo_m") != m.has("hi_m")) {
    const std::string k = m.has("lo_m") ? "hi_m" : "lo_m";
    ctx.add(m.at(), m.path(k), "the region needs both lo_m and hi_m (m), or neither (the walls' box)");
  } else if (m.has("lo_m")) {
    p->has_region = true;
    p->lo = m.vec3("lo_m"), p->hi = m.vec3("hi_m");
    if (!(p->hi.x > p->lo.x) || !(p->hi.y > p->lo.y) || !(p->hi.z > p->lo.z))
      ctx.add(m.at("hi_m"), m.path("hi_m"), "the region is empty: hi_m must exceed lo_m on every axis");
  }
  p->views.clear();
  for (const auto& [name, where] : m.strings("views")) {
    const ViewAxis a = name == "plan" ? ViewAxis::plan_z : name == "side_y" ? ViewAxis::side_y : ViewAxis::side_x;
    if (std::find(p->views.begin(), p->views.end(), a) != p->views.end())
      ctx.add(where, m.path("views"), "view `" + name + "` is listed twice");
    p->views.push_back(a);
  }
  if (p->views.empty()) p->views = {ViewAxis::plan_z, ViewAxis::side_y};
  p->width_px = static_cast<int>(m.integer("width_px"));
  const std::vector<double> d = m.numbers("diameter_range_m");
  if (d.size() == 2) {
    p->d_lo_m = d[0], p->d_hi_m = d[1];
    if (!(d[0] >= 0) || !(d[1] > d[0]))
      ctx.add(m.at("diameter_range_m"), m.path("diameter_range_m"),
              "needs 0 <= lo < hi (m), got [" + fmt("%g", d[0]) + ", " + fmt("%g", d[1]) + "]");
  }
  p->feature_deg = m.number("feature_angle_deg");
  p->prefix = m.str("prefix");
  const bool word = !p->prefix.empty() && std::all_of(p->prefix.begin(), p->prefix.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
  if (!word) ctx.add(m.at("prefix"), m.path("prefix"), "`" + p->prefix + "` is not a file-name prefix: letters, digits and `_` only");
  o.params = p;
}

// The walls' drawings at their current pose, in the world frame.
std::vector<SurfaceMesh> wall_drawings(const RunContext& ctx) {
  std::vector<SurfaceMesh> s;
  for (std::size_t k = 0; k < ctx.walls.size(); ++k) s.push_back(to_world(ctx.walls[k].surface, ctx.eng.walls()[k]->state()));
  return s;
}

class GranulePictures : public PeriodicObserver {
 public:
  GranulePictures(const ObserverConfig& c, const RunContext& ctx)
      : PeriodicObserver(Cadence(c.every_s, c.every_steps)), p_(observer_params<PicturesParams>(c)) {
    d_lo_ = p_.d_lo_m, d_hi_ = p_.d_hi_m;
    if (!(d_hi_ > d_lo_)) d_lo_ = ctx.sieve.d_min(), d_hi_ = ctx.sieve.d_max();
    coarse_grain_ = ctx.cfg.coarse_grain;
  }

  std::vector<std::string> files() const override {
    return {p_.prefix + "_plan_######.png", p_.prefix + "_side_y_######.png", p_.prefix + "_side_x_######.png"};
  }

  void start(RunContext& ctx, bool restarted) override {
    // The region: given, or the walls' box at the start with a margin
    lo_ = p_.lo, hi_ = p_.hi;
    if (!p_.has_region) {
      lo_ = {INFINITY, INFINITY, INFINITY}, hi_ = -lo_;
      for (const SurfaceMesh& s : wall_drawings(ctx))
        for (const Vec3& v : s.vertices)
          lo_ = {std::min(lo_.x, v.x), std::min(lo_.y, v.y), std::min(lo_.z, v.z)},
          hi_ = {std::max(hi_.x, v.x), std::max(hi_.y, v.y), std::max(hi_.z, v.z)};
      if (!(hi_.x >= lo_.x)) lo_ = ctx.cfg.domain_lo, hi_ = ctx.cfg.domain_hi;  // no walls: the domain
      const double margin = 0.05 * std::max({hi_.x - lo_.x, hi_.y - lo_.y, hi_.z - lo_.z});
      lo_ = lo_ - Vec3{margin, margin, margin}, hi_ = hi_ + Vec3{margin, margin, margin};
    }
    if (!restarted) return;
    for (const auto& e : fs::directory_iterator(ctx.out)) {
      const std::string n = e.path().filename().string();
      for (const std::string& pat : files())
        if (file_name_matches(n, pat) && std::stoll(n.substr(n.size() - 10, 6)) >= frames_) fs::remove(e.path());
    }
  }

 private:
  void save_more(std::ostream& o) const override { binary::put(o, frames_); }
  void load_more(std::istream& i) override {
    binary::get(i, frames_, "the checkpoint");
    if (frames_ < 0 || frames_ > 999999) throw std::runtime_error("field `granule_pictures frames` is corrupt (" + std::to_string(frames_) + ")");
  }

  void write(RunContext& ctx) override {
    const std::int64_t frame = frames_++;
    if (!ctx.plots || failed_) return;
    const std::vector<SurfaceMesh> walls = wall_drawings(ctx);
    // One colour per case wall (a box is six engine walls of one case wall), in the case's order
    PictureText text;
    std::vector<Rgb> colours;
    std::vector<std::size_t> index;
    for (const auto& w : ctx.walls) index.push_back(w.config_index);
    wall_colours(index, [&](std::size_t k) { return ctx.wall_config_name(k); }, colours, text.walls);
    text.colour_label = coarse_grain_ != 1 ? "granule diameter (mm, simulated: " + fmt("%g", coarse_grain_) + " x real)"
                                           : "granule diameter (mm)";
    for (ViewAxis a : p_.views) {
      PictureSpec spec;
      spec.axis = a, spec.lo = lo_, spec.hi = hi_, spec.width_px = p_.width_px;
      spec.d_lo_m = d_lo_, spec.d_hi_m = d_hi_, spec.feature_deg = p_.feature_deg;
      const PictureRaster pic = render_picture(ctx.eng.particles(), walls, spec, colours);
      const char* what = a == ViewAxis::plan_z ? "plan view (looking down z)"
                         : a == ViewAxis::side_y ? "side view (looking along +y)"
                                                 : "side view (looking along -x)";
      text.title = std::string(what) + "\nt = " + fmt("%.3f", ctx.eng.time()) + " s, " +
                   (ctx.in_stage() ? "stage " + ctx.stage_cfg().name + ", " : std::string()) +
                   std::to_string(pic.granules_drawn) + " granules shown";
      text.u_label = a == ViewAxis::side_x ? "y (mm)" : "x (mm)";
      text.v_label = a == ViewAxis::plan_z ? "y (mm)" : "z (mm)";
      char number[16];
      std::snprintf(number, sizeof number, "%06lld", static_cast<long long>(frame));
      const std::string name = p_.prefix + "_" + view_name(a) + "_" + number + ".png";
      try {
        write_picture_png(pic, spec, text, (fs::path(ctx.out) / name).string());
      } catch (const std::exception& e) {
        ctx.say(std::string("warning: no granule pictures from here on: ") + e.what());
        failed_ = true;
        return;
      }
    }
  }

  const PicturesParams p_;  // a copy: the case config need not outlive the run
  double d_lo_ = 0, d_hi_ = 0, coarse_grain_ = 1;
  Vec3 lo_, hi_;
  std::int64_t frames_ = 0;
  bool failed_ = false;
};

}  // namespace

ObserverKind granule_pictures_observer() {
  return with_outputs({"granule_pictures",
                       "PNG series granules_plan_NNNNNN.png, granules_side_y_NNNNNN.png: plan and side views of the granules "
                       "(discs of their true size coloured by diameter, colour bar and axes in mm) and the walls' outlines, "
                       "at the start, every every_s (s) and at every stage end",
                       fields, read,
                       [](const ObserverConfig& c, const RunContext& ctx, const RunOptions&) -> std::unique_ptr<Observer> {
                         return std::make_unique<GranulePictures>(c, ctx);
                       }},
                      no_outputs);
}

}  // namespace tiledem
