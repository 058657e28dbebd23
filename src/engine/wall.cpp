#include "wall.h"

#include <cmath>

namespace tiledem {

void Wall::set_time(double t) { state_ = motion ? motion->at(t) : placement; }

double Wall::max_speed(double radius_m) const {
  return norm(state_.velocity) + norm(state_.angular_velocity) * radius_m;
}

PlaneWall::PlaneWall(const Vec3& point, const Vec3& normal) : point_(point), normal_(normalized(normal)) {}

bool PlaneWall::query(const Vec3& c, double r, double range, SurfacePoint& out) const {
  // Plane in the world frame at the current pose
  Vec3 p = state_.to_world(point_);
  Vec3 n = state_.orientation.rotate(normal_);
  double dist = dot(c - p, n);
  double gap = dist - r;
  if (gap > range) return false;
  out.gap = gap;
  out.normal = n;
  out.point = c - dist * n;
  out.velocity = velocity_at(out.point);
  return true;
}

void add_box_walls(std::vector<std::unique_ptr<Wall>>& walls, const Vec3& lo, const Vec3& hi, int material,
                   const std::string& prefix, bool open_top) {
  const char* names[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};
  for (int k = 0; k < 6; ++k) {
    if (open_top && k == 5) continue;
    int axis = k / 2;
    bool is_hi = k % 2;
    Vec3 p = is_hi ? hi : lo, n;
    n[axis] = is_hi ? -1.0 : 1.0;
    auto w = std::make_unique<PlaneWall>(p, n);
    w->name = prefix + names[k];
    w->material = material;
    w->set_time(0);
    walls.push_back(std::move(w));
  }
}

}  // namespace tiledem
