// Measured datasets for `tiledem calibrate` (docs/datasets.md). A dataset is a folder holding
// `dataset.yaml`: the case file it measures (a path relative to the folder), the `--set` overrides of
// that case for this measurement, the conditions of the measurement (`controls`) and its observables
// with units and standard uncertainties. An observable is a summary.json metric of the run
// (`compression_E_Pa`, `phi_lin_deg`) or a curve: two columns of a CSV file that the run writes (e.g.
// `timeseries.csv`), compared at the measured x values, the measured points in a CSV file beside
// dataset.yaml (`x,y,uncertainty` under the run's own column names).
//
// Loading checks everything before anything runs: the YAML against dataset_schema() (types, unknown
// keys with the nearest valid one, missing units), the case and its overrides (the case loader's own
// checks), the units against the metric's or column's unit suffix, the points file (bad numbers, an
// empty curve) and the metric and column names against what the case's observers declare they write
// (ObserverOutputs). A name that no declared output gives is refused; one that an undeclared observer
// kind may give is kept in `deferred` and checked after the first run (check_run_outputs). Every
// problem is reported at once as `file:line:col: key.path: message`.
//
// Channels: every scalar comparison of a dataset (a metric, or one measured point of a curve) with its
// measured value, its uncertainty and its control variables, the unit of the residuals that the
// calibration reports (and that a trace of missing effects will read).
#pragma once
#include <map>
#include <string>
#include <vector>

#include "case_config.h"
#include "schema.h"

namespace tiledem {

// One measured point of a curve: x and y in the SI units of the run's columns, y's standard
// uncertainty (same unit); `line` of the points file.
struct CurvePoint {
  double x = 0, y = 0, uncertainty = 0;
  int line = 0;
};

struct Observable {
  std::string name;          // unique within the dataset (a metric's name when not given)
  int line = 0;              // where it starts in dataset.yaml
  std::string source;        // where the number comes from, if it differs from the dataset's
  std::string unit;          // SI unit as written (`Pa`, `deg`, `1` for none)
  std::string branch;        // `loading`, `unloading` or "" (the branch of a load cycle it measures)
  // A metric
  std::string metric;        // summary.json `metrics` key ("" for a curve)
  double value = 0;          // measured, SI (unit)
  double uncertainty = 0;    // standard uncertainty, same unit, > 0
  // A curve
  std::string file;          // the run's CSV, relative to its folder (`timeseries.csv`)
  std::string x_column, y_column;
  std::string points_file;   // the measured points, absolute path
  std::vector<CurvePoint> points;

  bool is_curve() const { return metric.empty(); }
};

// A named condition of the measurement (`sigma_n_Pa: 4000`): SI, unit from the name's suffix.
struct Control {
  std::string name;
  double value = 0;
};

struct Dataset {
  std::string dir;                    // the folder, as given
  std::string file;                   // its dataset.yaml, as given (for messages)
  std::string name;                   // `name`, or the folder's name
  std::string description, source;
  std::string case_file;              // as written in dataset.yaml
  std::string case_path;              // resolved against the folder
  std::vector<std::string> overrides; // `set`: key.path=value each
  std::vector<Control> controls;
  std::vector<Observable> observables;
  // Metric and curve-column names that the case's declared outputs neither give nor rule out,
  // `metric NAME` or `FILE:COLUMN`: checked against the first completed run (check_run_outputs).
  std::vector<std::string> deferred;
};

// What a case's observers and the runner declare they write (ObserverKind::outputs,
// runner_metric_patterns): metric-name patterns and, per CSV file, column patterns.
struct DeclaredOutputs {
  std::vector<std::string> metrics;                      // patterns (file_name_matches)
  std::map<std::string, std::vector<std::string>> csv;   // file -> column patterns
  std::vector<std::string> undeclared_kinds;             // observer kinds without ObserverKind::outputs
};
DeclaredOutputs declared_outputs(const CaseConfig& cfg);

// The schema of dataset.yaml (the generic validator checks a file against it).
const SchemaNode& dataset_schema();

// Load the dataset at `path` (its folder, or its dataset.yaml). Throws CaseError with every problem,
// each naming dataset.yaml (or the points file, or the case file) with line and key.
Dataset load_dataset(const std::string& path);

// The same from the text of dataset.yaml; `dir` is the folder that relative paths start from,
// `file` the name for messages.
Dataset load_dataset_from_string(const std::string& yaml, const std::string& file, const std::string& dir);

// The `unit` of a dataset as the unit of a key suffix writes it ("Pa", "deg" -> "degree", "N_m" ->
// "N/m", "N/m" -> "N/m", "1" and "" -> ""); "?" when it is none of them.
std::string normalise_unit(const std::string& unit);

// One scalar comparison: a metric, or one point of a curve.
struct Channel {
  std::size_t dataset = 0, observable = 0;
  int point = -1;                            // the curve point (-1: a metric)
  std::string id;                            // `dataset/observable` or `dataset/observable@x=0.01`
  std::string unit;                          // SI, as the dataset writes it
  double measured = 0, uncertainty = 0;
  std::map<std::string, double> controls;    // the dataset's controls, and the curve's x column
};

// Every channel of `datasets`, in order (dataset, observable, point).
std::vector<Channel> dataset_channels(const std::vector<Dataset>& datasets);

// The simulated values of dataset `ds`'s channels (in dataset_channels' order for this dataset) from
// a completed run: its summary.json `metrics` and the CSV files of its folder `run_dir`. A curve is
// interpolated linearly in its x column at the measured x (rows where either column is not finite are
// left out; x must be monotonic over the rest). NaN for a value that cannot be had, with the reason in
// `why` (one line per value).
std::vector<double> simulated_values(const Dataset& ds, const std::string& run_dir,
                                     const std::map<std::string, double>& metrics, std::vector<std::string>& why);

// The deferred names of `ds` checked against a completed run (its metrics and its CSV headers): one
// problem per name the run does not give, naming dataset.yaml, the observable's line and what the run
// does give (the nearest name). Empty: all there.
std::vector<CaseProblem> check_run_outputs(const Dataset& ds, const std::string& run_dir,
                                           const std::map<std::string, double>& metrics);

}  // namespace tiledem
