// The performance benchmark: a settled dense bed (the LAMMPS GRANULAR reference bed by default)
// stepped for a few thousand steps at 1 and 2 threads.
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
};

struct BenchResult {
  int threads = 0;
  double particle_steps_per_s = 0;     // median
  std::vector<double> samples;         // every repetition
};

struct BenchReport {
  std::int64_t granules = 0;
  double contacts_per_granule = 0;     // touching partners (granules) per granule, mean
  double packing_fraction = 0;         // of the bed below 0.8 of its height, away from walls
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
