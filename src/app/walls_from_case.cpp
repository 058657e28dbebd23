#include "walls_from_case.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "distance_field.h"
#include "mesh_check.h"
#include "mesh_io.h"
#include "mesh_wall.h"

#include "binary_io.h"

namespace tiledem {

namespace {

using binary::put;
template <class T>
void get(std::istream& i, T& v) { binary::get(i, v, "the checkpoint (wall state)"); }

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The inside face of a box as its own surface: face k in add_box_walls order (xlo, xhi, ylo, yhi, zlo,
// zhi), normal into the box.
SurfaceMesh box_face(const std::string& name, const Vec3& lo, const Vec3& hi, int k) {
  // box_surface lists faces -z, +z, -y, +y, -x, +x, two triangles each
  static const int face_of_wall[6] = {4, 5, 2, 3, 0, 1};
  SurfaceMesh box = box_surface(name, lo, hi, false);
  SurfaceMesh m;
  m.name = name;
  std::vector<int> map(box.vertices.size(), -1);
  for (int t = 2 * face_of_wall[k]; t < 2 * face_of_wall[k] + 2; ++t) {
    std::array<int, 3> tri{};
    for (int c = 0; c < 3; ++c) {
      int v = box.triangles[t][c];
      if (map[v] < 0) {
        map[v] = (int)m.vertices.size();
        m.vertices.push_back(box.vertices[v]);
      }
      tri[c] = map[v];
    }
    m.triangles.push_back(tri);
  }
  return m;
}

// A plane drawn as a square patch covering the domain: centred on the domain centre's projection.
SurfaceMesh plane_drawing(const std::string& name, const Vec3& point, const Vec3& normal, const WallSizing& s) {
  const Vec3 n = normalized(normal);
  const Vec3 centre = 0.5 * (s.domain_lo + s.domain_hi);
  const Vec3 on_plane = centre - dot(centre - point, n) * n;
  const double half = 0.5 * norm(s.domain_hi - s.domain_lo);
  return plane_patch(name, on_plane, n, half > 0 ? half : 1.0);
}

// A mesh wall: load and place, check and repair, build or read the distance field.
std::unique_ptr<Wall> mesh_wall(const WallConfig& w, const WallSizing& s, SurfaceMesh& drawing, std::ostream& log) {
  MeshPlacement placement;
  placement.scale = w.scale;
  placement.translation_m = w.translation_m;
  placement.rotation = Quat::axis_angle(w.rotation_axis, w.rotation_deg * M_PI / 180.0);
  TriMesh mesh = load_mesh(w.file, placement);

  // Check, repair what is safe, say what was done
  MeshCheckOptions check;
  check.shell = w.shell;
  MeshReport report = check_and_repair(mesh, check);
  const std::string file = std::filesystem::path(w.file).filename().string();
  log << "wall '" << w.name << "': " << file << ", " << report.triangles << " triangles, "
      << (report.closed ? "closed" : "open shell") << ", bounding box (" << fmt("%.4g", report.bbox_min_m.x) << ", "
      << fmt("%.4g", report.bbox_min_m.y) << ", " << fmt("%.4g", report.bbox_min_m.z) << ") .. ("
      << fmt("%.4g", report.bbox_max_m.x) << ", " << fmt("%.4g", report.bbox_max_m.y) << ", "
      << fmt("%.4g", report.bbox_max_m.z) << ") m" << (report.repaired() ? "; repaired:" : "; no repair needed")
      << "\n";
  for (const std::string& r : report.repairs) log << "  repaired: " << r << "\n";
  for (const std::string& r : report.warnings) log << "  warning: " << r << "\n";

  // Distance field: voxel from the smallest granule, band from the largest plus the skin
  SdfOptions opt;
  opt.voxel_m = w.voxel_m > 0 ? w.voxel_m : 0.25 * s.r_min_m;
  opt.shell = w.shell;
  opt.thickness_m = w.shell ? w.shell_thickness_m : 0.0;
  // Largest expected overlap: 0.1 r_max (a granule that overlaps more than a tenth of its radius has a
  // time step or stiffness problem); the query range beyond contact is the skin.
  const double overlap = 0.1 * s.r_max_m;
  opt.half_band_voxels = half_band_voxels_for(opt.voxel_m, s.r_max_m, s.skin_m + overlap, opt.thickness_m);
  // Inside the solid only centres that overlap more than their radius go; a few voxels are enough
  opt.interior_band_voxels = std::min(opt.half_band_voxels, 4.0);
  bool from_cache = false;
  std::string warning;
  auto field = DistanceField::build_or_load(mesh, opt, s.sdf_cache_dir, &from_cache, &warning);
  if (!warning.empty()) log << "  warning: " << warning << (warning.back() == '\n' ? "" : "\n");
  log << "  distance field: voxel " << fmt("%.4g", opt.voxel_m * 1e3) << " mm, band "
      << fmt("%.3g", opt.half_band_voxels) << " voxels (" << fmt("%.3g", opt.half_band_voxels * opt.voxel_m * 1e3)
      << " mm), " << field->active_voxels() << " active voxels, " << fmt("%.1f", field->memory_bytes() / 1048576.0)
      << " MiB, " << (from_cache ? "read from the cache in " : "built in ") << fmt("%.2f", field->build_seconds())
      << " s" << (s.sdf_cache_dir.empty() ? "" : from_cache ? "" : " (cached in " + s.sdf_cache_dir + ")") << "\n";

  auto wall = std::make_unique<MeshWall>(field);
  const double need = s.r_max_m + s.skin_m;
  if (wall->max_reach_m() < need)
    throw ConfigError("wall '" + w.name + "': the distance field reaches " + fmt("%.4g", wall->max_reach_m()) +
                      " m from the surface, less than the largest granule radius plus the skin (" +
                      fmt("%.4g", need) + " m)");

  // Drawing: the placed (repaired) mesh, which is the body frame
  drawing.name = w.name;
  drawing.vertices = mesh.vertices;
  drawing.triangles = mesh.triangles;
  return wall;
}

}  // namespace

MotionSpec motion_spec(const MotionConfig& m) {
  MotionSpec s;
  s.kind = m.kind;
  s.times_s = m.times_s;
  s.positions_m = m.positions_m;
  s.angles_rad = m.angles_rad;
  s.interpolation = m.interpolation;
  s.table_file = m.table_file;
  s.direction = m.direction;
  s.amplitude_m = m.amplitude_m;
  s.frequency_hz = m.frequency_hz;
  s.phase_rad = m.phase_rad;
  s.position_expr = m.position_expr;
  s.angle_expr = m.angle_expr;
  s.axis = m.axis;
  s.pivot = m.pivot;
  s.speed_m_s = m.speed_m_s;
  s.target_high = m.target_high;
  s.target_low = m.target_low;
  s.cycles = m.cycles;
  return s;
}

// ---- DrivenWall ----------------------------------------------------------------------------------

DrivenWall::DrivenWall(std::unique_ptr<Wall> inner, std::shared_ptr<const MotionProfile> profile)
    : inner_(std::move(inner)), profile_(std::move(profile)) {
  if (!inner_ || !profile_) throw std::invalid_argument("DrivenWall: null wall or motion");
  name = inner_->name;
  material = inner_->material;
  pressure_area = inner_->pressure_area;
  set_time(0);
}

DrivenWall::DrivenWall(std::unique_ptr<Wall> inner, const ServoController& servo)
    : inner_(std::move(inner)), servo_(std::make_unique<ServoController>(servo)) {
  if (!inner_) throw std::invalid_argument("DrivenWall: null wall");
  name = inner_->name;
  material = inner_->material;
  pressure_area = inner_->pressure_area;
  set_time(0);
}

void DrivenWall::set_time(double t) {
  RigidState s;
  if (servo_) {
    s = servo_->advance(t, active_, force);
  } else {
    s = profile_->at(clock_s(t));
    if (!active_) s.velocity = s.angular_velocity = Vec3{};
  }
  state_ = s;
  inner_->placement = s;
  inner_->set_time(t);
}

void DrivenWall::set_active(bool on, double t) {
  if (on == active_) return;
  if (on) {
    t_on_ = t;
  } else {
    clock0_ = clock0_ + (t - t_on_);
  }
  active_ = on;
}

void DrivenWall::save_state(std::ostream& o) const {
  put(o, static_cast<char>(active_));
  put(o, clock0_);
  put(o, t_on_);
  put(o, static_cast<char>(servo_ ? 1 : 0));
  if (servo_) servo_->save(o);
}

void DrivenWall::load_state(std::istream& i) {
  char active, has_servo;
  get(i, active);
  get(i, clock0_);
  get(i, t_on_);
  get(i, has_servo);
  if ((has_servo != 0) != (servo_ != nullptr))
    throw std::runtime_error("checkpoint was written by a different case (wall '" + name + "' servo)");
  if (servo_) servo_->load(i);
  active_ = active != 0;
  // The engine restored state_; put the inner wall at the same pose
  inner_->placement = state_;
  inner_->set_time(0);
}

// ---- Building ------------------------------------------------------------------------------------

std::vector<CaseWall> walls_from_case(const CaseConfig& cfg, const ContactModel& model, const WallSizing& sizing,
                                      std::ostream& log) {
  std::vector<CaseWall> out;
  for (std::size_t k = 0; k < cfg.walls.size(); ++k) {
    const WallConfig& w = cfg.walls[k];
    const int mat = model.material_index(w.material);
    if (mat < 0) throw ConfigError("wall '" + w.name + "': unknown material '" + w.material + "'");
    const bool servo = w.motion.kind == "servo";
    const bool moving = w.motion.kind != "fixed";

    // The motion, shared by the faces of a box
    std::shared_ptr<const MotionProfile> profile;
    if (moving && !servo) profile = std::shared_ptr<const MotionProfile>(make_motion(motion_spec(w.motion)));
    ServoSettings ss;
    if (servo) {
      if (w.kind == "box")
        throw ConfigError("wall '" + w.name + "': a servo motion needs a plane or a mesh wall (a box is six walls; "
                          "make the punch a plane or a mesh of its own)");
      ss.direction = w.motion.direction;
      ss.speed_m_s = w.motion.speed_m_s;
      ss.target_high = w.motion.target_high;
      ss.target_low = w.motion.target_low;
      ss.cycles = w.motion.cycles;
      ss.pressure_area_m2 = w.pressure_area_m2;
    }
    auto drive = [&](std::unique_ptr<Wall> inner) -> std::unique_ptr<Wall> {
      inner->material = mat;
      inner->pressure_area = w.pressure_area_m2;
      inner->set_time(0);
      if (servo) return std::make_unique<DrivenWall>(std::move(inner), ServoController(ss, w.name));
      if (moving) return std::make_unique<DrivenWall>(std::move(inner), profile);
      return inner;
    };

    if (w.kind == "box") {
      std::vector<std::unique_ptr<Wall>> faces;
      add_box_walls(faces, w.lo, w.hi, mat, w.name + "_", w.open_top);
      std::size_t f = 0;
      for (int face = 0; face < 6; ++face) {
        if (w.open_top && face == 5) continue;
        CaseWall cw;
        cw.config_index = k;
        cw.surface = box_face(faces[f]->name, w.lo, w.hi, face);
        Vec3 n;
        n[face / 2] = face % 2 ? -1.0 : 1.0;
        cw.pressure_normal = n;
        cw.moving = moving;
        cw.wall = drive(std::move(faces[f]));
        out.push_back(std::move(cw));
        ++f;
      }
    } else if (w.kind == "plane") {
      CaseWall cw;
      cw.config_index = k;
      auto plane = std::make_unique<PlaneWall>(w.point, w.normal);
      plane->name = w.name;
      cw.surface = plane_drawing(w.name, w.point, w.normal, sizing);
      cw.pressure_normal = servo ? normalized(w.motion.direction) : normalized(w.normal);
      cw.moving = moving;
      cw.wall = drive(std::move(plane));
      out.push_back(std::move(cw));
    } else if (w.kind == "mesh") {
      CaseWall cw;
      cw.config_index = k;
      auto mesh = mesh_wall(w, sizing, cw.surface, log);
      mesh->name = w.name;
      cw.pressure_normal = servo ? normalized(w.motion.direction) : Vec3{};
      cw.moving = moving;
      cw.wall = drive(std::move(mesh));
      out.push_back(std::move(cw));
    } else {
      throw ConfigError("wall '" + w.name + "': unknown kind '" + w.kind + "' (plane, box or mesh)");
    }
  }
  return out;
}

double wall_pressure(const Wall& w, const Vec3& n_body) {
  if (!(w.pressure_area > 0)) return 0.0;
  if (norm2(n_body) == 0) return norm(w.force) / w.pressure_area;
  const Vec3 n = w.state().orientation.rotate(n_body);
  return -dot(w.force, n) / w.pressure_area;
}

}  // namespace tiledem
