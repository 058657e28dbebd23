// tiledem loop's numerical pieces (loop.h): the residual's structure and the match of a candidate's
// signature, against residuals whose structure is known by construction. The whole loop on DEM runs:
// tests/scripts/cli_loop.sh.
#include <catch2/catch.hpp>

#include <cmath>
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

TEST_CASE("replicate scatter: the pooled sd of a seed mean, exactly and from Gaussian replicates", "[loop]") {
  // Exact: groups {1, 3} and {10, 14, 12}: squares about the means 2 + 8 = 10 over 1 + 2 dof, variance
  // 10/3; a mean of 2 seeds: sqrt(10/3/2). A single run and an empty group add nothing.
  CHECK(pooled_sd_of_mean({{1, 3}, {10, 14, 12}, {7}, {}}, 2) == Approx(std::sqrt(10.0 / 3 / 2)).epsilon(1e-14));
  CHECK(std::isnan(pooled_sd_of_mean({{1}, {2}}, 3)));
  CHECK(std::isnan(pooled_sd_of_mean({}, 3)));
  // 200 design points of 3 replicates with sd 2 about different means: the estimate of a 3-seed mean's
  // sd, 2/sqrt(3) = 1.155, has 400 dof, a relative standard error of 1/sqrt(800) = 3.5 %; 12 % = 3.4 se
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 2);
  std::vector<std::vector<double>> groups;
  for (int p = 0; p < 200; ++p) groups.push_back({100.0 * p + g(rng), 100.0 * p + g(rng), 100.0 * p + g(rng)});
  CHECK(pooled_sd_of_mean(groups, 3) == Approx(2 / std::sqrt(3.0)).epsilon(0.12));
}
