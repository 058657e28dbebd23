// tiledem command line: run a case, sweep its values, fit a sweep, check a mesh, build a distance field, benchmark, print the schema.
// Exit status: 0 success, 1 a mesh refused by `mesh check`/`mesh sdf` or an internal error, 2 bad input
// (case file, configuration, mesh, command line), 3 the run blew up, 4 an output could not be written,
// 130 interrupted (a checkpoint was written).
#include <omp.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "compare.h"
#include "bench.h"
#include "lammps_data.h"
#include "calibrate.h"
#include "loop.h"
#include "distance_field.h"
#include "fit.h"
#include "input_file.h"
#include "mesh.h"
#include "mesh_check.h"
#include "mesh_io.h"
#include "runner.h"
#include "schema.h"
#include "stiffness_sweep.h"
#include "sweep.h"

namespace {

using namespace tiledem;

const char* kFooter = R"(Examples:
  tiledem run cases/default.yaml                  pour, settle and strike off a small die (about a minute)
  tiledem run cases/examples/pour_box.yaml --out out/pour --threads 2
  tiledem run cases/examples/pour_box.yaml --out out/pour --restart
                                                  continue from out/pour/checkpoint.state
  tiledem run cases/default.yaml --set pairs.0.kn_N_m=200 --set scale.coarse_grain=4
  tiledem sweep cases/default.yaml --set pairs.0.kn_N_m=200,400 --set seed=1,2 --jobs 2 --out out/k
  tiledem calibrate assets/data/compression_modulus --params 'pairs.*.kn_N_m=log[200,2000]' --out out/cal
  tiledem fit out/wall_friction_mu_gs --x pairs.1.friction_angle_deg --y phi_w_deg --target 26
  tiledem mesh check assets/meshes/cylinder_die.stl
  tiledem mesh check plate_mm.stl --shell --scale 0.001
  tiledem mesh sdf assets/meshes/cylinder_die.stl --voxel 0.0002 --band 6
  tiledem bench --granules 20000 --steps 1000 --threads 1,2
  tiledem schema > docs/case-file.md

Exit status: 0 success, 1 mesh refused or internal error, 2 bad input, 3 the run blew up,
4 an output could not be written, 130 interrupted (continue with --restart).)";

// Validators of numeric options with short messages. CLI11's PositiveNumber says "not in range" for
// a word and writes DBL_MAX out in full (300 digits) for 0; these say "not a number" or "must be > 0".
CLI::Validator number_validator(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& s) -> std::string {
        const char* b = s.c_str();
        char* end = nullptr;
        const double v = std::strtod(b, &end);
        if (s.empty() || end == b || *end != '\0' || std::isspace(static_cast<unsigned char>(s[0])))
          return "`" + s + "` is not a number";
        if (!std::isfinite(v)) return "`" + s + "` is not a finite number";
        if (allow_zero ? v < 0 : !(v > 0)) return std::string("must be ") + (allow_zero ? ">= 0" : "> 0") + " (got " + s + ")";
        return "";
      },
      allow_zero ? "NUMBER >= 0" : "NUMBER > 0", allow_zero ? "non-negative" : "positive");
}
CLI::Validator positive_number() { return number_validator(false); }
CLI::Validator non_negative_number() { return number_validator(true); }

int cmd_mesh_check(const std::string& file, bool shell, double scale) {
  try {
    MeshPlacement pl;
    pl.scale = scale;
    TriMesh mesh = load_mesh(file, pl);
    MeshCheckOptions opt;
    opt.shell = shell;
    MeshReport rep = check_and_repair(mesh, opt);
    std::cout << rep.to_text();
    if (!rep.to_text().empty() && rep.to_text().back() != '\n') std::cout << "\n";
    return 0;
  } catch (const MeshError& e) {
    std::cerr << "refused: " << e.what() << "\n";
    return 1;
  }
}

int cmd_mesh_sdf(const std::string& file, double voxel, double band, const std::string& cache, bool shell,
                 double thickness, double scale) {
  try {
    MeshPlacement pl;
    pl.scale = scale;
    TriMesh mesh = load_mesh(file, pl);
    MeshCheckOptions copt;
    copt.shell = shell;
    MeshReport rep = check_and_repair(mesh, copt);
    for (const std::string& r : rep.repairs) std::cout << "repaired: " << r << "\n";
    SdfOptions opt;
    opt.voxel_m = voxel;
    opt.half_band_voxels = band;
    opt.shell = shell;
    opt.thickness_m = thickness;
    const std::string dir = cache.empty() ? default_sdf_cache_dir(".") : cache;
    bool from_cache = false;
    std::string warning;
    const auto t0 = std::chrono::steady_clock::now();
    auto field = DistanceField::build_or_load(mesh, opt, dir, &from_cache, &warning);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!warning.empty()) std::cerr << "warning: " << warning << "\n";
    Vec3 lo, hi;
    field->bounds(lo, hi);
    std::printf("%s: %zu triangles, %s\n", file.c_str(), mesh.triangles.size(), shell ? "shell" : "closed");
    std::printf("distance field: voxel %.4g m, band %.3g voxels (%.4g m usable from the surface)\n", voxel, band,
                field->half_band_m());
    std::printf("%s in %.3f s (%s)\n", from_cache ? "read from the cache" : "built", secs,
                (std::filesystem::path(dir) / DistanceField::cache_file_name(mesh, opt)).string().c_str());
    std::printf("active voxels: %llu\nmemory: %.2f MiB (%.1f bytes per active voxel)\n",
                static_cast<unsigned long long>(field->active_voxels()), field->memory_bytes() / 1048576.0,
                field->active_voxels() ? double(field->memory_bytes()) / double(field->active_voxels()) : 0.0);
    std::printf("bounds: (%.4g, %.4g, %.4g) .. (%.4g, %.4g, %.4g) m\n", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
    return 0;
  } catch (const MeshError& e) {
    std::cerr << "refused: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 2;
  }
}

int cmd_bench(std::int64_t granules, std::int64_t steps, bool rolling, const std::vector<int>& threads, int repeats,
              bool pour, const std::string& data_file, const std::string& write_data, bool granules_given) {
  BenchOptions o;
  o.granules = pour && !granules_given ? 20000 : granules;
  o.steps = steps;
  o.rolling = rolling;
  o.repeats = repeats;
  o.pour = pour;
  o.data_file = data_file;
  o.write_data = write_data;
  if (!threads.empty()) o.threads = threads;
  for (int t : o.threads)
    if (t < 1) {
      std::cerr << "tiledem: error: --threads: thread counts must be >= 1\n";
      return 2;
    }
  if (pour && !data_file.empty()) {
    std::cerr << "tiledem: error: --pour and --data exclude each other\n";
    return 2;
  }
  BenchReport r;
  try {
    r = run_bench(o);
  } catch (const DataFileError& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 2;
  } catch (const ConfigError& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 2;
  }

  // The bed, then one row per thread count
  std::printf("\n%s: %lld granules, %.3f contacts per granule at the start, %.3f after the first repetition, %.0f bytes per granule",
              r.source.c_str(), static_cast<long long>(r.granules), r.contacts_per_granule, r.contacts_per_granule_end,
              r.bytes_per_granule);
  if (r.packing_fraction > 0) std::printf(", packing fraction %.3f", r.packing_fraction);
  std::printf("%s\n", r.settle_seconds > 1 ? "" : " (from the cache or the file)");
  if (r.settle_seconds > 1) std::printf("bed built in %.1f s\n", r.settle_seconds);
  std::printf("\n%-8s %18s %9s %16s %16s %18s\n", "threads", "particle-steps/s", "speed-up", "neighbour share", "builds/1000 st",
              "per CPU second");
  // Speed-up against 1 thread (or the smallest count timed)
  double base = 0;
  int base_threads = 0;
  for (const BenchResult& b : r.results)
    if (base_threads == 0 || b.threads < base_threads) base = b.particle_steps_per_s, base_threads = b.threads;
  for (const BenchResult& b : r.results)
    std::printf("%-8d %18.4g %9.2f %15.1f%% %16.1f %18.4g\n", b.threads, b.particle_steps_per_s,
                base > 0 ? b.particle_steps_per_s / base : 0.0, 100 * b.neighbour_share, b.builds_per_1000_steps,
                b.cpu_particle_steps_per_s);
  std::printf("median of %d repetitions of %lld steps (thread counts taken in turn); speed-up against %d thread%s\n", o.repeats,
              static_cast<long long>(o.steps), base_threads, base_threads == 1 ? "" : "s");
  std::printf("LAMMPS on the same granules, timed in the same run: tools/bench/lammps_side_by_side.sh\n");
  // The engine is deterministic: every repetition, at any thread count, must end in the same state
  std::printf("final state fingerprint %016llx: %s\n", static_cast<unsigned long long>(r.fingerprint),
              r.deterministic ? "the same after every repetition and thread count"
                              : "DIFFERS between repetitions or thread counts (a determinism bug)");
  return r.deterministic ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tiledem " + std::string(tiledem_version()) +
               ": discrete-element simulation of ceramic-tile press filling"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("tiledem ") + tiledem_version());

  // run
  CLI::App* run = app.add_subcommand("run", "run a case file (YAML): stages, VTK/CSV/PNG outputs, checkpoints");
  std::string case_path, out_dir, sdf_cache;
  int threads = 0;
  bool restart = false, no_plots = false;
  run->add_option("case", case_path, "case file (YAML)")->required();
  run->add_option("--out", out_dir, "output folder (default: the case's output.dir, relative to the working directory)");
  run->add_option("--threads", threads, "OpenMP threads (default: all cores or OMP_NUM_THREADS)")->check(positive_number());
  run->add_flag("--restart", restart, "continue from <out>/checkpoint.state, bit-identical to an uninterrupted run");
  run->add_option("--sdf-cache", sdf_cache, "distance-field cache folder (default: $XDG_CACHE_HOME/tiledem/sdf)");
  run->add_flag("--no-plots", no_plots, "skip the PNG plots and pictures (the section picture at the end, granule_pictures series)");
  std::string max_memory;
  run->add_option("--max-memory", max_memory,
                  "memory the run may take, e.g. 16G, 512M (default: what the machine has available); a case "
                  "whose granules, neighbour lists and distance fields need more is refused before it starts");
  std::vector<std::string> run_sets;
  run->add_option("--set", run_sets,
                  "override a case-file value, key.path=value (repeatable): pairs.0.kn_N_m=300, "
                  "stages.1.duration_s=0.2, scale.coarse_grain=2; '~key.path' removes a key the file gives "
                  "('~stages.*.kn_N_m'); checked as the file is")
      ->allow_extra_args(false);
  run->footer(R"(Examples:
  tiledem run cases/default.yaml --out out/default      ends by printing the path of its picture
  tiledem run case.yaml --out out/a --threads 2
  tiledem run case.yaml --out out/a --restart           continue after a kill, Ctrl-C or a crash
  tiledem run case.yaml --set pairs.0.kn_N_m=200 --set 'walls.1.point_m=[0, 0, 0.02]'
                                                         values changed for this run (checked as the file)

Outputs in --out: granules.pvd, walls.pvd (ParaView), timeseries.csv, summary.json, checkpoint.state,
PNG plots and granules_section.png. Stages, wall motion rules and outputs: cases/README.md; every
case-file key: docs/case-file.md (tiledem schema).)");

  // sweep
  CLI::App* sweep_cmd = app.add_subcommand("sweep", "run a case for every combination of --set value lists; collect sweep.csv");
  SweepOptions sw;
  sweep_cmd->add_option("case", sw.case_path, "case file (YAML)")->required();
  sweep_cmd->add_option("--set", sw.sets,
                        "key.path=v1,v2,... (repeatable; the product of the lists is run; commas inside [] "
                        "or {} do not split: walls.0.normal=[0,0,1],[0,1,1])")
      ->allow_extra_args(false);
  sweep_cmd->add_option("--out", sw.out_dir, "the sweep's folder: one folder per run, sweep.csv")->required();
  sweep_cmd->add_option("--jobs", sw.jobs, "runs at once (default 1)")->check(positive_number());
  sweep_cmd->add_option("--threads", sw.threads, "OpenMP threads of each run (default 1)")->check(positive_number());
  sweep_cmd->add_flag("--plots", sw.plots, "make each run's PNG plots and section picture (default: none)");
  sweep_cmd->add_option("--sdf-cache", sw.sdf_cache_dir, "distance-field cache folder of the runs");
  sweep_cmd->add_option("--max-memory", sw.max_memory,
                        "memory each run may take, e.g. 4G (passed on to `tiledem run --max-memory`; default: "
                        "what the machine has available)");
  sweep_cmd->footer(R"(Examples:
  tiledem sweep cases/default.yaml --set pairs.0.kn_N_m=200,400,800 --set seed=1,2 --jobs 2 --out out/k
  tiledem sweep cases/default.yaml --set scale.coarse_grain=4,5 --out out/alpha

Each run is `tiledem run CASE --set key=value ... --out DIR/<key=value,...>` in its own process, its
output in DIR/<run>/run.log. Run the same command again to continue: completed runs are kept, the
others are redone (from their checkpoint). DIR/sweep.csv: one row per run, its values, status, error
and summary.json metrics. Exit status: 0 all completed, 2 bad input, 3 a run failed, 130 interrupted.)");

  // calibrate
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "fit case parameters to measured datasets: design of experiments, Gaussian-process surrogates");
  CalibrateOptions cal;
  calibrate->add_option("datasets", cal.datasets, "dataset folders (each with dataset.yaml; docs/datasets.md)")->required();
  calibrate->add_option("--params", cal.params,
                        "key.path=[lo,hi] or key.path=log[lo,hi], a parameter to fit and its range (repeatable; SI, "
                        "the key's unit)")
      ->required()
      ->allow_extra_args(false);
  calibrate->add_option("--out", cal.out_dir, "the calibration's folder: runs/, calibration.json, report.md")->required();
  calibrate->add_option("--budget", cal.budget, "design points in all (default: --points-per-param per parameter)")
      ->check(positive_number());
  calibrate->add_option("--points-per-param", cal.points_per_param,
                        "design points per fitted parameter when --budget is not given (default 10)")
      ->check(positive_number());
  calibrate->add_option("--refine", cal.refine,
                        "share of the budget for the second batch near the first fit (default 0.333; 0: none)")
      ->check(non_negative_number());
  calibrate->add_option("--seeds", cal.seeds, "case `seed` values run at every design point, e.g. 1,2 (default: the case's)")
      ->delimiter(',');
  calibrate->add_option("--jobs", cal.jobs, "runs at once (default 1)")->check(positive_number());
  calibrate->add_option("--threads", cal.threads, "OpenMP threads of each run (default 1)")->check(positive_number());
  calibrate->add_option("--run-timeout", cal.run_timeout_s, "wall-clock limit of one run, s (default: none)")
      ->check(positive_number());
  calibrate->add_option("--design-seed", cal.design_seed, "seed of the Latin hypercubes (default 1)");
  bool cal_no_plots = false;
  calibrate->add_flag("--no-plots", cal_no_plots, "no PNGs in --out");
  calibrate->footer(R"(Examples:
  tiledem calibrate assets/data/compression_modulus --params 'pairs.*.kn_N_m=log[200,2000]' --out out/cal
  tiledem calibrate DS1 DS2 --params pairs.0.friction=[0.2,0.8] --params pairs.0.rolling_friction=[0,0.3] \
      --budget 30 --seeds 1,2 --jobs 2 --run-timeout 600 --out out/cal

Every run is `tiledem run CASE --set ...` in its own process, under DIR/runs/<dataset>/; run the same
command again to continue (completed runs are kept). A run that fails or times out is recorded and left
out of the fit. Outputs: DIR/calibration.json, DIR/report.md, DIR/runs.csv, PNGs. Exit status: 0 fitted,
2 bad input or bad data (nothing run), 3 too few completed runs to fit, 130 interrupted. docs/datasets.md.)");

  // loop
  CLI::App* loop_cmd = app.add_subcommand(
      "loop", "calibrate, find the residual's structure, trace it to a missing effect, add it, report (docs/loop.md)");
  LoopOptions lp;
  bool loop_no_refit = false;
  loop_cmd->add_option("datasets", lp.datasets, "dataset folders to fit (docs/datasets.md)")->required();
  loop_cmd->add_option("--held-out", lp.held_out, "dataset folders not fitted, judged before and after (repeatable)")
      ->allow_extra_args(false);
  loop_cmd->add_option("--params", lp.params, "key.path=[lo,hi] or log[lo,hi]: a declared parameter (repeatable)")
      ->required()
      ->allow_extra_args(false);
  loop_cmd->add_option("--candidates", lp.candidates, "the candidate effects, a YAML file (docs/loop.md)")->required();
  loop_cmd->add_option("--out", lp.out_dir, "the loop's folder: before/, trace/, after/ (after-NAME/; pass k: after<k>-NAME/), loop.json, report.md")->required();
  loop_cmd->add_option("--budget", lp.budget,
                       "design points of the first calibration (default: --points-per-param per declared parameter)")
      ->check(positive_number());
  loop_cmd->add_option("--budget-after", lp.budget_after,
                       "design points of every calibration with an added effect, whatever its parameter count "
                       "(default: --points-per-param per parameter it fits)")
      ->check(positive_number());
  loop_cmd->add_option("--points-per-param", lp.points_per_param,
                       "design points per fitted parameter of a calibration whose budget is not given (default 10, "
                       "tiledem calibrate's): the recalibration of a candidate scales with its parameters")
      ->check(positive_number());
  loop_cmd->add_option("--try", lp.try_count,
                       "recalibrate up to this many of the best-ranked candidates that match (cosine >= 0.5) and "
                       "keep the one with the lowest BIC of those that lower BIC and the held-out chi^2 (default 2; after/, after-NAME/)")
      ->check(positive_number());
  loop_cmd->add_flag("--no-refit-search", loop_no_refit,
                     "when no candidate's signature matches (cosine < 0.5), stop; by default the --try best-ranked "
                     "are recalibrated anyway and judged as any other (a refit search)");
  loop_cmd->add_option("--max-effects", lp.max_effects,
                       "add at most this many effects, one per pass (default: no limit; the loop stops when the residual "
                       "is random, nothing matches, nothing pays or no compatible candidate is left)")
      ->check(positive_number());
  loop_cmd->add_option("--seeds", lp.seeds,
                       "case `seed` values: every run of the loop at each, averaged (replicate specimens; default: the case's)")
      ->delimiter(',');
  loop_cmd->add_option("--jobs", lp.jobs, "runs at once (default 1)")->check(positive_number());
  loop_cmd->add_option("--threads", lp.threads, "OpenMP threads of each run (default 1)")->check(positive_number());
  loop_cmd->add_option("--run-timeout", lp.run_timeout_s, "wall-clock limit of one run, s (default: none)")
      ->check(positive_number());
  bool loop_no_plots = false;
  loop_cmd->add_flag("--no-plots", loop_no_plots, "no PNGs in --out");
  loop_cmd->footer(R"(Example (tests/scripts/cli_loop.sh):
  tiledem loop ds --held-out ds_40kPa --params 'pairs.*.kn_N_m=log[1000,8000]' \
      --candidates assets/candidates/compression.yaml --budget 5 --budget-after 8 --jobs 2 --out out/loop

Exit status: 0 done (report.md says what it concluded), 2 bad input (nothing run), 3 a run it needs failed.)");

  // fit
  CLI::App* fit_cmd = app.add_subcommand(
      "fit", "fit a metric of a finished sweep against one of its keys; solve for target values (x* +- sd)");
  FitOptions fit;
  bool fit_no_plots = false;
  fit_cmd->add_option("DIR", fit.dir, "the sweep's folder (holding sweep.csv), or the sweep.csv file")->required();
  fit_cmd->add_option("--x", fit.x_key, "the swept key to fit against, as in sweep.csv (e.g. 'pairs.*.rolling_friction')")
      ->required();
  fit_cmd->add_option("--y", fit.metric, "the summary.json metric to fit (a sweep.csv column, e.g. phi_w_deg)")->required();
  fit_cmd->add_option("--target", fit.targets,
                      "metric value(s) to solve for, VALUE or VALUE+-SD, comma-separated or repeated (e.g. 26+-0.5,25)")
      ->delimiter(',');
  fit_cmd->add_option("--model", fit.model, "linear (y = a + b*x, default), quadratic (+ c*x^2), log (y = a + b*ln x) or saturating "
                      "(y = a - b*exp(-x/c), levelling off at a)");
  fit_cmd->add_option("--weights", fit.weights,
                      "equal (default) or inverse-variance (each run weighted by 1/sd^2 of the runs at its x)");
  fit_cmd->add_option("--where", fit.where, "AXIS=VALUE: use only the runs with this value of another axis (repeatable)")
      ->allow_extra_args(false);
  fit_cmd->add_option("--replicate", fit.replicates,
                      "a further axis whose runs are replicates, like seed (repeatable)")
      ->allow_extra_args(false);
  fit_cmd->add_option("--out", fit.out_dir, "output folder (default DIR/fit_<metric>)");
  fit_cmd->add_flag("--no-plots", fit_no_plots, "no fit.png");
  fit_cmd->footer(R"(Examples:
  tiledem fit out/wall_friction_mu_gs --x pairs.1.friction_angle_deg --y phi_w_deg --target 26
  tiledem fit out/repose_mu_r --x 'pairs.*.rolling_friction' --y repose_deg --target 32 --model saturating
  tiledem fit out/wall --x pairs.2.friction_angle_deg --y phi_w_deg --where walls.1.material=float_glass --target 25+-0.5

Uses the completed runs of DIR/sweep.csv (the others are listed and skipped), the seed axis as
replicates; per x the mean, sd and n; a weighted least-squares fit on every run with the parameters'
covariance from the residual variance; per target x* with its delta-method sd (from the fit and,
separately, from the target's sd), flagged when extrapolated or not reached. Outputs in --out:
fit.json, fit_table.csv, fit.png (the paper's Fig. 13), fit_plot.csv. Exit status: 0 fitted, 2 bad
input (nothing written), 4 an output could not be written. docs/calibration.md.)");

  // compare
  CLI::App* compare = app.add_subcommand("compare", "compare two areal-density maps (density_map.csv files or run folders)");
  CompareOptions cmp;
  compare->add_option("A", cmp.a, "the map to check: a density_map.csv or a run folder holding one")->required();
  compare->add_option("B", cmp.b, "the reference map: a density_map.csv or a run folder holding one")->required();
  compare->add_option("--metric", cmp.metrics, "metrics to print and check: rel_l2, max_local, cov_diff, mean_rel_diff (repeatable; default all)");
  compare->add_option("--tolerance", cmp.tolerances,
                      "NAME=VALUE, or VALUE for every --metric (repeatable); exit 1 when |metric| exceeds it");
  compare->add_option("--smoothing-m", cmp.smoothing_m, "Gaussian smoothing length (standard deviation) of rel_l2 and max_local, m (default 0.002)");
  compare->footer(R"(Metrics (S: the map smoothed by the Gaussian of --smoothing-m, renormalised at the map's edges):
  rel_l2         ||S(A) - S(B)|| / ||S(B)|| over the cells
  max_local      max |S(A) - S(B)| / mean(B)
  cov_diff       CoV(A) - CoV(B) of the unsmoothed maps
  mean_rel_diff  (mean(A) - mean(B)) / mean(B)
Example:
  tiledem compare out/fill tests/data/press/small_fill_map.csv --tolerance rel_l2=0.05 --tolerance mean_rel_diff=0.02
Exit status: 0 every tolerance met (or none given), 1 a tolerance exceeded, 2 bad input. docs/press.md.)");

  // mesh check / mesh sdf
  CLI::App* mesh = app.add_subcommand("mesh", "check a mesh, or build and cache its distance field");
  mesh->require_subcommand(1);
  CLI::App* check = mesh->add_subcommand("check", "load, check and repair a mesh; print the report (exit 1 when refused)");
  std::string mesh_file;
  bool shell = false;
  double scale = 1.0;
  check->add_option("file", mesh_file, "STL, OBJ or PLY file")->required();
  check->add_flag("--shell", shell, "an open surface (plate, funnel sheet) is allowed");
  check->add_option("--scale", scale, "factor from file units to metres (0.001 for mm)")->check(positive_number());
  CLI::App* sdf = mesh->add_subcommand("sdf", "build (or read from the cache) the signed-distance field of a mesh");
  double voxel = 0, band = 3, thickness = 0;
  std::string cache_dir;
  sdf->add_option("file", mesh_file, "STL, OBJ or PLY file (in metres, or use --scale)")->required();
  sdf->add_option("--voxel", voxel, "voxel edge, m")->required()->check(positive_number());
  sdf->add_option("--band", band, "half width of the narrow band, voxels (default 3)")->check(positive_number());
  sdf->add_option("--cache", cache_dir, "cache folder (default: $XDG_CACHE_HOME/tiledem/sdf)");
  sdf->add_flag("--shell", shell, "open surface: unsigned distance");
  sdf->add_option("--thickness", thickness, "shell thickness, m")->check(non_negative_number());
  sdf->add_option("--scale", scale, "factor from file units to metres")->check(positive_number());
  const char* mesh_examples = R"(Examples:
  tiledem mesh check assets/meshes/cylinder_die.stl
  tiledem mesh check funnel_mm.stl --shell --scale 0.001
  tiledem mesh sdf assets/meshes/cylinder_die.stl --voxel 0.00025 --band 9 --cache /tmp/sdf)";
  for (CLI::App* a : {mesh, check, sdf}) a->footer(mesh_examples);

  // bench
  CLI::App* bench = app.add_subcommand(
      "bench", "time the engine on a settled bed (default: the 50544-granule LAMMPS bed), a pour, or a LAMMPS data file");
  std::int64_t granules = 50544, steps = 2000;
  bool rolling = false;
  std::vector<int> bench_threads;
  int repeats = 3;
  bool pour = false;
  std::string bench_data, bench_write_data;
  CLI::Option* granules_opt =
      bench->add_option("--granules", granules, "bed size (default 50544, the LAMMPS reference bed; --pour: 20000)")->check(positive_number());
  bench->add_flag("--pour", pour,
                  "time a pour instead: a column of granules (solid fraction 0.15, falling at 1 m/s) landing in the 40 x 40 mm box");
  bench->add_option("--data", bench_data,
                    "time the granules of a LAMMPS data file (atom_style sphere, units si; walls: the box sides and floor)");
  bench->add_option("--write-data", bench_write_data, "write the bed (or the pour's start) as a LAMMPS data file first");
  bench->add_option("--steps", steps, "timed steps per repetition (default 2000)")->check(positive_number());
  bench->add_flag("--rolling", rolling, "EPSD rolling resistance on (mu_r = 0.1)");
  bench->add_option("--threads", bench_threads, "thread counts to time, e.g. 1,2 (default 1,2)")->delimiter(',');
  bench->add_option("--repeats", repeats, "repetitions per thread count; the median is reported (default 3)")
      ->check(positive_number());
  bench->footer(R"(Examples:
  tiledem bench                                    the 50544-granule LAMMPS reference bed, 1 and 2 threads
  tiledem bench --rolling                          the same with EPSD rolling resistance
  tiledem bench --granules 200000 --steps 1000 --threads 1,2,4
  tiledem bench --pour --steps 5000 --threads 1         the pour (20000 granules), neighbour-list share of the loop
  tiledem bench --pour --write-data pour.data           the pour's start as a LAMMPS data file
  tiledem bench --data pour.data --threads 1            the same granules read back (tools/bench/lammps_side_by_side.sh))");

  // protocol sweep: the stiffness sweep of the compression case (paper section 5.1.1)
  CLI::App* protocol = app.add_subcommand("protocol", "the stiffness sweep of the compression test: tiledem sweep plus the E(k) fit");
  protocol->require_subcommand(1);
  CLI::App* sweep = protocol->add_subcommand(
      "sweep", "the compression case for k = 250 ... 10 000 N/m (every pair): E(k) fit, k for 45.4 MPa, Z plateau");
  StiffnessSweepOptions sweep_opt;
  sweep->add_option("--case", sweep_opt.case_path, "the compression case (default cases/compression/compression.yaml)");
  sweep->add_option("--kn", sweep_opt.kn_values_n_m, "real-granule stiffnesses, N/m, increasing (default 250 ... 10000)")
      ->delimiter(',');
  sweep->add_option("--set", sweep_opt.sets, "a further sweep axis key.path=v1,v2,... (repeatable; e.g. seed=2024,1,2)")
      ->allow_extra_args(false);
  sweep->add_option("--out", sweep_opt.out_dir, "the sweep's folder (default out/sweep)");
  sweep->add_option("--jobs", sweep_opt.jobs, "runs at once, each on --threads threads (default 2)")->check(positive_number());
  sweep->add_option("--threads", sweep_opt.threads, "OpenMP threads of each run (default 1)")->check(positive_number());
  sweep->add_flag("--reanalyse", sweep_opt.reanalyse, "run nothing: analyse the runs --out holds");
  const char* protocol_examples = R"(Examples:
  tiledem protocol sweep --jobs 2 --out out/sweep
  tiledem protocol sweep --kn 400,4000 --set seed=2024,1,2 --out out/seeds     three seeds per k: the scatter
  tiledem protocol sweep --reanalyse --out out/sweep

It is `tiledem sweep CASE --set 'pairs.*.kn_N_m=K1,K2,...' [--set ...]`, then the E(k) and Z(k) analysis
of the runs' compression_cycles metrics (mean and standard deviation over the runs at each k):
stiffness_sweep.csv, E_k.png, Z_k.png, stiffness_sweep.json in --out (docs/compression.md).)";
  for (CLI::App* a : {protocol, sweep}) a->footer(protocol_examples);

  // schema
  CLI::App* schema = app.add_subcommand("schema", "print the case-file reference (Markdown, as docs/case-file.md)");
  // The top-level examples last: a subcommand copies its parent's footer when it is made, and each
  // one's help should end with its own examples
  app.footer(kFooter);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  try {
    if (*run) {
      if (threads > 0) omp_set_num_threads(threads);
      RunOptions o;
      o.out_dir = out_dir;
      o.restart = restart;
      o.sdf_cache_dir = sdf_cache;
      o.plots = !no_plots;
      o.overrides = run_sets;
      if (!max_memory.empty()) {
        try {
          o.max_memory_bytes = parse_memory_size(max_memory);
        } catch (const std::invalid_argument& e) {
          std::cerr << "tiledem: error: --max-memory: " << e.what() << "\n";
          return 2;
        }
      }
      return run_case_command(case_path, o);
    }
    if (*sweep_cmd) return run_sweep_command(sw, std::cout);
    if (*calibrate) {
      cal.plots = !cal_no_plots;
      return run_calibrate_command(cal, std::cout);
    }
    if (*loop_cmd) {
      lp.plots = !loop_no_plots;
      lp.refit_unmatched = !loop_no_refit;
      return run_loop_command(lp, std::cout);
    }
    if (*fit_cmd) {
      fit.plots = !fit_no_plots;
      return run_fit_command(fit, std::cout, std::cerr);
    }
    if (*compare) return run_compare_command(cmp, std::cout, std::cerr);
    if (*check) return cmd_mesh_check(mesh_file, shell, scale);
    if (*sdf) return cmd_mesh_sdf(mesh_file, voxel, band, cache_dir, shell, thickness, scale);
    if (*bench)
      return cmd_bench(granules, steps, rolling, bench_threads, repeats, pour, bench_data, bench_write_data,
                       granules_opt->count() > 0);
    if (*sweep) return run_stiffness_sweep(sweep_opt, std::cout);
    if (*schema) {
      std::cout << schema_markdown();
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
