// `tiledem calibrate DATASET... --params key.path=[lo,hi] ... --out DIR [--budget N] [--jobs N]
// [--seeds S1,S2,...]`: fits the declared parameters of the cases to every measured dataset at once
// (dataset.h), each observable weighted by its uncertainty (docs/datasets.md).
//
// Simulations are expensive, so the fit runs on surrogates (surrogate.h):
//  1. a maximin Latin hypercube of design points in the parameter box, from a fixed seed (--design-seed);
//  2. at each point every dataset's case with its overrides and the point's values (and each --seeds
//     value), as independent runs through the sweep's job runner (sweep.h): one folder each under
//     DIR/runs/<dataset>/, resumable (a completed run is not redone);
//  3. one Gaussian-process surrogate per channel (a metric, or one measured point of a curve) on the
//     completed runs, the weighted misfit minimised on them, its Hessian giving the covariance;
//  4. a second batch near the minimum (the minimum itself and a Latin hypercube in a box of three
//     standard deviations around it; --refine 0 leaves it out), then the fit again on all runs.
// A run that fails, is refused or passes --run-timeout is recorded (DIR/runs.csv, calibration.json)
// and left out of the surrogates; the second batch takes its place in the budget. The calibration
// stops only on bad input (exit 2, nothing run), on data that the first completed run shows to be
// wrong (a deferred metric or column it does not give: exit 2), or when a channel has too few
// completed runs for a surrogate (exit 3).
//
// Outputs in DIR: calibration.json (parameters with standard deviations, correlations, covariance,
// chi^2, per-channel residuals normalised by the uncertainty with their control variables, the
// surrogates, every run and the simulations spent), report.md, runs.csv, and per parameter
// misfit_<k>.png (chi^2 along the parameter through the minimum, the runs as points) and
// residuals_<k>.png (each channel's normalised residual along it).
#pragma once
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "jobs.h"

namespace tiledem {

// One `--params key.path=[lo,hi]` (or `key.path=log[lo,hi]`: designed and fitted in log(value),
// lo > 0).
struct CalibrationParameter {
  std::string arg;   // as given
  std::string key;   // `pairs.0.friction`
  double lo = 0, hi = 1;
  bool log = false;
  // The value at unit-cube coordinate u in [0, 1], and back.
  double value(double u) const;
  double unit(double value) const;
  // d value / d u at u.
  double slope(double u) const;
  // `key=value` for --set (value_text(value)).
  std::string setting(double value) const;
};

// A value for a --set argument: the shortest text that reads back to the same double.
std::string value_text(double v);
// Letters, digits and `._-` kept, the rest `_` (folder and column names).
std::string safe_name(const std::string& s);

// Split a `--params` argument. Throws CaseError naming it (no `=`, no key, not `[lo,hi]`, lo >= hi,
// a bound that is not a finite number, log with lo <= 0).
CalibrationParameter parse_calibration_parameter(const std::string& arg);

// jobs, threads, run_timeout_s, exe: JobSettings (jobs.h).
struct CalibrateOptions : JobSettings {
  std::vector<std::string> datasets;   // folders (or dataset.yaml files)
  std::vector<std::string> params;     // key.path=[lo,hi]
  std::string out_dir;
  int budget = 0;                      // design points (each runs every dataset and seed); 0: points_per_param
                                       // per parameter
  int points_per_param = 10;           // the budget per parameter when `budget` is 0
  double refine = 1.0 / 3.0;           // share of the budget for the second batch (0: none)
  std::vector<std::string> seeds;      // case `seed` values run at every point (empty: the cases' own)
  std::uint64_t design_seed = 1;       // the Latin hypercubes' seed
  bool plots = true;                   // the PNGs of DIR (gnuplot)
  std::vector<std::string> extra_set;  // `key=value` overrides added to every dataset's (tiledem loop:
                                       // the effect it adds)
};

// The command. Never throws; returns the exit status: 0 fitted, 2 bad input or bad data (nothing run,
// or stopped after the first run), 3 too few completed runs to fit, 130 interrupted (run it again to
// continue).
int run_calibrate_command(const CalibrateOptions& opt, std::ostream& log);

}  // namespace tiledem
