// Everything a case file can say, as plain structs (SI units). The YAML case parser (src/app/case_file)
// fills these; the runner hands the engine its own small parts (contact_params.h, sieve.h). Field
// comments give the unit and the case-file key.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "contact_params.h"
#include "fluid.h"
#include "sieve.h"
#include "vec3.h"

namespace tiledem {

// ---- Granules ------------------------------------------------------------------------------------

// One granule of a `kind: list` source (SI units, world frame).
struct GranuleSpec {
  Vec3 position_m;
  double radius_m = 0;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;
  std::string material;                // its material (the source's when the entry names none)
  std::string where;                   // "file:line" of the entry, for messages
};

// Where and how granules enter.
struct SourceConfig {
  std::string name;                    // referred to by fill stages
  std::string material;                // granule material name
  // kind: list: these granules, inserted all at once at start_s (the random-placement keys unused)
  bool list = false;
  std::vector<GranuleSpec> granules;
  std::string granules_file;           // the CSV they came from ("" : inline), resolved path
  Vec3 region_lo, region_hi;           // box region to fill, m (world frame)
  bool vertical_cylinder = false;      // shape: cylinder: the vertical cylinder inscribed in the box
  std::int64_t count = 0;              // number of granules (or use mass_kg)
  double mass_kg = 0;                  // total mass to insert (if count == 0)
  double packing_fraction = 0.3;       // max solid fraction of the insertion region (random placement)
  Vec3 velocity;                       // initial velocity, m/s
  double start_s = 0;                  // start time of the stage-relative insertion, s
  bool allow_empty = false;            // allow_empty: a fill stage in which it inserts nothing is not an error
  std::uint64_t seed = 12345;          // random seed of this source
  std::string follows;                 // a wall's name: the region moves with that wall's translation and the
                                       // granules start with its velocity added (a hopper over a feed shoe);
                                       // "": the region stays where it is given
};

// ---- Walls ---------------------------------------------------------------------------------------

// A motion profile as written in the case; geometry/motion_profiles builds the MotionProfile.
struct MotionConfig {
  std::string kind = "fixed";  // fixed | waypoints | table | oscillation | expression | servo | servo_hold
  // (the case kind `stroke`, the feed-shoe cycle: stroke_m, speed_m_s, dwell_s, return_speed_m_s,
  // start_s, is read as linear `waypoints`: times [start, +stroke/speed, +dwell, +stroke/return],
  // positions [0, d stroke, d stroke, 0] in m, d the unit direction; see schema.cpp)
  // waypoints: times (s) and positions (m) / rotation angles (rad, about `axis`); interpolation linear
  // or cubic (C1 Hermite through the points).
  std::vector<double> times_s;
  std::vector<Vec3> positions_m;
  std::vector<double> angles_rad;
  std::string interpolation = "linear";
  std::string table_file;  // table: CSV with columns t_s,x_m,y_m,z_m[,angle_rad]
  // oscillation: position = amplitude * sin(2 pi f t + phase) along `direction`
  Vec3 direction{1, 0, 0};
  double amplitude_m = 0, frequency_hz = 0, phase_rad = 0;
  // expression: muparser expressions in t (s) for x, y, z (m) and angle (rad)
  std::array<std::string, 3> position_expr{"0", "0", "0"};
  std::string angle_expr = "0";
  Vec3 axis{0, 0, 1};   // rotation axis for angles (world frame = body frame at rest)
  Vec3 pivot;           // rotation centre, m, world frame at rest (= the body frame: see docs/walls.md)
  // servo: move along `direction` at speed_m_s until the wall force (or pressure) reaches a target,
  // then reverse between the two targets for `cycles` cycles.
  double speed_m_s = 0;
  double target_high = 0, target_low = 0;  // N, or Pa when pressure_area_m2 > 0
  int cycles = 0;
  // servo approach (approach_speed_m_s > 0): advance at this speed (m/s) until the load reaches
  // approach_until (N, or Pa when pressure_area_m2 > 0), then start the cycles
  double approach_speed_m_s = 0;
  double approach_until = 0;
  // servo_hold: hold the load at hold_target (N, or Pa when pressure_area_m2 > 0) by moving along
  // `direction` at up to speed_m_s (max_speed_m_s), v = speed * clamp((target - load) / (band target))
  double hold_target = 0;
  double hold_band = 0.1;      // band_percent / 100
};

struct WallConfig {
  std::string name;
  std::string kind = "plane";     // plane | box | cylinder | mesh
  std::string material;
  // plane: point and normal (towards the granules); box: lo, hi corners (granules inside)
  Vec3 point, normal{0, 0, 1}, lo, hi;
  // cylinder: a point of the axis (m), the axis direction, the radius (m); granules inside
  Vec3 center, axis{0, 0, 1};
  double radius_m = 0;
  bool open_top = false;          // box without its +z face
  // mesh
  std::string file;               // STL/OBJ/PLY path, relative to the case file
  double scale = 1.0;             // multiply mesh coordinates (e.g. 0.001 for mm)
  Vec3 translation_m;
  Vec3 rotation_axis{0, 0, 1};
  double rotation_deg = 0;
  bool shell = false;             // open surface with thickness
  double shell_thickness_m = 0;
  double voxel_m = 0;             // 0: derived from the smallest granule radius
  double pressure_area_m2 = 0;    // area for the reported mean pressure (punch face)
  MotionConfig motion;
};

// ---- Run control ---------------------------------------------------------------------------------

// Parameters of one stage or observer kind (src/app/stages/, src/app/observers/), read by the kind.
struct StageParams {
  virtual ~StageParams() = default;
};
struct ObserverParams {
  virtual ~ObserverParams() = default;
};

struct StageConfig {
  std::string name;
  std::string kind = "settle";   // a stage kind of the registry (stage_kinds())
  double duration_s = 0;         // run for this long, s (0: until the stop criterion)
  double max_duration_s = 0;     // upper bound with a stop criterion, s
  double min_duration_s = 0;     // the stop criterion is not judged before this, s (0: from the first check)
  double ke_per_granule_j = 0;   // stop when the mean kinetic energy per granule drops below this, J
  std::vector<std::string> walls;  // walls that follow their motion during this stage
  // Every contact pair's normal stiffness during this stage, N/m (linear law; the time step follows
  // it); after the stage the pairs' own stiffness returns. Unset: the pairs' own.
  std::optional<double> kn_n_m;
  // servo_target_Pa: the load target (Pa) of every `servo_hold` wall the stage names, from the stage's
  // start on (it stays after the stage). Unset: the target is left as it is.
  std::optional<double> servo_target_pa;
  std::shared_ptr<const StageParams> params;  // the kind's own keys
};

// One output of a run (an observer kind of the registry, observer_kinds()), with its cadence.
struct ObserverConfig {
  std::string kind;
  double every_s = 0;            // simulated-time interval, s (0: the kind's default)
  std::int64_t every_steps = 0;  // step interval (0: use every_s)
  std::shared_ptr<const ObserverParams> params;  // the kind's own keys
};

struct OutputConfig {
  std::string dir = "out";
  double vtk_every_s = 0;        // 0: only at stage ends
  double csv_every_s = 0;        // 0: every 1000 steps
  double checkpoint_every_s = 0; // 0: none
  // The observers of the run: the standard ones from the keys above (timeseries, vtk, checkpoint,
  // summary, wall_plots, section_picture), replaced or joined by the case's `observers` list.
  std::vector<ObserverConfig> observers;
};

struct TimeStepConfig {
  double safety = 0.05;          // dt = safety * t_c (contact time of the stiffest, lightest pair)
  std::optional<double> dt_s;    // explicit time step, s (refused above the stability limit)
  double hertz_impact_speed_m_s = 1.0;  // Hertz: impact speed used to estimate t_c
};

struct NeighbourConfig {
  std::optional<double> skin_m;  // Verlet skin, m (default 0.1 x smallest diameter)
  int sort_every = 1;            // spatially sort granules every N list rebuilds (0: never)
};

struct CaseConfig {
  std::string file;              // the case file, for messages
  std::vector<MaterialConfig> materials;
  std::vector<PairConfig> pairs;
  ContactLawConfig law;
  SieveCurve sieve;
  std::vector<SourceConfig> sources;
  std::vector<WallConfig> walls;
  std::vector<StageConfig> stages;
  OutputConfig output;
  TimeStepConfig time_step;
  NeighbourConfig neighbour;
  Vec3 gravity{0, 0, -9.81};     // m/s^2
  // air: the gas's drag and buoyancy on the granules (src/engine/fluid.h; drag none: vacuum). Its
  // coarse_grain is set by the scale transform.
  AirConfig air;
  Vec3 domain_lo{-1, -1, -1}, domain_hi{1, 1, 1};  // granules leaving this box are removed, m
  std::uint64_t seed = 1;
  // scale.coarse_grain: alpha = simulated / real granule diameter (1: none). A loaded case has had the
  // transform applied (src/app/scale.h): its sizes, stiffnesses, damping and counts are the simulated ones.
  double coarse_grain = 1.0;
  bool scaled = false;           // the coarse-graining transform has been applied
};

}  // namespace tiledem
