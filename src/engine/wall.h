// Walls as seen by the engine: "where is the surface nearest this granule, and how is it moving there".
// One wall type: a shape in its body frame (a subclass: PlaneWall, CylinderWall here, MeshWall in
// mesh_wall.h, a box is six PlaneWalls) + a rigid motion (WallMotion: none, a scripted profile, or a
// servo that reads the wall's load, src/app/servo.h) + a material + a name. The engine moves every
// wall with set_time() before each force pass and leaves the force and torque of the step on it
// (set_load); a motion reads that load at the next step. Case-file keys and frames: docs/walls.md.
#pragma once
#include <iosfwd>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "motion.h"
#include "sdf_cell.h"
#include "vec3.h"

namespace tiledem {

// The wall surface point nearest a granule centre, all in the world frame.
struct SurfacePoint {
  double gap = 0;   // distance from the granule surface to the wall surface, m (negative: overlap)
  Vec3 normal;      // unit normal at the contact, pointing from the wall towards the granule centre
  Vec3 point;       // contact point on the wall surface, m
  Vec3 velocity;    // velocity of the wall material at `point`, m/s
};

// What a wall query leaves for the next step of the same granule and wall (Wall::query_memo): a lower
// bound on the distance from the granule centre to the wall surface and the body-frame centre it holds
// at, and for a distance-field wall the interpolation cell the last sample read. The engine keeps one
// per wall candidate (one cache line, read in order) and starts it afresh at every list build.
struct alignas(64) WallMemo {
  SdfCell cell;                  // MeshWall: the cell of the last sample (geometry/sdf_cell.h)
  float bx = 0, by = 0, bz = 0;  // the centre in the wall's body frame at the last sample (float), m
  // Distance from (bx, by, bz) to the surface, at least (m): the sampled distance less the float
  // rounding of the stored centre, rounded down; -inf: no bound (no sample yet, contact, or no sample)
  float dist = -std::numeric_limits<float>::infinity();
};

// What a wall motion sees at one step.
struct MotionInput {
  double t_s = 0;          // simulated time the pose is wanted for, s
  double clock_s = 0;      // the wall's motion clock at t_s: the time its stages have run so far, s
  bool active = false;     // a stage names the wall now (its clock runs)
  Vec3 force_N;            // force the granules put on the wall at the previous step, N (world frame)
  RigidState placement;    // the wall's rest pose (Wall::placement())
  RigidState previous;     // the wall's pose at the previous step
};

// How a wall moves. A motion gives the pose of the wall's body frame at each step; it may keep state
// (a servo), saved in checkpoints. Implementations: ScriptedMotion (below), ServoMotion (src/app/servo.h).
class WallMotion {
 public:
  virtual ~WallMotion() = default;
  // The pose (world frame) at in.t_s. Called once per step with increasing t_s, and again with the
  // same t_s when the placement changes (then it must not change the motion's state).
  virtual RigidState advance(const MotionInput& in) = 0;
  // A copy with the same settings and state (the faces of a moving box each get one).
  virtual std::unique_ptr<WallMotion> clone() const = 0;
  // Whether the motion ends by itself (a servo after its cycles), and whether it has.
  virtual bool has_end() const { return false; }
  virtual bool finished() const { return false; }
  // A new load target for a motion that holds one (a constant-load servo; N, or Pa with the wall's
  // pressure area); false when the motion has none. Throws std::invalid_argument for a bad target.
  virtual bool set_load_target(double target) { (void)target; return false; }
  // One line for the end of a stage, naming `wall` ("" when there is nothing to say).
  virtual std::string report(const std::string& wall) const { (void)wall; return ""; }
  // Numbers for summary.json, as prefix + "_name" (nothing by default).
  virtual void metrics(const std::string& prefix, std::map<std::string, double>& out) const {
    (void)prefix, (void)out;
  }
  // Kind tag for checkpoints (a checkpoint of a different case is refused) and the state beyond it.
  virtual char kind() const = 0;
  virtual void save(std::ostream&) const {}
  virtual void load(std::istream&) {}
};

// A motion that follows a MotionProfile (geometry/motion_profiles.h) at the wall's motion clock: the
// pose is profile(clock); while the wall is not active the pose holds with zero velocities.
class ScriptedMotion : public WallMotion {
 public:
  // Throws std::invalid_argument on a null profile.
  explicit ScriptedMotion(std::shared_ptr<const MotionProfile> profile);
  RigidState advance(const MotionInput& in) override;
  std::unique_ptr<WallMotion> clone() const override { return std::make_unique<ScriptedMotion>(profile_); }
  char kind() const override { return 's'; }
  const MotionProfile& profile() const { return *profile_; }

 private:
  std::shared_ptr<const MotionProfile> profile_;
};

class Wall {
 public:
  virtual ~Wall();
  Wall(const Wall&) = delete;
  Wall& operator=(const Wall&) = delete;

  // ---- Shape ----
  // Nearest surface point to a granule of radius `r` (m) centred at `c` (world frame, m), at the pose
  // of the last set_time(). Returns false when the gap exceeds `range` (m). Thread-safe.
  virtual bool query(const Vec3& c, double r, double range, SurfacePoint& out) const = 0;
  // query() for a granule the engine asks about at every step (a wall candidate), with `memo` kept by
  // the caller for this granule and wall between calls (start it as WallMemo{}). The answer and `out`
  // are those of query(); a wall whose distance is Lipschitz in the body-frame position may give the
  // answer "no contact" without sampling its shape, when the centre has moved too little since a
  // sample that found it far from the wall (then `skipped` is true; `out` is left as it was). The
  // default: query() every time. MeshWall skips (its bound: mesh_wall.h). Planes and cylinders give
  // exact distances, 1-Lipschitz, so the same skip would be exact for them too, but their query is a
  // dot product or two, cheaper than the check: they keep the default.
  virtual bool query_memo(const Vec3& c, double r, double range, SurfacePoint& out, WallMemo& memo,
                          bool& skipped) const {
    (void)memo;
    skipped = false;
    return query(c, r, range, out);
  }

  // True when the gap is 1-Lipschitz per body-frame axis (|change| <= the L1 norm of the body-frame
  // move) rather than in the Euclidean norm: the trilinear sample of a voxel distance field. The
  // neighbour-list rebuild bounds a wall's move in that norm (wall_motion_bound, engine.h).
  virtual bool gap_lipschitz_per_axis() const { return false; }

  // ---- Identity ----
  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  int material() const { return material_; }  // index into the material table
  void set_material(int m) { material_ = m; }

  // ---- Motion ----
  // The motion (null: the wall stays at its placement). Resets the pose to the motion's start.
  void set_motion(std::unique_ptr<WallMotion> motion);
  const WallMotion* motion() const { return motion_.get(); }
  bool moving() const { return motion_ != nullptr; }
  // Rest pose (world frame): the pose of a wall without motion, and where a servo starts (a scripted
  // motion gives the whole pose itself and does not use it). Default: the identity (body frame = world
  // frame). Throws std::logic_error while the wall is active.
  void set_placement(const RigidState& pose);
  const RigidState& placement() const { return placement_; }
  // Move the wall to simulated time t (s): the engine calls it before every force pass.
  void set_time(double t_s);
  // Start or stop the wall's motion clock at simulated time t_s (s): the clock runs only while a
  // stage names the wall (cases/README.md). No effect on the pose of a wall without a motion.
  void set_active(bool active, double t_s);
  bool active() const { return active_; }
  // The wall's motion time (s) at simulated time t_s (s): the time its stages have run so far.
  double clock_s(double t_s) const { return active_ ? clock0_ + (t_s - t_on_) : clock0_; }
  bool motion_has_end() const { return motion_ && motion_->has_end(); }
  bool motion_finished() const { return motion_ && motion_->finished(); }
  // Set the load target of the wall's motion (WallMotion::set_load_target): false without one.
  bool set_motion_target(double target) { return motion_ && motion_->set_load_target(target); }
  std::string motion_report() const { return motion_ ? motion_->report(name_) : std::string(); }
  void motion_metrics(const std::string& prefix, std::map<std::string, double>& out) const {
    if (motion_) motion_->metrics(prefix, out);
  }

  // ---- Pose and load ----
  // Pose of the body frame in the world frame at the last set_time().
  const RigidState& state() const { return state_; }
  // Force (N) and torque about the body origin state().position (N m) the granules put on the wall at
  // the last step, world frame. The engine sets them after each step (tests may too).
  const Vec3& force() const { return force_; }
  const Vec3& torque() const { return torque_; }
  void set_load(const Vec3& force_N, const Vec3& torque_Nm) { force_ = force_N, torque_ = torque_Nm; }
  // Area (m^2) and body-frame unit normal (from the face towards the granules; zero: none) for the
  // mean pressure. Throws std::invalid_argument for a negative or non-finite area.
  void set_pressure_face(double area_m2, const Vec3& normal_body);
  double pressure_area() const { return pressure_area_; }
  const Vec3& pressure_normal() const { return pressure_normal_; }
  // Mean pressure on the wall, Pa: -dot(F, n) / area with n the pressure normal at the current pose,
  // |F| / area without a normal, 0 without an area.
  double pressure_pa() const;
  // Largest speed of any wall point within `radius_m` of the wall origin, m/s (for time-step checks).
  double max_speed(double radius_m) const;

  // ---- Checkpoints ----
  // Pose, load, clock and motion state (binary, host byte order); load_state() of a wall built from
  // the same case restores exactly what save_state() wrote. A wall without a motion writes its pose
  // and load only.
  void save_state(std::ostream& out) const;
  void load_state(std::istream& in);

 protected:
  Wall() = default;
  // Called whenever state() changes: shapes cache what their queries need in the world frame.
  virtual void pose_changed() {}
  // Wall velocity at world point p from the rigid motion.
  Vec3 velocity_at(const Vec3& p) const {
    return state_.velocity + cross(state_.angular_velocity, p - state_.position);
  }

 private:
  // The motion's pose at t_s (s), as active or not.
  void move_to(double t_s, bool active);
  void set_state(const RigidState& s) {
    state_ = s;
    pose_changed();
  }
  std::string name_;
  int material_ = 0;
  std::unique_ptr<WallMotion> motion_;
  RigidState placement_, state_;
  Vec3 force_, torque_;
  double pressure_area_ = 0;
  Vec3 pressure_normal_;
  bool active_ = false;
  double clock0_ = 0;  // motion clock at the last activation (while stopped: its frozen value), s
  double t_on_ = 0;    // simulated time of the last activation, s
  double t_last_ = 0;  // simulated time of the last set_time(), s
};

// Infinite plane through `point` (body frame, m) with unit normal `normal` (body frame) pointing to the
// side where granules live. A granule on the other side is pushed back (it is "inside" the wall).
class PlaneWall : public Wall {
 public:
  // Throws std::invalid_argument for a zero or non-finite normal.
  PlaneWall(const Vec3& point, const Vec3& normal);
  bool query(const Vec3& c, double r, double range, SurfacePoint& out) const override {
    const double dist = dot(c - p_world_, n_world_);
    const double gap = dist - r;
    if (gap > range) return false;
    out.gap = gap;
    out.normal = n_world_;
    out.point = c - dist * n_world_;
    out.velocity = velocity_at(out.point);
    return true;
  }
  const Vec3& point() const { return point_; }
  const Vec3& normal() const { return normal_; }

 protected:
  void pose_changed() override;

 private:
  Vec3 point_, normal_;      // body frame
  Vec3 p_world_, n_world_;   // at the current pose
};

// The inside of a circular cylinder of radius `radius_m` (m), infinite along its axis: the line through
// `center` (body frame, m) along `axis` (body frame, any length > 0). Granules live inside (a die bore,
// a drum). The contact point is the nearest point of the cylinder surface, the normal points towards
// the axis; a centre exactly on the axis takes a fixed radial direction.
class CylinderWall : public Wall {
 public:
  // Throws std::invalid_argument for a radius that is not > 0 or a zero axis.
  CylinderWall(const Vec3& center, const Vec3& axis, double radius_m);
  bool query(const Vec3& c, double r, double range, SurfacePoint& out) const override;
  double radius_m() const { return radius_; }
  const Vec3& center() const { return center_; }
  const Vec3& axis() const { return axis_; }  // unit, body frame

 protected:
  void pose_changed() override;

 private:
  Vec3 center_, axis_, ref_;  // body frame; ref_: unit radial direction used on the axis
  double radius_;
  Vec3 c_world_, a_world_, ref_world_;
};

// Inside of an axis-aligned box [lo, hi] (body frame, m) as six PlaneWalls (five with open_top), named
// name_prefix + xlo, xhi, ylo, yhi, zlo, zhi; each has one contact per granule, so corners are exact.
void add_box_walls(std::vector<std::unique_ptr<Wall>>& walls, const Vec3& lo, const Vec3& hi,
                   int material, const std::string& name_prefix, bool open_top);

}  // namespace tiledem
