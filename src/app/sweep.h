// `tiledem sweep CASE --set key.path=v1,v2,... [--set ...] --jobs N --out DIR`: the cartesian product
// of the value lists, each combination an independent `tiledem run CASE --set key.path=v ... --out
// DIR/<run folder>` in a child process (at most N at a time, each on --threads threads, 1 by default),
// then DIR/sweep.csv with one row per run: the set values, the status, the error of a failed run and
// every summary.json `metrics` key (the union over the runs; empty where a run has none).
//
// Every combination is loaded (schema and semantic checks, overrides.h) before anything runs. A run
// whose summary.json says "completed" is not redone; a failed or interrupted one is run again, with
// --restart from its checkpoint when it has one. A failing run does not stop the sweep; the exit status
// is 0 when every run completed, 3 when one failed, 130 when the sweep was interrupted (SIGINT/SIGTERM
// are passed on to the runs, which checkpoint and stop; a second one stops them at once), 2 on bad input.
// Each run's stdout and stderr go to <run folder>/run.log.
#pragma once
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace tiledem {

// One `--set key.path=v1,v2,...` of a sweep.
struct SweepAxis {
  std::string arg;                  // as given
  std::string key;                  // `pairs.0.kn_N_m`
  std::vector<std::string> values;  // `400`, `800`
};

// Split `text` at the commas that are outside brackets, braces and quotes: `1,[0,0,1],"a,b"` gives
// `1`, `[0,0,1]`, `"a,b"` (each trimmed of surrounding blanks). Throws std::invalid_argument on an
// unbalanced bracket or quote.
std::vector<std::string> split_values(const std::string& text);

// Split a sweep's `--set` argument. Throws CaseError naming it (no `=`, no key, an empty value in the
// list, unbalanced brackets).
SweepAxis parse_sweep_axis(const std::string& arg);

// The cartesian product: one `key=value` list per run, in the order of the axes; the first axis varies
// slowest. No axes: one run without overrides.
std::vector<std::vector<std::string>> sweep_product(const std::vector<SweepAxis>& axes);

// The folder of one run: its `key=value` settings of the axes that have more than one value, joined by
// `,`, with every character other than letters, digits and `._-=,+` made `_`
// (`pairs.0.kn_N_m=400,seed=3`); `run` when there are none. Names over 96 characters are cut and end
// in `~` and 8 hex digits of the settings' hash, as are names that two runs would share.
std::vector<std::string> run_folder_names(const std::vector<SweepAxis>& axes,
                                          const std::vector<std::vector<std::string>>& runs);

// What one run left: from its summary.json, else from its exit code and log.
struct SweepRun {
  std::string folder;                   // name under the sweep's folder (may hold a `/`)
  std::string case_path;                // the case file of this run ("": SweepOptions::case_path)
  std::vector<std::string> values;      // one per axis
  std::vector<std::string> settings;    // `key=value`, the --set arguments of the run
  std::string status;                   // completed | failed | timed out | interrupted | stopped | running | not run
  std::string message;                  // the error of a failed run ("" when none)
  std::map<std::string, double> metrics;
  bool skipped = false;                 // completed before this sweep started
  int exit_code = -1;                   // of the child (-1: not run now)
  double wall_s = 0;                    // wall-clock time of the child, s
};

// Read <dir>/summary.json into `run` (status, message, metrics); false when there is none or it
// cannot be read.
bool read_run_summary(const std::string& dir, SweepRun& run);

// The last line of <dir>/run.log that starts with `tiledem: error:` or, failing that, the last
// non-empty line that is not a progress line ("" when there is no log).
std::string error_from_log(const std::string& dir);

// The text of sweep.csv: columns `run`, one per axis key, `status`, `error`, then every metric key of
// any run in sorted order (empty where a run lacks it). Fields with a comma, quote or line break are
// quoted (RFC 4180).
std::string sweep_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs);

// Warnings for axes whose value changed nothing: two completed runs that differ in the value of one
// axis only and wrote exactly the same metrics (every one, bit for bit). Such a key has no effect in
// this case (e.g. the top-level `seed` when every source sets its own `seed`), so its "replicates"
// are copies and a scatter over them is zero. One line per axis, naming the key and the two runs.
std::vector<std::string> identical_runs_warnings(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs);

struct SweepOptions {
  std::string case_path;
  std::vector<std::string> sets;  // the --set arguments, each key.path=v1,v2,...
  int jobs = 1;                   // runs at once
  int threads = 1;                // OpenMP threads per run
  std::string out_dir;            // the sweep's folder
  bool plots = false;             // PNG plots of each run (off: --no-plots to the runs)
  std::string sdf_cache_dir;      // passed on as --sdf-cache when not empty
  std::string max_memory;         // passed on as --max-memory when not empty (e.g. "4G")
  std::string exe = "/proc/self/exe";  // the tiledem binary run for each combination
  double timeout_s = 0;           // wall-clock limit of one run, s (0: none); then SIGINT, SIGKILL 10 s later
};

// The command. Never throws; returns the exit status (see the top).
int run_sweep_command(const SweepOptions& opt, std::ostream& log);

// The job runner under the command, for commands that make their own list of runs (tiledem
// calibrate): each of `runs` (its folder under opt.out_dir, its settings, its case_path, already
// checked by the caller) is run as `tiledem run` in a child process, at most opt.jobs at a time; one
// whose summary.json says "completed" is not redone (skipped), one with a checkpoint is continued.
// Fills status, message, metrics, exit_code and wall_s of each run; a run past opt.timeout_s is
// stopped and gets the status "timed out". A failing run never stops the others. Returns 0, or 130
// when interrupted (SIGINT/SIGTERM are passed on to the runs). Throws std::filesystem::filesystem_error
// when a folder cannot be made (a binary that cannot be started fails its run, and no more start).
int run_sweep_jobs(const SweepOptions& opt, std::vector<SweepRun>& runs, std::ostream& log);

}  // namespace tiledem
