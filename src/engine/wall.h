// Walls as seen by the engine: "where is the surface nearest this granule, and how is it moving there".
// A wall is a distance query + a rigid motion + a material. Analytic planes and boxes live here;
// mesh walls (OpenVDB distance fields) implement the same contract in mesh_wall.h.
#pragma once
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "motion.h"
#include "vec3.h"

namespace tiledem {

// The wall surface point nearest a granule centre, all in the world frame.
struct SurfacePoint {
  double gap = 0;   // distance from the granule surface to the wall surface, m (negative: overlap)
  Vec3 normal;      // unit normal at the contact, pointing from the wall towards the granule centre
  Vec3 point;       // contact point on the wall surface, m
  Vec3 velocity;    // velocity of the wall material at `point`, m/s
};

class Wall {
 public:
  virtual ~Wall() = default;
  // Nearest surface point to a granule of radius `r` (m) centred at `c` (world frame, m), valid at the
  // time of the last set_time(). Returns false when the gap exceeds `range` (m). Must be thread-safe.
  virtual bool query(const Vec3& c, double r, double range, SurfacePoint& out) const = 0;
  // Move the wall to time t (s). The default follows `motion` if one is set.
  virtual void set_time(double t);
  // Internal state beyond the pose (servo controllers), for checkpoints.
  virtual void save_state(std::ostream&) const {}
  virtual void load_state(std::istream&) {}
  // Pose of the wall frame in the world frame at the last set_time().
  const RigidState& state() const { return state_; }
  // Largest speed of any wall point within `radius_m` of the wall origin, m/s (for the time-step check).
  double max_speed(double radius_m) const;

  std::string name;
  int material = 0;                         // index into the material table
  std::shared_ptr<const MotionProfile> motion;  // null: the wall stays where it was placed
  RigidState placement;                     // pose when there is no motion profile

  // Forces of the last step, accumulated by the engine (world frame).
  Vec3 force;    // total force on the wall, N
  Vec3 torque;   // total torque on the wall about its origin state().position, N m
  double pressure_area = 0;  // m^2: area used to report a mean pressure (0: none)

 protected:
  // Wall velocity at world point p from the rigid motion.
  Vec3 velocity_at(const Vec3& p) const {
    return state_.velocity + cross(state_.angular_velocity, p - state_.position);
  }
  RigidState state_;
  friend class Engine;  // restores state_ from checkpoints
};

// Infinite plane through `point` (wall frame) with unit normal `normal` (wall frame) pointing to the
// side where granules live. A granule on the other side is pushed back (it is "inside" the wall).
class PlaneWall : public Wall {
 public:
  PlaneWall(const Vec3& point, const Vec3& normal);
  bool query(const Vec3& c, double r, double range, SurfacePoint& out) const override;

 private:
  Vec3 point_, normal_;
};

// Inside of an axis-aligned box [lo, hi] (wall frame, m): six planes, granules live inside. The nearest
// of the six faces is the contact; a granule in a corner touches only the nearest face per query, so
// a box is normally added as six PlaneWalls (add_box_walls) to get corner contacts right.
void add_box_walls(std::vector<std::unique_ptr<Wall>>& walls, const Vec3& lo, const Vec3& hi,
                   int material, const std::string& name_prefix, bool open_top);

}  // namespace tiledem
