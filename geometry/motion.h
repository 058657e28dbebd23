// Rigid motion profiles: plain functions of time giving pose and velocities (world frame, SI units).
// Kinds: fixed pose, waypoints with interpolation, a CSV table, periodic oscillation, free expressions
// in t (muparser). Velocities are consistent with positions (analytic derivatives where the profile
// has them, exact derivatives of the interpolant otherwise).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "vec3.h"

namespace tiledem {

// Pose and velocities of a rigid body at one instant, world frame.
struct RigidState {
  Vec3 position;          // m: where the body-frame origin is
  Quat orientation;       // body frame -> world frame
  Vec3 velocity;          // m/s: velocity of the body-frame origin
  Vec3 angular_velocity;  // rad/s
  // Map a body-frame point to the world frame.
  Vec3 to_world(const Vec3& p_body) const { return position + orientation.rotate(p_body); }
  Vec3 to_body(const Vec3& p_world) const { return orientation.inverse_rotate(p_world - position); }
};

class MotionProfile {
 public:
  virtual ~MotionProfile() = default;
  // State at time t (s).
  virtual RigidState at(double t) const = 0;
  // Largest linear speed of the origin over the profile, m/s (for time-step and skin checks); may be
  // an upper bound.
  virtual double max_speed() const = 0;
};

}  // namespace tiledem
