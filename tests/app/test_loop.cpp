// tiledem loop's numerical pieces (loop.h): the residual's structure and the match of a candidate's
// signature, against residuals whose structure is known by construction. The whole loop on DEM runs:
// tests/scripts/cli_loop.sh.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "loop.h"

using namespace tiledem;

namespace {
// n channels in two observables (loading, unloading), x = 1..n/2 in each, r = N(0, 1) + f(x, branch)
struct Synthetic {
  std::vector<double> r, x;
  std::vector<int> branch, group;
};
Synthetic synthetic(int n, unsigned seed, double intercept, double trend, double hysteresis) {
  Synthetic s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < n; ++i) {
    const int half = n / 2, b = i < half ? -1 : 1, k = i % half;
    const double xn = 2.0 * k / (half - 1) - 1;  // what residual_structure normalises x = k + 1 to
    s.x.push_back(k + 1);
    s.branch.push_back(b);
    s.group.push_back(b > 0);
    s.r.push_back(g(rng) + intercept + trend * xn + hysteresis * b);
  }
  return s;
}
}  // namespace

TEST_CASE("residual structure: unit-variance noise is random within the uncertainty", "[loop]") {
  // 20 independent seeds of 40 channels: the verdict's false-alarm rate is about 5 % (four tests at
  // about 1 % each), so at most 4 of 20 may come out structured (binomial(20, 0.05): P(> 4) = 0.3 %).
  int structured = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const Synthetic s = synthetic(40, seed, 0, 0, 0);
    const ResidualStructure st = residual_structure(s.r, s.x, s.branch, s.group, 1);
    structured += st.structured;
    CHECK(st.dof == 39);
  }
  CHECK(structured <= 4);
}

TEST_CASE("residual structure: a known intercept, trend and hysteresis are recovered within 3 se", "[loop]") {
  const Synthetic s = synthetic(40, 7, 0.8, -1.2, 0.9);
  const ResidualStructure st = residual_structure(s.r, s.x, s.branch, s.group, 0);
  // Least squares on unit-variance noise: se = sqrt(diag (A^T A)^-1): 1/sqrt(40) for the intercept
  // and the hysteresis term (+-1 columns, orthogonal here), sqrt(3 (h - 1) / (h + 1) / 40) ~ 0.26 for
  // the trend over h = 20 evenly spaced x in [-1, 1]
  CHECK(st.intercept_se == Approx(1 / std::sqrt(40.0)).epsilon(1e-9));
  CHECK(st.hysteresis_se == Approx(1 / std::sqrt(40.0)).epsilon(1e-9));
  CHECK(st.trend_se == Approx(std::sqrt(3.0 * 19 / 21 / 40)).epsilon(1e-9));
  CHECK(std::abs(st.intercept - 0.8) < 3 * st.intercept_se);
  CHECK(std::abs(st.trend + 1.2) < 3 * st.trend_se);
  CHECK(std::abs(st.hysteresis - 0.9) < 3 * st.hysteresis_se);
  INFO(st.reasons);
  CHECK(st.structured);
  CHECK(st.reasons.find("hysteresis") != std::string::npos);
}

TEST_CASE("residual structure: chi-square tail and the runs test", "[loop]") {
  // chi^2 = 10 for 10 dof: the upper tail Q(5, 5) = 0.44049 (Abramowitz & Stegun 26.4, the chi-square
  // table: P(chi^2_10 > 10) = 0.4405)
  std::vector<double> r(11, 1.0 * std::sqrt(10.0 / 11));
  for (std::size_t i = 0; i < r.size(); i += 2) r[i] = -r[i];
  std::vector<double> x(11, 0.0);
  std::vector<int> b(11, 0), g(11, 0);
  ResidualStructure st = residual_structure(r, x, b, g, 1);
  CHECK(st.p_chi2 == Approx(0.44049).epsilon(1e-4));
  CHECK(std::isnan(st.trend));       // no x varies
  CHECK(std::isnan(st.hysteresis));  // no two branches
  CHECK(st.runs == 11);              // alternating signs: as many runs as channels
  CHECK(!st.structured);
  // The same magnitudes in two blocks of like sign: 2 runs, E = 2 * 6 * 5 / 11 + 1 = 6.45
  std::vector<double> blocks(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) blocks[i] = (i < 6 ? 1 : -1) * std::abs(r[i]);
  st = residual_structure(blocks, x, b, g, 1);
  CHECK(st.runs == 2);
  CHECK(st.runs_expected == Approx(2.0 * 6 * 5 / 11 + 1));
  CHECK(st.runs_z < -2.58);
  CHECK(st.structured);
  // The same signs at 0.8 of the size (chi^2 6.4 < 10 dof): the runs are as few, but residuals smaller
  // than their uncertainty are not read as structure (correlated channels cluster their signs)
  for (double& v : blocks) v *= 0.8;
  st = residual_structure(blocks, x, b, g, 1);
  CHECK(st.runs == 2);
  CHECK(st.runs_z < -2.58);
  CHECK(!st.structured);
}

TEST_CASE("structure reasons: a dataset structured while all the channels together are not is named", "[loop]") {
  ResidualStructure all, a, b;
  all.structured = false;  // all the fitted channels: random
  a.structured = true, a.reasons = "chi^2 31 for 11 dof (p = 0.001)";
  b.structured = false;
  CHECK(structure_reasons({{"all fitted", all}, {"two10", a}, {"two", b}}) == "two10: chi^2 31 for 11 dof (p = 0.001)");
  all.structured = true, all.reasons = "trend -1.2 (-4.2 se)";
  CHECK(structure_reasons({{"all fitted", all}, {"two10", a}}) == "trend -1.2 (-4.2 se); two10: chi^2 31 for 11 dof (p = 0.001)");
  a.structured = false;
  all.structured = false;
  CHECK(structure_reasons({{"all fitted", all}, {"two10", a}}).empty());
}

TEST_CASE("signature match: the missing effect is found through a parameter that mimics part of it", "[loop]") {
  // r = -2 s_true + 3 k (k: what the declared parameter does) + small noise: the projection off k
  // leaves -2 s_true's part orthogonal to k; the match gives strength 2 and cosine near 1. A signature
  // that is all k is no match (norm 0); the opposite effect scores cosine -1 and explains nothing.
  const int n = 30;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> k(n), s(n), r(n), opposite(n);
  for (int i = 0; i < n; ++i) {
    k[i] = 1 + 0.1 * i;
    s[i] = std::sin(0.7 * i);
    r[i] = -2 * s[i] + 3 * k[i] + 0.01 * g(rng);
    opposite[i] = -s[i];
  }
  const SignatureMatch m = match_signature({k}, s, r);
  CHECK(m.cosine > 0.999);
  CHECK(m.strength == Approx(2).epsilon(0.01));
  CHECK(m.explained == Approx(m.cosine * m.cosine));
  const SignatureMatch none = match_signature({k}, k, r);
  CHECK(none.norm < 1e-9 * std::sqrt(n));
  const SignatureMatch neg = match_signature({k}, opposite, r);
  CHECK(neg.cosine < -0.999);
  CHECK(neg.explained == 0);
  // Without the projection the parameter's part dominates r and the cosine is far from 1
  CHECK(match_signature({}, s, r).cosine < 0.5);
}

TEST_CASE("replicate scatter: the sd of a seed mean, robust and relative, exactly and from Gaussian replicates", "[loop]") {
  // Median of chi^2_nu / nu by Wilson-Hilferty: nu = 1: (1 - 2/9)^3
  const double m1 = std::pow(1 - 2.0 / 9, 3);
  // Relative: pairs {9, 11}, {90, 110}, {45, 55} all have variance / mean^2 = 0.02; a wild pair {1, 100}
  // does not move the median of four (0.02, 0.02 | 0.02, 0.96); at y = 20 a mean of 2: sqrt(0.02 / m1 / 2) 20
  CHECK(replicate_sd_of_mean({{9, 11}, {90, 110}, {45, 55}, {1, 100}, {7}}, 2, 20) ==
        Approx(std::sqrt(0.02 / m1 / 2) * 20).epsilon(1e-12));
  // Absolute when a group's mean has another sign than y: variances 2 ({-1, 1}) and 2 ({2, 4})
  CHECK(replicate_sd_of_mean({{-1, 1}, {2, 4}}, 3, 5) == Approx(std::sqrt(2 / m1 / 3)).epsilon(1e-12));
  CHECK(std::isnan(replicate_sd_of_mean({{1}, {2}}, 3, 1)));
  CHECK(std::isnan(replicate_sd_of_mean({}, 3, 1)));
  // 200 design points of 3 replicates with a 10 % coefficient of variation about means 1..200: the sd of
  // a 3-seed mean at y = 50 is 0.1 x 50 / sqrt(3) = 2.89. The median of 200 chi^2_2 variances has a
  // relative standard error of about 1/(f(m) m sqrt(4 N)) ~ 1/(0.5 x 0.69 x 28) = 10 % in the variance,
  // 5 % in the sd; Wilson-Hilferty's median is 1.3 % off for nu = 2: 18 % is over 3 se
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<double>> groups;
  for (int p = 1; p <= 200; ++p) groups.push_back({p * (1 + 0.1 * g(rng)), p * (1 + 0.1 * g(rng)), p * (1 + 0.1 * g(rng))});
  CHECK(replicate_sd_of_mean(groups, 3, 50) == Approx(0.1 * 50 / std::sqrt(3.0)).epsilon(0.18));
  // One design point in ten with ten times the scatter: the median barely moves (a pooled variance
  // would grow by 0.1 x 99 = 11 times)
  for (int p = 0; p < 200; p += 10)
    for (double& v : groups[p]) v = (p + 1) + 10 * (v - (p + 1));
  CHECK(replicate_sd_of_mean(groups, 3, 50) == Approx(0.1 * 50 / std::sqrt(3.0)).epsilon(0.25));
}

TEST_CASE("loop passes: a candidate in a slot a kept effect holds is incompatible, one in another slot joins", "[loop]") {
  // The candidates of assets/candidates/compression.yaml after the hysteretic normal contact was kept
  const std::vector<std::pair<std::string, std::vector<std::string>>> hyst = {{"hysteretic", {"contact.normal=hysteretic"}}};
  const std::string hz = incompatible_with_kept({"contact.normal=hertz", "~stages.*.kn_N_m"}, hyst);
  INFO(hz);
  CHECK(hz.find("contact.normal") != std::string::npos);
  CHECK(hz.find("hysteretic") != std::string::npos);
  const std::vector<std::string> capillary = {"contact.cohesion=capillary", "pairs.*.surface_tension_N_m=0.072"};
  CHECK(incompatible_with_kept(capillary, hyst).empty());
  CHECK(incompatible_with_kept({"contact.rolling=epsd"}, hyst).empty());
  CHECK(incompatible_with_kept({"contact.normal=hertz"}, {}).empty());  // nothing kept: everything joins
  // With the bridges kept too, SJKR cohesion would take their slot
  auto both = hyst;
  both.push_back({"capillary", capillary});
  const std::string sj = incompatible_with_kept({"contact.cohesion=sjkr"}, both);
  CHECK(sj.find("contact.cohesion") != std::string::npos);
  CHECK(sj.find("capillary") != std::string::npos);
  // Any key both set counts (not only a slot), a removal occupies nothing
  CHECK(!incompatible_with_kept({"pairs.*.surface_tension_N_m=0.05"}, both).empty());
  CHECK(incompatible_with_kept({"~stages.*.kn_N_m"}, {{"hertz", {"contact.normal=hertz", "~stages.*.kn_N_m"}}}).empty());
}

TEST_CASE("loop passes: kept is the lowest BIC of the candidates whose BIC and held-out chi^2 both fall", "[loop]") {
  // The recalibrated candidates of docs/loop.md's hidden set (BIC after: hysteretic 14.2, hertz 35.3,
  // capillary 74.6; before 115.0 held out, BIC 89.6): the lowest BIC is judged, not the first ranked
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PassChoice c = choose_effect({{35.3, 51.3}, {14.2, 18.5}, {74.6, 10.0}, {nan, 1.0}}, 89.6, 115.0, true);
  CHECK(c.chosen == 1);
  CHECK(c.kept);
  // Its held-out chi^2 not below the model's: not kept, though its BIC falls
  c = choose_effect({{35.3, 136.0}, {14.2, 136.0}}, 89.6, 115.0, true);
  CHECK(c.chosen == 1);
  CHECK(!c.kept);
  CHECK(c.why.find("held-out") != std::string::npos);
  // ... and then the lowest BIC of those that pay is kept (tools/loop/press_two_effects.sh, pass 1:
  // capillary BIC 26.6 with held-out chi^2 3071, hysteretic 57.8 and 15.7, the model before 896)
  c = choose_effect({{26.6, 3071.0}, {57.8, 15.7}}, 80.0, 896.0, true);
  CHECK(c.chosen == 1);
  CHECK(c.kept);
  CHECK(c.why.find("a lower BIC, 26.6") != std::string::npos);
  c = choose_effect({{35.3, 51.3}, {14.2, 136.0}, {20.0, 90.0}}, 89.6, 115.0, true);
  CHECK(c.chosen == 2);  // 35.3 pays too, but 20.0 is the lower
  CHECK(c.kept);
  // ... unless there are no held-out data
  CHECK(choose_effect({{14.2, 136.0}}, 89.6, 0.0, false).kept);
  // BIC not below the model's: it does not pay for its parameter
  c = choose_effect({{93.8, 20.0}}, 36.4, 473.5, true);
  CHECK(c.chosen == 0);
  CHECK(!c.kept);
  CHECK(c.why.find("BIC") != std::string::npos);
  // A candidate whose own parameters ended at their bounds pays on neither count: SJKR at 0 J/m^3
  // (press_two_effects.sh, 40 kPa held out: BIC 44.84 -> 41.97, held-out chi^2 71.2 -> 61.6, its
  // gain the refit of k1 and k2/k1) is not kept; beside it, one within its range that pays is
  c = choose_effect({{41.97, 61.55, true}}, 44.84, 71.18, true);
  CHECK(c.chosen == 0);
  CHECK(!c.kept);
  CHECK(c.why.find("bounds of their ranges") != std::string::npos);
  c = choose_effect({{41.97, 61.55, true}, {43.0, 30.0, false}}, 44.84, 71.18, true);
  CHECK(c.chosen == 1);
  CHECK(c.kept);
  // Nothing gave every channel, or nothing recalibrated
  CHECK(choose_effect({{nan, 1.0}}, 89.6, 115.0, true).chosen == -1);
  CHECK(!choose_effect({}, 89.6, 115.0, true).kept);
}

TEST_CASE("loop recalibrations: the matching ones up to --try; none matching, a refit search of the best-ranked", "[loop]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  using V = std::vector<int>;
  // Cosines in rank order (illustrative values: three that match, one that does not)
  RecalibrationPlan p = plan_recalibrations({0.927, 0.909, 0.51, 0.3}, 2, true);
  CHECK(p.which == V{0, 1});  // --try 2: the two best that match
  CHECK(!p.refit_search);
  CHECK(plan_recalibrations({0.927, 0.3, 0.1}, 3, true).which == V{0});  // only what matches, even below --try
  // The measured second pass on two effects hidden in the small press: rolling 0.300, capillary 0.074,
  // SJKR -0.232. Nothing matches: the two best-ranked are recalibrated (the bridges, second, among them)
  p = plan_recalibrations({0.300, 0.074, -0.232}, 2, true);
  CHECK(p.which == V{0, 1});
  CHECK(p.refit_search);
  // A candidate whose trace run failed (NaN) is never recalibrated; --no-refit-search: nothing
  p = plan_recalibrations({0.2, nan, -0.1}, 2, true);
  CHECK(p.which == V{0, 2});
  CHECK(plan_recalibrations({0.300, 0.074}, 2, false).which.empty());
  CHECK(!plan_recalibrations({nan}, 2, true).refit_search);
  CHECK(plan_recalibrations({0.6, 0.55}, 0, true).which == V{0});  // at least one
}

TEST_CASE("loop passes: the loop goes on only after a kept effect, below the limit, with a candidate left", "[loop]") {
  CHECK(!next_pass(PassEnd::random, 0, 0, 5).go_on);
  CHECK(!next_pass(PassEnd::no_match, 1, 0, 3).go_on);
  CHECK(!next_pass(PassEnd::not_kept, 1, 0, 3).go_on);
  CHECK(next_pass(PassEnd::kept, 1, 0, 3).go_on);  // no limit (the default)
  CHECK(next_pass(PassEnd::kept, 1, 2, 3).go_on);
  const NextPass lim = next_pass(PassEnd::kept, 1, 1, 3);  // --max-effects 1: one pass, as before
  CHECK(!lim.go_on);
  CHECK(lim.why.find("--max-effects") != std::string::npos);
  CHECK(!next_pass(PassEnd::kept, 2, 2, 3).go_on);
  const NextPass none = next_pass(PassEnd::kept, 2, 0, 0);  // every slot taken or every candidate kept
  CHECK(!none.go_on);
  CHECK(none.why.find("no candidate") != std::string::npos);
}
