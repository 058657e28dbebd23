// The performance benchmark: a settled dense bed (the LAMMPS GRANULAR reference bed by default), a
// pour (a falling column of granules landing in the box, the counterpart of LAMMPS's examples/pour)
// or the granules of a LAMMPS data file, stepped for a few thousand steps at 1 and 2 threads.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace tiledem {

struct BenchOptions {
  std::int64_t granules = 50544;   // bed size; 50544 = the LAMMPS reference bed
  std::int64_t steps = 2000;       // timed steps per repetition
  int repeats = 3;                 // repetitions per thread count (the median is reported)
  std::vector<int> threads{1, 2};
  bool rolling = false;            // EPSD rolling resistance on (mu_r = 0.1)
  std::string cache_dir;           // where settled beds are kept ("" : $HOME/.cache/tiledem)
  bool verbose = true;
  // The pour: `granules` spheres (the bed's sizes and physics) inserted at random at solid fraction
  // 0.15 in a column on the floor of the 40 x 40 mm box, all moving down at 1 m/s, released at once:
  // its bottom lands at once, the layers above land one after another while the bench is timed.
  bool pour = false;
  // Granules (positions, sizes, velocities) from a LAMMPS data file (atom_style sphere, SI units):
  // the walls are the box's four sides and its floor (zlo), with the bed's physics (lammps_data.h).
  std::string data_file;
  // Write the bed (or the pour's start) as a LAMMPS data file before timing it ("": none).
  std::string write_data;
};

struct BenchResult {
  int threads = 0;
  double particle_steps_per_s = 0;     // median (wall-clock)
  // The same per second of the process's CPU time (all threads), median: on a shared machine the
  // wall clock also counts the time other jobs held the CPU
  double cpu_particle_steps_per_s = 0;
  std::vector<double> samples;         // every repetition
  // Share of the timed loop spent in the neighbour section (displacement check, list rebuild, sort,
  // wall candidates), from the engine's timers: median over the repetitions, and builds per 1000 steps.
  double neighbour_share = 0;
  double builds_per_1000_steps = 0;
};

struct BenchReport {
  std::int64_t granules = 0;
  std::string source;                  // "settled bed", "pour" or the data file
  double contacts_per_granule = 0;     // touching partners (granules) per granule, mean, at the start
  double contacts_per_granule_end = 0; // the same after the first repetition's timed steps
  double kinetic_energy_start = 0;     // J, of the timed start (before the warm-up)
  double kinetic_energy_end = 0;       // J, after the first repetition's timed steps
  std::int64_t granules_end = 0;       // granules left after the first repetition (the domain removes leavers)
  double packing_fraction = 0;         // of the bed below 0.8 of its height, away from walls (settled bed only)
  double bytes_per_granule = 0;        // engine arrays (capacity) per granule
  double settle_seconds = 0;           // time to build or load the bed, s
  std::vector<BenchResult> results;
  // FNV-1a of the engine state after the first repetition's timed steps. Every repetition must end
  // in the same state, whatever its thread count (the engine's determinism, checked on the
  // benchmark bed itself).
  std::uint64_t fingerprint = 0;
  bool deterministic = true;
};

// Builds (or loads from the cache) the settled bed, then times it. Prints progress when verbose.
BenchReport run_bench(const BenchOptions& opt);

}  // namespace tiledem
