// Pictures of the granules and walls seen along an axis (the `granule_pictures` observer,
// src/app/observers/granule_pictures.cpp): a plan view (looking down z) and a side view (looking
// along y or x). The drawing is a raster made here: each granule an anti-aliased disc of its true
// radius, coloured by diameter on the viridis colormap, with a darker rim, in painter's order (the
// farthest first, so nearer granules cover farther ones); the walls' outlines (feature edges and
// silhouette of their drawings at their current pose) over them. gnuplot (plot.h) frames the raster
// pixel for pixel with axes in mm, a title, the walls' key and a colour bar of the same colormap.
#pragma once
#include <functional>
#include <array>
#include <string>
#include <vector>

#include "particles.h"
#include "plot.h"
#include "vec3.h"
#include "vtk_writer.h"

namespace tiledem {

struct Rgb {
  double r = 1, g = 1, b = 1;  // 0..1 each
};

// The viridis colormap (van der Walt & Smith, matplotlib 2015; perceptually uniform, readable in grey
// and by colour-blind readers) at t in [0, 1] (clamped): ten stops at t = k/9 (those of R's
// viridisLite::viridis(10)), linearly interpolated in sRGB.
Rgb viridis(double t);
// The stops of viridis() as (t, "#rrggbb"), for gnuplot's palette.
const std::vector<std::pair<double, std::string>>& viridis_stops();

// Which way a view looks. plan_z: from +z down (u = x, v = y, nearer = larger z); side_y: from -y
// (u = x, v = z, nearer = smaller y); side_x: from +x (u = y, v = z, nearer = larger x).
enum class ViewAxis { plan_z, side_y, side_x };

struct Projected {
  double u, v, near;  // m; `near` grows towards the viewer
};
Projected project(ViewAxis a, const Vec3& p);
// The world axis along which `a` looks, as a unit vector pointing from the scene to the viewer.
Vec3 towards_viewer(ViewAxis a);

// Pixels of a view: pixel (i, j), column i from the left, row j from the top, covers
// u in [u0 + i px, u0 + (i + 1) px], v in [v0 + (h - j - 1) px, v0 + (h - j) px].
struct PixelFrame {
  double u0 = 0, v0 = 0, px_m = 1e-4;  // m, m, m per pixel
  int w = 1, h = 1;
  double i_of(double u) const { return (u - u0) / px_m; }      // continuous column (pixel centres at i + 0.5)
  double j_of(double v) const { return h - (v - v0) / px_m; }  // continuous row
};

// An RGB raster, row 0 at the top.
class Raster {
 public:
  Raster(int w, int h, Rgb background = {});
  int width() const { return w_; }
  int height() const { return h_; }
  Rgb at(int i, int j) const;
  // c over the pixel with coverage alpha in [0, 1].
  void blend(int i, int j, Rgb c, double alpha);

 private:
  int w_, h_;
  std::vector<float> rgb_;
};

// A disc of radius r_px (pixels) centred at the continuous pixel position (ci, cj), anti-aliased: a
// pixel whose centre is at distance d from the centre is covered min(1, max(0, r_px + 0.5 - d)) (the
// area of a pixel cut by a straight edge at that distance, to first order), so the coverage summed
// over the pixels is pi r_px^2 + pi/12 to within the sampling of the ramp. The outer rim_px pixels
// blend from `fill` to `rim`.
void draw_disc(Raster& r, double ci, double cj, double r_px, Rgb fill, Rgb rim, double rim_px);
// A granule's disc as the pictures draw it: radius r_m (m) at (u, v) (m) in the frame's pixels, filled with
// viridis(t), its outer 12 % (1 to 3 pixels) blending to a rim at 55 % of that colour.
void draw_granule(Raster& r, const PixelFrame& f, double u, double v, double r_m, double t);
// A line of width width_px (pixels) from (i0, j0) to (i1, j1) (continuous pixel positions), its edges
// anti-aliased as the disc's.
void draw_segment(Raster& r, double i0, double j0, double i1, double j1, Rgb c, double width_px);

// The edges of a (world-frame) triangle mesh worth drawing in a view along `a`: boundary edges (one
// triangle), feature edges (the normals of the two triangles differ by more than feature_deg) and the
// silhouette (one triangle faces the viewer, the other away), projected; edges that project to less
// than min_len_m are left out. Each as {u0, v0, u1, v1} (m). Edges shared by more than two triangles
// count as feature edges.
std::vector<std::array<double, 4>> outline_segments(const SurfaceMesh& world, ViewAxis a, double feature_deg = 30,
                                                    double min_len_m = 0);

// Where a (world-frame) triangle mesh crosses the vertical plane y = y0: one segment {x0, z0, x1, z1} (m)
// per triangle that the plane cuts through (a triangle lying in the plane, or touching it at a vertex
// or along an edge only, gives none: its neighbours give the line).
std::vector<std::array<double, 4>> section_segments(const SurfaceMesh& world, double y0);

// What one picture shows.
struct PictureSpec {
  ViewAxis axis = ViewAxis::plan_z;
  Vec3 lo{0, 0, 0}, hi{1, 1, 1};  // region of interest (m): granules whose centre lies in it; the view's extent
  int width_px = 1200;            // of the longer side of the drawing (pixels)
  double d_lo_m = 0, d_hi_m = 0;  // colour range of granule diameters (m)
  double feature_deg = 30;        // angle between face normals above which a mesh edge is drawn (deg)
};

// The drawing of one view: the raster and its frame.
struct PictureRaster {
  PixelFrame frame;
  Raster raster{1, 1};
  int granules_drawn = 0;
};

// Draw the granules of `p` (centres inside spec's region) and the walls (world-frame drawings, one
// colour each from wall_colors, cycled) into a raster of the region's extent in the view.
PictureRaster render_picture(const Particles& p, const std::vector<SurfaceMesh>& walls, const PictureSpec& spec,
                             const std::vector<Rgb>& wall_colors);

// The colours walls are drawn in, in order (black, dark red, blue, dark green, ...).
const std::vector<Rgb>& wall_palette();

// One palette colour per case wall, in the case's order (a box is six engine walls of one case wall):
// config_index[k] is engine wall k's case wall, name(k) that wall's name. Gives each engine wall's
// colour, and the key's entries (name, colour), one per case wall.
void wall_colours(const std::vector<std::size_t>& config_index, const std::function<std::string(std::size_t)>& name,
                  std::vector<Rgb>& colours, std::vector<std::pair<std::string, Rgb>>& keys);
std::string hex(Rgb c);

// Labels around the raster.
struct PictureText {
  std::string title, u_label = "x (mm)", v_label = "y (mm)", colour_label = "granule diameter (mm)";
  std::vector<std::pair<std::string, Rgb>> walls;  // key entries: name, colour
};

// Frame the raster with gnuplot (plot.h: gnuplot missing or failing throws PlotError) into `png_path`:
// axes in mm, the title, the walls' key and the colour bar of viridis over [d_lo_m, d_hi_m] in mm.
void write_picture_png(const PictureRaster& pic, const PictureSpec& spec, const PictureText& text,
                       const std::string& png_path, const PlotOptions& options = {});

}  // namespace tiledem
