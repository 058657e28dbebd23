// `tiledem loop DATASET... --params key.path=[lo,hi] ... --candidates CANDIDATES.yaml
// [--held-out DATASET ...] --out DIR`: calibrate, look at what the model still cannot explain, trace it
// to a missing effect, add it, and report before and after (issue 14; docs/loop.md).
//
//  1. Calibrate the declared parameters on the datasets (tiledem calibrate, DIR/before).
//  2. Residual: one run at the fitted parameters per dataset (held-out ones too; with --seeds one per
//     seed, averaged: so in every step below, and both calibrations fit seed means); per channel
//     r = (simulated - measured) / s, s^2 = the measurement's uncertainty^2 + the simulation's own
//     scatter^2 (with --seeds: of a seed mean, from the first calibration's replicates about their
//     design points' means; without: the noise variance of its surrogate). Its structure by least squares of r
//     on an intercept, a linear trend against each curve's x (the control variable: the cycle, the
//     pressure) and a hysteresis term (+1 on `branch: unloading`, -1 on `branch: loading` observables),
//     with a chi-square test (dof = channels - parameters) and a Wald-Wolfowitz runs test on the signs.
//     Verdict "structured" when chi^2's upper tail p < 0.01, a term is more than 3 standard errors from
//     zero, or the signs have fewer runs than chance allows (z < -2.58); otherwise "random within the
//     uncertainty: nothing missing", and the loop stops there (the trace is not run).
//  3. Trace: per candidate (a case-file option set with its source, CANDIDATES.yaml) one run with it on
//     at its nominal strength at the fitted parameters (per seed); signature = (run - base run) / s per
//     channel (with seeds: the mean of the paired differences, the same specimens with and without it).
//     Both the signature and the residual are projected off what the declared parameters can do
//     (their sensitivities: the least-squares slopes of the calibration's runs in the unit cube), and
//     matched: strength alpha = -(s.r)/(s.s), cosine = -(s.r)/(|s||r|) (a candidate that would have to
//     be switched on with a negative strength scores < 0). Ranked by the cosine.
//  4. Add the best (cosine >= 0.5: it explains a quarter of the residual or more): calibrate again
//     with its parameters (DIR/after), one run at the new fit per dataset; keep it only when the BIC of
//     the fitted datasets falls and the held-out datasets' chi^2 falls too.
//  5. Passes: after an effect is kept, the same again from the model with it (its set on in every run, its
//     params calibrated with the model's): the residual at the new fit; if structured, a trace of the
//     candidates not kept at that fit (one whose set assigns a key a kept one assigns, a contact slot,
//     is skipped: incompatible_with_kept), recalibrations, keep or not (choose_effect); stop when the
//     residual is random, nothing matches, nothing pays, no candidate is left or --max-effects effects
//     are kept (next_pass; default no limit).
//  6. Report: DIR/loop.json, DIR/report.md and PNGs (measured and each model, its residuals, per pass
//     the candidates' matched signatures), every pass with its error before and after per dataset.
#pragma once
#include <iosfwd>
#include <string>
#include <vector>

#include "jobs.h"

namespace tiledem {

// jobs, threads, run_timeout_s, exe: JobSettings (jobs.h), passed on to both calibrations and the trace runs.
struct LoopOptions : JobSettings {
  std::vector<std::string> datasets;   // fitted
  std::vector<std::string> held_out;   // not fitted; judged before and after
  std::vector<std::string> params;     // key.path=[lo,hi] of the declared parameters
  std::string candidates;              // CANDIDATES.yaml
  std::string out_dir;
  int budget = 0, budget_after = 0;    // design points of the two calibrations (0: points_per_param per parameter)
  int points_per_param = 10;           // the budget of a calibration per parameter it fits, when its budget is 0: a
                                       // candidate with four parameters gets four times a one-parameter candidate's
  std::vector<std::string> seeds;      // case `seed` values: every run (both calibrations', the residual's, the
                                       // trace's) at each, averaged (empty: the cases' own seed, one run)
  int try_count = 2;                   // recalibrate up to this many best-ranked matching candidates (choose_effect)
  bool refit_unmatched = true;         // when none matches: recalibrate the try_count best-ranked anyway (plan_recalibrations)
  int max_effects = 0;                 // effects added at most, one per pass (0: no limit; the loop stops by itself
                                       // when the residual is random, nothing matches, nothing pays or no candidate is left)
  bool plots = true;
};

// The command. Never throws; exit status: 0 done (whatever it concluded), 2 bad input (nothing run),
// 3 a run the residual needs failed, or a calibration's own status (3, 130).
int run_loop_command(const LoopOptions& opt, std::ostream& log);

// ---- The passes (docs/loop.md, "Passes") ---------------------------------------------------------------

// Whether a candidate can join the effects already kept: "" when it can; else why not: its `set`
// assigns a key (a contact slot, `contact.normal`, or any other case key) that a kept effect's `set`
// assigns too, so that it would replace that effect rather than add to it. kept: (name, set) of each
// kept effect. Removals (`~key.path`) occupy nothing.
std::string incompatible_with_kept(const std::vector<std::string>& set,
                                   const std::vector<std::pair<std::string, std::vector<std::string>>>& kept);

// The choice among the candidates recalibrated in one pass. A candidate pays when its BIC is below the
// current model's (bic_now) and, with held-out data, its held-out chi^2 below the current model's
// (held_out_now). Kept: the lowest BIC of those that pay (`chosen`). When none pays, `chosen` is the
// lowest BIC of all with a finite one (-1 when none), not kept, and `why` says what it lacked. (A lower
// BIC that the held-out data refuse is a fit to the fitted sets alone: measured on two effects hidden
// in the small press, the bridges' fit had BIC 26.6 and held-out chi^2 3071 against 896 before, the
// hysteretic contact's 57.8 and 15.7; the lowest-BIC-only rule kept neither.)
// A candidate whose own parameters all end at a bound of their ranges (`at_bound`, from its
// calibration) is not kept, whatever its BIC: the fit has switched the effect off (SJKR's cohesion
// energy at 0) or pushed it out of its range, and what it gained is the refit of the model's own
// parameters (measured: tools/loop/press_two_effects.sh with 40 kPa held out kept SJKR at 0 J/m^3 on
// BIC 44.8 -> 42.0, its k1 and k2/k1 refitted on 30 design points against the model's 20).
struct TriedFit {
  double bic = 0, held_out_chi2 = 0;
  bool at_bound = false;
};
struct PassChoice {
  int chosen = -1;
  bool kept = false;
  std::string why;  // for the report: what decided
};
PassChoice choose_effect(const std::vector<TriedFit>& tried, double bic_now, double held_out_now, bool have_held_out);

// Which of a pass's traced candidates are recalibrated. cosines: theirs in rank order (best first; NaN
// where the trace run did not complete). Those that match (cosine >= 0.5), up to n_try. When none
// matches and refit_unmatched, a refit search: the n_try best-ranked completed ones whatever their
// cosine. (The cosine is a linear match at the current fit; when that fit has absorbed part of an
// effect, a parameter at its bound or a kept effect standing in for it, the signature misses it:
// measured on two effects hidden in the small press, after the hysteretic contact was kept the
// bridges' cosine was 0.074.) `which`: indices into cosines, in rank order.
struct RecalibrationPlan {
  std::vector<int> which;
  bool refit_search = false;  // none matched: recalibrated on rank alone
};
RecalibrationPlan plan_recalibrations(const std::vector<double>& cosines, int n_try, bool refit_unmatched);

// How a pass ended, and whether the loop goes on to another: only after an effect was kept, while
// fewer than max_effects (0: no limit) are kept and a compatible, untried candidate is left.
enum class PassEnd { random, no_match, not_kept, kept };
struct NextPass {
  bool go_on = false;
  std::string why;  // why the loop stops ("" when it goes on)
};
NextPass next_pass(PassEnd end, int effects_kept, int max_effects, int candidates_left);

// ---- The pieces, for tests --------------------------------------------------------------------------

// The structure of normalised residuals r (unit variance if nothing is missing). x: each channel's
// control variable (any scale; normalised to [-1, 1] within each group, 0 for a group of one value);
// branch: +1 unloading, -1 loading, 0 neither; group: the observable (the order of the signs for the
// runs test is the order given). fitted: the parameters fitted to them (chi^2's dof = n - fitted).
struct ResidualStructure {
  int n = 0, dof = 0;
  double chi2 = 0, p_chi2 = 1;             // p: upper tail of chi^2 with dof
  double intercept = 0, intercept_se = 0;
  double trend = 0, trend_se = 0;          // per unit of normalised x (NaN: no x varies)
  double hysteresis = 0, hysteresis_se = 0;  // half the mean unloading minus loading residual (NaN: no two branches)
  int runs = 0;
  double runs_expected = 0, runs_z = 0;    // NaN when the signs are all alike
  bool structured = false;
  std::string reasons;                     // what made it structured ("" when not)
};
ResidualStructure residual_structure(const std::vector<double>& r, const std::vector<double>& x,
                                     const std::vector<int>& branch, const std::vector<int>& group, int fitted);
// Why a residual is structured: the reasons of each structured entry of (name, structure), the first
// (all the fitted channels) unnamed, the others by their dataset ("two10: chi^2 ..."), joined by "; ".
// All the channels together can be random while one dataset is not; "" when none is structured.
std::string structure_reasons(const std::vector<std::pair<std::string, ResidualStructure>>& st);

// How a signature s explains a residual r after both are projected off the columns of S (n x p,
// column-major in `sensitivities`, one vector per declared parameter; empty: none).
struct SignatureMatch {
  double cosine = 0;        // -(s.r)/(|s||r|) of the projections
  double strength = 0;      // alpha minimising |r + alpha s|: in units of the nominal strength
  double explained = 0;     // share of |r|^2 that alpha s removes (cosine^2 when alpha > 0, else 0)
  double norm = 0;          // |s| after the projection (0: the parameters can mimic it all)
};
SignatureMatch match_signature(const std::vector<std::vector<double>>& sensitivities, const std::vector<double>& s,
                               const std::vector<double>& r);

// The standard deviation (at the value y) of a mean of n replicate runs, from groups of replicates
// (one group per design point, any size; groups of fewer than two are skipped): sqrt(sigma^2 / n),
// sigma^2 the median over the groups of their sample variances divided by the median of chi^2_nu / nu
// (Wilson-Hilferty, nu the groups' median dof), so that it estimates the variance of Gaussian
// replicates and a point whose runs scatter wildly does not set it. Relative where every group mean
// has y's sign and none is zero (each variance over its mean^2, the result times |y|: scatter that
// scales with the value, a modulus with the stiffness); else absolute. NaN with no group of two.
double replicate_sd_of_mean(const std::vector<std::vector<double>>& groups, std::size_t n, double y);

}  // namespace tiledem
