#include "loop.h"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/special_functions/gamma.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <yaml-cpp/yaml.h>

#include "atomic_file.h"
#include "calibrate.h"
#include "case_file.h"
#include "csv_writer.h"
#include "dataset.h"
#include "format.h"
#include "jobs.h"
#include "plot.h"
#include "schema.h"
#include "sweep.h"

namespace tiledem {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }
double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}
}  // namespace

// ---- Residual structure -------------------------------------------------------------------------------

ResidualStructure residual_structure(const std::vector<double>& r, const std::vector<double>& x,
                                     const std::vector<int>& branch, const std::vector<int>& group, int fitted) {
  ResidualStructure s;
  const int n = static_cast<int>(r.size());
  s.n = n;
  s.dof = std::max(1, n - fitted);
  s.chi2 = dot(r, r);
  s.p_chi2 = boost::math::gamma_q(0.5 * s.dof, 0.5 * s.chi2);
  // x normalised to [-1, 1] within each group
  std::map<int, std::pair<double, double>> range;
  for (int i = 0; i < n; ++i) {
    auto it = range.find(group[i]);
    if (it == range.end()) range[group[i]] = {x[i], x[i]};
    else it->second = {std::min(it->second.first, x[i]), std::max(it->second.second, x[i])};
  }
  std::vector<double> xn(n, 0.0);
  bool have_x = false, have_up = false, have_down = false;
  for (int i = 0; i < n; ++i) {
    const auto [lo, hi] = range[group[i]];
    if (hi > lo) xn[i] = 2 * (x[i] - lo) / (hi - lo) - 1, have_x = true;
    have_up |= branch[i] > 0;
    have_down |= branch[i] < 0;
  }
  const bool have_h = have_up && have_down;
  const int m = 1 + have_x + have_h;
  Eigen::MatrixXd A(n, m);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    int k = 0;
    A(i, k++) = 1;
    if (have_x) A(i, k++) = xn[i];
    if (have_h) A(i, k++) = branch[i];
    b(i) = r[i];
  }
  s.trend = s.trend_se = s.hysteresis = s.hysteresis_se = kNaN;
  std::vector<std::string> why;
  if (n >= m) {
    const Eigen::MatrixXd AtA = A.transpose() * A;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(AtA);
    if (lu.isInvertible()) {
      const Eigen::MatrixXd inv = lu.inverse();
      const Eigen::VectorXd c = inv * (A.transpose() * b);
      // Unit-variance residuals: the coefficients' covariance is (A^T A)^-1
      int k = 0;
      s.intercept = c(k), s.intercept_se = std::sqrt(inv(k, k));
      ++k;
      if (have_x) s.trend = c(k), s.trend_se = std::sqrt(inv(k, k)), ++k;
      if (have_h) s.hysteresis = c(k), s.hysteresis_se = std::sqrt(inv(k, k));
      auto term = [&](const char* name, double v, double se) {
        if (std::isfinite(v) && std::abs(v) > 3 * se) why.push_back(fmtv("%s %+.3g (%.1f se)", name, v, v / se));
      };
      term("intercept", s.intercept, s.intercept_se);
      term("trend", s.trend, s.trend_se);
      term("hysteresis", s.hysteresis, s.hysteresis_se);
    }
  }
  // Wald-Wolfowitz runs test on the signs, in the order given
  int np = 0, nm = 0;
  for (int i = 0; i < n; ++i) (r[i] >= 0 ? np : nm)++;
  s.runs = n > 0 ? 1 : 0;
  for (int i = 1; i < n; ++i) s.runs += (r[i] >= 0) != (r[i - 1] >= 0);
  s.runs_expected = s.runs_z = kNaN;
  if (np > 0 && nm > 0 && n > 2) {
    const double N = n;
    s.runs_expected = 2.0 * np * nm / N + 1;
    const double var = 2.0 * np * nm * (2.0 * np * nm - N) / (N * N * (N - 1));
    s.runs_z = var > 0 ? (s.runs - s.runs_expected) / std::sqrt(var) : kNaN;
    // The runs test takes the channels as independent; those of one curve share their specimens (a
    // stiffer specimen is stiffer in every cycle), so like signs cluster even where nothing is missing.
    // Counted only when the residual is not smaller than its uncertainty (chi^2 >= dof).
    if (std::isfinite(s.runs_z) && s.runs_z < -2.58 && s.chi2 >= s.dof) why.push_back(fmtv("%d sign runs, %.1f expected (z %.2f)", s.runs, s.runs_expected, s.runs_z));
  }
  if (s.p_chi2 < 0.01) why.insert(why.begin(), fmtv("chi^2 %.3g for %d dof (p = %.2g)", s.chi2, s.dof, s.p_chi2));
  s.structured = !why.empty();
  for (const std::string& w : why) s.reasons += (s.reasons.empty() ? "" : "; ") + w;
  return s;
}

std::string structure_reasons(const std::vector<std::pair<std::string, ResidualStructure>>& st) {
  std::string w;
  for (std::size_t i = 0; i < st.size(); ++i)
    if (st[i].second.structured)
      w += (w.empty() ? "" : "; ") + (i == 0 ? std::string() : st[i].first + ": ") + st[i].second.reasons;
  return w;
}

double replicate_sd_of_mean(const std::vector<std::vector<double>>& groups, std::size_t n, double y) {
  std::vector<double> var, mean, dof;
  for (const std::vector<double>& x : groups) {
    if (x.size() < 2) continue;
    double m = 0, ss = 0;
    for (double v : x) m += v / x.size();
    for (double v : x) ss += (v - m) * (v - m);
    var.push_back(ss / (x.size() - 1)), mean.push_back(m), dof.push_back(x.size() - 1.0);
  }
  if (var.empty() || n == 0 || !std::isfinite(y)) return kNaN;
  bool relative = y != 0;
  for (double m : mean) relative &= m != 0 && (m > 0) == (y > 0);
  if (relative)
    for (std::size_t k = 0; k < var.size(); ++k) var[k] /= mean[k] * mean[k];
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  };
  const double nu = median(dof);
  const double m_chi2 = std::pow(1 - 2 / (9 * nu), 3);  // median of chi^2_nu / nu (Wilson-Hilferty)
  const double v = median(var) / m_chi2;
  return std::sqrt(v / n) * (relative ? std::fabs(y) : 1.0);
}

SignatureMatch match_signature(const std::vector<std::vector<double>>& sensitivities, const std::vector<double>& s,
                               const std::vector<double>& r) {
  const int n = static_cast<int>(r.size());
  Eigen::VectorXd sv(n), rv(n);
  for (int i = 0; i < n; ++i) sv(i) = s[i], rv(i) = r[i];
  if (!sensitivities.empty()) {
    Eigen::MatrixXd S(n, sensitivities.size());
    for (std::size_t k = 0; k < sensitivities.size(); ++k)
      for (int i = 0; i < n; ++i) S(i, k) = sensitivities[k][i];
    // Projection off the columns of S (what the declared parameters can do)
    const auto qr = S.colPivHouseholderQr();
    sv -= S * qr.solve(sv);
    rv -= S * qr.solve(rv);
  }
  SignatureMatch m;
  m.norm = sv.norm();
  const double rn = rv.norm();
  if (m.norm <= 0 || rn <= 0) return m;
  m.cosine = -sv.dot(rv) / (m.norm * rn);
  m.strength = -sv.dot(rv) / (m.norm * m.norm);
  m.explained = m.strength > 0 ? m.cosine * m.cosine : 0;
  return m;
}

std::string incompatible_with_kept(const std::vector<std::string>& set,
                                   const std::vector<std::pair<std::string, std::vector<std::string>>>& kept) {
  auto key_of = [](const std::string& s) { return s.substr(0, s.find('=')); };
  for (const std::string& a : set) {
    if (a.empty() || a[0] == '~' || a.find('=') == std::string::npos) continue;
    for (const auto& [name, ks] : kept)
      for (const std::string& b : ks)
        if (!b.empty() && b[0] != '~' && b.find('=') != std::string::npos && key_of(b) == key_of(a))
          return "sets `" + key_of(a) + "`, which the kept `" + name + "` holds (`" + b + "`): it would replace it, not add to it";
  }
  return "";
}

PassChoice choose_effect(const std::vector<TriedFit>& tried, double bic_now, double held_out_now, bool have_held_out) {
  PassChoice c;
  int best = -1, best_paying = -1;  // the lowest BIC of all, and of those that pay and improve the held-out data
  for (std::size_t k = 0; k < tried.size(); ++k) {
    const TriedFit& t = tried[k];
    if (!std::isfinite(t.bic)) continue;
    const int q = static_cast<int>(k);
    if (best < 0 || t.bic < tried[best].bic) best = q;
    const bool pays = !t.at_bound && t.bic < bic_now && (!have_held_out || t.held_out_chi2 < held_out_now);
    if (pays && (best_paying < 0 || t.bic < tried[best_paying].bic)) best_paying = q;
  }
  if (best < 0) {
    c.why = tried.empty() ? "nothing recalibrated" : "no recalibrated candidate gave every channel at its fit";
    return c;
  }
  if (best_paying >= 0) {
    const TriedFit& t = tried[best_paying];
    c.chosen = best_paying;
    c.kept = true;
    c.why = fmtv("BIC %.4g -> %.4g", bic_now, t.bic) +
            (have_held_out ? fmtv(", held-out chi^2 %.4g -> %.4g", held_out_now, t.held_out_chi2) : std::string());
    if (best_paying != best)  // a lower BIC that the held-out data refuse: a fit to the fitted sets only
      c.why += fmtv(" (a lower BIC, %.4g, made the held-out chi^2 %.4g, not below %.4g)", tried[best].bic,
                    tried[best].held_out_chi2, held_out_now);
    return c;
  }
  c.chosen = best;
  const TriedFit& t = tried[best];
  if (t.at_bound && t.bic < bic_now && (!have_held_out || t.held_out_chi2 < held_out_now))
    c.why = fmtv("its own parameters end at the bounds of their ranges (BIC %.4g, below %.4g, from the refit of the "
                 "model's parameters: the fit switched the effect off or needs a wider range)", t.bic, bic_now);
  else if (!(t.bic < bic_now)) c.why = fmtv("it does not pay for its parameters (BIC %.4g, not below %.4g)", t.bic, bic_now);
  else c.why = fmtv("the held-out datasets do not improve (chi^2 %.4g, not below %.4g)", t.held_out_chi2, held_out_now);
  return c;
}

RecalibrationPlan plan_recalibrations(const std::vector<double>& cosines, int n_try, bool refit_unmatched) {
  RecalibrationPlan p;
  const int cap = std::max(1, n_try);
  for (std::size_t q = 0; q < cosines.size() && static_cast<int>(p.which.size()) < cap; ++q)
    if (cosines[q] >= 0.5) p.which.push_back(static_cast<int>(q));
  if (!p.which.empty() || !refit_unmatched) return p;
  for (std::size_t q = 0; q < cosines.size() && static_cast<int>(p.which.size()) < cap; ++q)
    if (std::isfinite(cosines[q])) p.which.push_back(static_cast<int>(q));
  p.refit_search = !p.which.empty();
  return p;
}

NextPass next_pass(PassEnd end, int effects_kept, int max_effects, int candidates_left) {
  switch (end) {
    case PassEnd::random: return {false, "the residual is random within the uncertainty: nothing is missing"};
    case PassEnd::no_match: return {false, "the residual is structured, but no candidate matches it (best cosine below 0.5)"};
    case PassEnd::not_kept: return {false, "the candidates tried do not pay (BIC) or do not improve the held-out data"};
    case PassEnd::kept: break;
  }
  if (max_effects > 0 && effects_kept >= max_effects)
    return {false, fmtv("the limit of %d effect%s is reached (--max-effects)", max_effects, max_effects == 1 ? "" : "s")};
  if (candidates_left <= 0) return {false, "no candidate is left that could join the kept effects"};
  return {true, ""};
}

namespace {

// ---- Candidates ---------------------------------------------------------------------------------------

struct Candidate {
  std::string name, source;
  std::vector<std::string> set, nominal, params;
  std::vector<std::string> replaces;  // declared parameters (keys) it replaces: dropped when it is added
  int line = 0;
};

std::vector<Candidate> load_candidates(const std::string& path, std::vector<std::string>& problems) {
  std::vector<Candidate> out;
  std::ifstream in(path);
  if (!in) {
    problems.push_back(path + ": cannot read the candidates file");
    return out;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  YAML::Node root;
  try {
    root = parse_yaml_document(ss.str(), path);
  } catch (const CaseError& e) {
    for (const CaseProblem& p : e.problems()) problems.push_back(p.text());
    return out;
  }
  auto at = [&](const YAML::Node& n) { return path + ":" + std::to_string(n.Mark().line + 1) + ": "; };
  if (!root.IsMap() || !root["candidates"] || !root["candidates"].IsSequence() || root["candidates"].size() == 0) {
    problems.push_back(path + ": expected `candidates:`, a list of {name, source, set, nominal, params[, replaces]}");
    return out;
  }
  for (std::size_t i = 0; i < root["candidates"].size(); ++i) {
    const YAML::Node c = root["candidates"][i];
    const std::string where = "candidates." + std::to_string(i);
    if (!c.IsMap()) {
      problems.push_back(at(c) + where + ": expected a map {name, source, set, nominal, params[, replaces]}");
      continue;
    }
    Candidate k;
    k.line = c.Mark().line + 1;
    for (const auto& kv : c) {
      const std::string key = kv.first.as<std::string>();
      if (key != "name" && key != "source" && key != "set" && key != "nominal" && key != "params" && key != "replaces")
        problems.push_back(at(kv.first) + where + "." + key + ": unknown key (name, source, set, nominal, params, replaces)");
    }
    for (const char* key : {"name", "source"}) {
      if (!c[key] || !c[key].IsScalar() || c[key].Scalar().empty())
        problems.push_back(at(c) + where + "." + key + ": required, a text");
    }
    if (c["name"] && c["name"].IsScalar()) k.name = c["name"].Scalar();
    if (c["source"] && c["source"].IsScalar()) k.source = c["source"].Scalar();
    for (auto [key, dst] : {std::pair<const char*, std::vector<std::string>*>{"set", &k.set}, {"nominal", &k.nominal},
                            {"params", &k.params}}) {
      const YAML::Node l = c[key];
      if (!l || !l.IsSequence() || (l.size() == 0 && std::string(key) != "set")) {
        problems.push_back(at(c) + where + "." + key + ": required, a list of `key.path=value`" +
                           (std::string(key) == "params" ? " ranges (`pairs.*.k2_over_k1=[1.05,6]`)" : ""));
        continue;
      }
      const bool removals = std::string(key) == "set";  // `~key.path`: remove a key of the case
      for (const YAML::Node& e : l) {
        const bool removal = removals && e.IsScalar() && !e.Scalar().empty() && e.Scalar()[0] == '~';
        if (!e.IsScalar() || (!removal && e.Scalar().find('=') == std::string::npos))
          problems.push_back(at(e) + where + "." + key + ": expected `key.path=value`" + (removals ? " or `~key.path`" : ""));
        else
          dst->push_back(e.Scalar());
      }
    }
    if (const YAML::Node l = c["replaces"]) {
      if (!l.IsSequence() || l.size() == 0)
        problems.push_back(at(l) + where + ".replaces: a list of parameter key paths (`pairs.*.kn_N_m`)");
      else
        for (const YAML::Node& e : l) {
          if (!e.IsScalar() || e.Scalar().empty() || e.Scalar().find('=') != std::string::npos)
            problems.push_back(at(e) + where + ".replaces: expected a parameter key path (`pairs.*.kn_N_m`), no value");
          else
            k.replaces.push_back(e.Scalar());
        }
    }
    for (const std::string& p : k.params) {
      try {
        parse_calibration_parameter(p);
      } catch (const CaseError& e) {
        for (const CaseProblem& q : e.problems()) problems.push_back(path + ":" + std::to_string(k.line) + ": " + where + ".params: " + q.text());
      }
    }
    for (const Candidate& o : out)
      if (o.name == k.name) problems.push_back(at(c) + where + ".name: `" + k.name + "` is given twice");
    out.push_back(k);
  }
  return out;
}

// The fit of one calibration: its parameters, the simulation scatter per channel, its runs.
struct CalResult {
  std::vector<CalibrationParameter> params;
  std::vector<double> theta, sd;
  std::vector<bool> at_bound;    // per parameter: its fit at a bound of its range
  std::vector<double> noise_sd;  // per channel of the fitted datasets
  int runs = 0;
  json j;
};

CalResult read_calibration(const std::string& dir, const std::vector<std::string>& param_args) {
  CalResult c;
  std::ifstream in(fs::path(dir) / "calibration.json");
  c.j = json::parse(in);
  for (const std::string& a : param_args) c.params.push_back(parse_calibration_parameter(a));
  for (const auto& p : c.j.at("parameters")) {
    c.theta.push_back(p.at("value").get<double>());
    c.sd.push_back(p.at("sd").is_number() ? p.at("sd").get<double>() : kNaN);
    c.at_bound.push_back(p.value("at_bound", false));
  }
  for (const auto& r : c.j.at("residuals")) c.noise_sd.push_back(r.at("simulation_noise_sd").get<double>());
  c.runs = c.j.at("simulations").at("runs").get<int>();
  return c;
}

std::vector<std::string> fitted_settings(const CalResult& c) {
  std::vector<std::string> s;
  for (std::size_t k = 0; k < c.params.size(); ++k) s.push_back(c.params[k].setting(c.theta[k]));
  return s;
}

// The completed runs of a calibration (folder `dir`) on the datasets `ds`: where it ran (dataset,
// design point, the parameters in the unit cube) and the channels it gave.
struct CalRunValues {
  std::size_t dataset = 0;
  int batch = 0, point = 0;
  std::vector<double> u, values;
};
std::vector<CalRunValues> calibration_run_values(const std::string& dir, const CalResult& c, const std::vector<Dataset>& ds) {
  std::vector<CalRunValues> out;
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < ds.size(); ++i) by_name[ds[i].name] = i;
  for (const auto& r : c.j.at("simulations").at("list")) {
    if (r.at("status") != "completed" || !by_name.count(r.at("dataset").get<std::string>())) continue;
    CalRunValues v;
    v.dataset = by_name[r.at("dataset").get<std::string>()];
    v.batch = r.at("batch").get<int>();
    v.point = r.at("point").get<int>();
    SweepRun sr;
    const std::string rd = (fs::path(dir) / r.at("folder").get<std::string>()).string();
    if (!read_run_summary(rd, sr)) continue;
    std::vector<std::string> why;
    v.values = simulated_values(ds[v.dataset], rd, sr.metrics, why);
    for (std::size_t k = 0; k < c.params.size(); ++k) v.u.push_back(c.params[k].unit(r.at("values").at(k).get<double>()));
    out.push_back(std::move(v));
  }
  return out;
}

// The scatter of a mean over `nseeds` specimens, per channel of `ch` (the datasets' channels in order)
// at the model's values y (indexed like ch): replicate_sd_of_mean of the calibration's runs grouped by
// design point (one run per seed at each). Empty with fewer than two seeds or no point with two
// completed runs.
std::vector<double> replicate_sd(const std::vector<CalRunValues>& runs, const std::vector<Channel>& ch, std::size_t nseeds,
                                 const std::vector<double>& y) {
  if (nseeds < 2) return {};
  std::map<std::size_t, std::size_t> first;  // dataset -> its first channel
  for (std::size_t c = ch.size(); c-- > 0;) first[ch[c].dataset] = c;
  std::map<std::tuple<std::size_t, int, int>, std::vector<const CalRunValues*>> at;
  for (const CalRunValues& r : runs) at[{r.dataset, r.batch, r.point}].push_back(&r);
  std::vector<std::vector<std::vector<double>>> groups(ch.size());  // per channel: the points' replicates
  for (const auto& [key, rs] : at) {
    const std::size_t c0 = first.count(std::get<0>(key)) ? first[std::get<0>(key)] : ch.size();
    for (std::size_t c = c0; c < ch.size() && ch[c].dataset == std::get<0>(key); ++c) {
      std::vector<double> x;
      for (const CalRunValues* r : rs)
        if (c - c0 < r->values.size() && std::isfinite(r->values[c - c0])) x.push_back(r->values[c - c0]);
      groups[c].push_back(x);
    }
  }
  std::vector<double> sd(ch.size(), kNaN);
  bool any = false;
  for (std::size_t c = 0; c < ch.size(); ++c) {
    sd[c] = replicate_sd_of_mean(groups[c], nseeds, c < y.size() ? y[c] : kNaN);
    any |= std::isfinite(sd[c]);
  }
  return any ? sd : std::vector<double>{};
}

// The sensitivities of the fitted channels to the calibration's parameters, per unit of the unit cube,
// divided by s: least-squares slopes over the calibration's completed runs (a global linear model of
// each channel across the design; enough to take out what the parameters can mimic).
std::vector<std::vector<double>> sensitivities(const std::vector<CalRunValues>& runs, const CalResult& c,
                                               const std::vector<Dataset>& ds, const std::vector<Channel>& ch,
                                               const std::vector<double>& s) {
  const std::size_t p = c.params.size();
  std::vector<std::vector<double>> out(p, std::vector<double>(ch.size(), 0.0));
  // Per dataset: rows (u, values)
  std::vector<std::vector<std::pair<std::vector<double>, std::vector<double>>>> rows(ds.size());
  for (const CalRunValues& r : runs) rows[r.dataset].push_back({r.u, r.values});
  std::size_t first = 0;
  for (std::size_t i = 0; i < ds.size(); ++i) {
    std::size_t nch = 0;
    while (first + nch < ch.size() && ch[first + nch].dataset == i) ++nch;
    for (std::size_t q = 0; q < nch; ++q) {
      std::vector<std::pair<std::vector<double>, double>> pts;
      for (const auto& [u, v] : rows[i])
        if (q < v.size() && std::isfinite(v[q])) pts.push_back({u, v[q]});
      if (pts.size() < p + 1) continue;
      Eigen::MatrixXd A(pts.size(), p + 1);
      Eigen::VectorXd y(pts.size());
      for (std::size_t m = 0; m < pts.size(); ++m) {
        A(m, 0) = 1;
        for (std::size_t k = 0; k < p; ++k) A(m, k + 1) = pts[m].first[k];
        y(m) = pts[m].second;
      }
      const Eigen::VectorXd b = A.colPivHouseholderQr().solve(y);
      for (std::size_t k = 0; k < p; ++k) out[k][first + q] = b(k + 1) / s[first + q];
    }
    first += nch;
  }
  return out;
}

// Channel c's control variable, group (observable) and branch
struct ChannelShape {
  std::vector<double> x;
  std::vector<int> group, branch;
};
ChannelShape shape_of(const std::vector<Dataset>& ds, const std::vector<Channel>& ch, std::size_t from, std::size_t to) {
  ChannelShape s;
  for (std::size_t c = from; c < to; ++c) {
    const Observable& o = ds[ch[c].dataset].observables[ch[c].observable];
    s.x.push_back(o.is_curve() ? o.points[ch[c].point].x : 0.0);
    s.group.push_back(static_cast<int>(ch[c].dataset * 10000 + ch[c].observable));
    s.branch.push_back(o.branch == "unloading" ? 1 : o.branch == "loading" ? -1 : 0);
  }
  return s;
}

ordered_json structure_json(const ResidualStructure& s) {
  ordered_json j;
  j["channels"] = s.n;
  j["dof"] = s.dof;
  j["chi2"] = s.chi2;
  j["p_chi2"] = s.p_chi2;
  j["intercept"] = {s.intercept, s.intercept_se};
  j["trend"] = {num(s.trend), num(s.trend_se)};
  j["hysteresis"] = {num(s.hysteresis), num(s.hysteresis_se)};
  j["sign_runs"] = s.runs;
  j["sign_runs_expected"] = num(s.runs_expected);
  j["sign_runs_z"] = num(s.runs_z);
  j["verdict"] = s.structured ? "structured" : "random within the uncertainty: nothing missing";
  j["reasons"] = s.reasons;
  return j;
}

std::string structure_row(const std::string& what, const ResidualStructure& s) {
  auto pm = [](double v, double se) { return std::isfinite(v) ? fmtv("%+.2f ± %.2f", v, se) : std::string("-"); };
  return "| " + what + fmtv(" | %d | %.3g | %.2g | ", s.dof, s.chi2, s.p_chi2) + pm(s.intercept, s.intercept_se) + " | " +
         pm(s.trend, s.trend_se) + " | " + pm(s.hysteresis, s.hysteresis_se) + " | " +
         (std::isfinite(s.runs_z) ? fmtv("%d (%.1f, z %+.2f)", s.runs, s.runs_expected, s.runs_z) : fmtv("%d", s.runs)) + " | " +
         (s.structured ? "**structured**: " + s.reasons : std::string("random within the uncertainty: nothing missing")) + " |\n";
}

}  // namespace

int run_loop_command(const LoopOptions& opt, std::ostream& log) {
  std::vector<std::string> problems;
  if (opt.out_dir.empty()) problems.push_back("--out: the loop needs an output folder");
  if (opt.candidates.empty()) problems.push_back("--candidates: give the candidates file (docs/loop.md)");
  std::vector<Candidate> cands = opt.candidates.empty() ? std::vector<Candidate>{} : load_candidates(opt.candidates, problems);
  std::vector<Dataset> ds;  // fitted, then held out
  std::vector<std::string> all = opt.datasets;
  all.insert(all.end(), opt.held_out.begin(), opt.held_out.end());
  for (const std::string& p : all) {
    try {
      ds.push_back(load_dataset(p));
    } catch (const CaseError& e) {
      for (const CaseProblem& q : e.problems()) problems.push_back(q.text());
    }
  }
  std::vector<CalibrationParameter> params;
  for (const std::string& a : opt.params) {
    try {
      params.push_back(parse_calibration_parameter(a));
    } catch (const CaseError& e) {
      for (const CaseProblem& q : e.problems()) problems.push_back(q.text());
    }
  }
  if (opt.datasets.empty()) problems.push_back("give at least one dataset to fit");
  if (problems.empty())
    for (const Candidate& c : cands) {
      for (const std::string& a : c.params)
        for (const CalibrationParameter& p : params)
          if (parse_calibration_parameter(a).key == p.key)
            problems.push_back(opt.candidates + ":" + std::to_string(c.line) + ": candidate `" + c.name + "`: `" + p.key +
                               "` is already a declared parameter (--params)");
      for (const Dataset& d : ds) {
        std::vector<std::string> sets = d.overrides;
        sets.insert(sets.end(), c.set.begin(), c.set.end());
        sets.insert(sets.end(), c.nominal.begin(), c.nominal.end());
        try {
          load_case(d.case_path, sets);
        } catch (const CaseError& e) {
          for (const CaseProblem& q : e.problems())
            problems.push_back(opt.candidates + ":" + std::to_string(c.line) + ": candidate `" + c.name + "` on " + d.file +
                               ": " + q.text());
        }
      }
    }
  if (!problems.empty()) {
    for (const std::string& p : problems) std::cerr << p << "\n";
    std::cerr << "tiledem: the loop has " << problems.size() << " problem" << (problems.size() == 1 ? "" : "s")
              << "; nothing was run\n";
    return 2;
  }
  const std::size_t nfit = opt.datasets.size();
  const std::vector<Dataset> fitted(ds.begin(), ds.begin() + nfit);
  const std::vector<Channel> ch = dataset_channels(ds);
  std::size_t nfit_ch = 0;
  while (nfit_ch < ch.size() && ch[nfit_ch].dataset < nfit) ++nfit_ch;
  const fs::path out(opt.out_dir);
  fs::create_directories(out);
  int sims = 0;

  try {
    // 1. Calibrate the declared parameters
    log << "== loop 1/4: calibrate the declared parameters (" << (out / "before").string() << ")\n";
    CalibrateOptions c0;
    static_cast<JobSettings&>(c0) = opt;  // jobs, threads, run timeout, binary
    c0.datasets = opt.datasets;
    c0.params = opt.params;
    c0.out_dir = (out / "before").string();
    c0.budget = opt.budget;
    c0.points_per_param = opt.points_per_param;
    c0.seeds = opt.seeds;
    c0.plots = opt.plots;
    int rc = run_calibrate_command(c0, log);
    if (rc != 0) return rc;
    const CalResult before = read_calibration(c0.out_dir, opt.params);
    sims += before.runs;
    // Runs at one parameter set: every dataset of the first `nds`, each at every --seeds value (the case's
    // own seed when none), in that order; their channels are the means over the seeds (a candidate's
    // signature is then the mean of paired differences: the same specimens with and without it)
    const std::vector<std::string> seeds = opt.seeds.empty() ? std::vector<std::string>{""} : opt.seeds;
    const std::size_t nseeds = seeds.size();
    auto add_runs = [&](std::vector<DatasetRun>& v, const std::string& label, const std::vector<std::string>& set,
                        std::size_t nds) {
      for (std::size_t i = 0; i < nds; ++i)
        for (const std::string& sd : seeds) {
          std::vector<std::string> st = set;
          if (!sd.empty()) st.push_back("seed=" + sd);
          v.push_back(dataset_run(ds[i], i, sd.empty() ? label : label + "-s" + safe_name(sd), st));
        }
    };
    // The mean channels of v[from, from + nds * nseeds) into y (indexed like ch); "" or why one failed
    auto mean_of = [&](const std::vector<DatasetRun>& v, std::size_t from, std::size_t nds, std::vector<double>& y) {
      std::string failed;
      std::vector<double> sum(ch.size(), 0.0);
      std::vector<int> cnt(ch.size(), 0);
      for (std::size_t j = from; j < from + nds * nseeds; ++j) {
        const DatasetRun& t = v[j];
        if (t.run.status != "completed" && failed.empty()) failed = t.run.status + ": " + t.run.message;
        std::size_t c0 = 0;
        while (c0 < ch.size() && ch[c0].dataset != t.dataset) ++c0;
        for (std::size_t q = 0; q < t.values.size() && c0 + q < ch.size(); ++q)
          if (std::isfinite(t.values[q])) sum[c0 + q] += t.values[q], ++cnt[c0 + q];
      }
      for (std::size_t c = 0; c < ch.size(); ++c)
        if (ch[c].dataset < nds) y[c] = cnt[c] == static_cast<int>(nseeds) ? sum[c] / nseeds : kNaN;
      return failed;
    };

    // 2. The residual: a run at the fit per dataset (and seed)
    log << "== loop 2/4: the residual (a run at the fit per dataset)\n";
    const std::string tdir = (out / "trace").string();
    std::vector<DatasetRun> base;
    add_runs(base, "before", fitted_settings(before), ds.size());
    rc = run_dataset_jobs(opt, tdir, ds, base, log);
    sims += static_cast<int>(base.size());
    if (rc == 130) return 130;
    for (const DatasetRun& t : base)
      if (t.run.status != "completed") {
        std::cerr << "tiledem: error: the run at the fit of " << ds[t.dataset].name << " " << t.run.status << ": "
                  << t.run.message << " (" << (fs::path(tdir) / t.run.folder).string() << ")\n";
        return 3;
      }
    std::vector<double> y0(ch.size(), kNaN);
    mean_of(base, 0, ds.size(), y0);
    // s per channel: the measurement's uncertainty and the simulation's scatter (the same weights before
    // and after, so that the chi^2 compare). The scatter: with --seeds that of a seed mean, from the
    // replicates of the first calibration's design points and of the runs at the fit
    // (replicate_sd_of_mean: robust to a point whose runs scatter wildly, relative where the values
    // keep one sign); without, the noise of the calibration's surrogate. Held-out channels: the
    // uncertainty alone.
    const std::vector<CalRunValues> before_runs =
        calibration_run_values(c0.out_dir, before, std::vector<Dataset>(ds.begin(), ds.begin() + nfit));
    std::vector<CalRunValues> replicates = before_runs;
    for (const DatasetRun& t : base)
      if (t.dataset < nfit) replicates.push_back({t.dataset, -1, 0, {}, t.values});
    const std::vector<double> rep_sd =
        replicate_sd(replicates, std::vector<Channel>(ch.begin(), ch.begin() + nfit_ch), opt.seeds.size(), y0);
    std::vector<double> s(ch.size()), sim_sd(ch.size(), 0.0);
    for (std::size_t c = 0; c < ch.size(); ++c) {
      if (!rep_sd.empty()) {
        if (c < nfit_ch) sim_sd[c] = std::isfinite(rep_sd[c]) ? rep_sd[c] : 0.0;
      } else if (c < nfit_ch && c < before.noise_sd.size()) {
        sim_sd[c] = before.noise_sd[c];
      }
      s[c] = std::sqrt(ch[c].uncertainty * ch[c].uncertainty + sim_sd[c] * sim_sd[c]);
    }
    auto residual = [&](const std::vector<double>& y, std::size_t from, std::size_t to) {
      std::vector<double> r;
      for (std::size_t c = from; c < to; ++c) r.push_back((y[c] - ch[c].measured) / s[c]);
      return r;
    };
    const std::vector<double> r0 = residual(y0, 0, nfit_ch);
    for (double v : r0)
      if (!std::isfinite(v)) {
        std::cerr << "tiledem: error: the run at the fit does not give every channel (a curve that does not reach a "
                     "measured x?)\n";
        return 3;
      }
    const int p0 = static_cast<int>(params.size());
    auto structures = [&](const std::vector<double>& r, int p) {
      std::vector<std::pair<std::string, ResidualStructure>> out_s;
      const ChannelShape all_shape = shape_of(ds, ch, 0, nfit_ch);
      out_s.push_back({"all fitted", residual_structure(r, all_shape.x, all_shape.branch, all_shape.group, p)});
      std::size_t from = 0;
      for (std::size_t i = 0; i < nfit && nfit > 1; ++i) {
        std::size_t to = from;
        while (to < nfit_ch && ch[to].dataset == i) ++to;
        const ChannelShape sh = shape_of(ds, ch, from, to);
        const std::vector<double> ri(r.begin() + from, r.begin() + to);
        // Each dataset's share of the parameters: p n_i / n
        out_s.push_back({ds[i].name, residual_structure(ri, sh.x, sh.branch, sh.group,
                                                         static_cast<int>(std::lround(double(p) * (to - from) / nfit_ch)))});
        from = to;
      }
      return out_s;
    };
    const auto st0 = structures(r0, p0);
    bool structured = false;
    for (const auto& [n, st] : st0) structured |= st.structured;
    log << "residual: " << (structured ? "structured: " + structure_reasons(st0) : "random within the uncertainty: nothing missing")
        << fmtv(" (chi^2 %.3g for %d dof)\n", st0[0].second.chi2, st0[0].second.dof);

    // 3-4. Passes: trace, add the best, and, while an effect was kept and the residual at the new fit is
    // still structured, again with the kept effects part of the model (docs/loop.md, "Passes")
    struct Ranked {
      std::size_t cand;
      SignatureMatch m;
      std::vector<double> sig;
      std::string status;
    };
    struct Tried {
      std::size_t cand = 0;
      CalResult after;
      std::vector<std::string> param_args, set;  // the model with it: parameters (--params), settings
      std::vector<double> y1, r1;
      double chi2 = kNaN, ho = kNaN;
      int p = 0;
      std::vector<std::pair<std::string, ResidualStructure>> st;
      std::string dir;
    };
    // The model a pass starts from: the declared one, then with each kept effect
    struct Model {
      std::vector<std::string> param_args, set;  // calibrated parameters, the kept effects' settings
      CalResult cal;
      std::string cal_dir;
      std::vector<double> y, r;                  // at its fit: every channel; the fitted residual
      std::vector<std::pair<std::string, ResidualStructure>> st;
      double chi2 = 0, ho = 0;
      int p = 0;
      std::string name;                          // "declared", "+ hysteretic", ...
    };
    struct Pass {
      int k = 1;
      Model from;
      bool structured = false;
      std::vector<Ranked> ranking;               // traced (sorted), then the skipped ones
      std::vector<Tried> tried;
      PassChoice choice;
      bool refit_search = false;  // none matched: the best-ranked recalibrated anyway (plan_recalibrations)
      std::string conclusion;
      int sims = 0;
    };
    const int n = static_cast<int>(nfit_ch);
    const bool held = ch.size() > nfit_ch;
    auto bic = [&](double chi2, int p) { return chi2 + p * std::log(double(n)); };
    auto chi2_of = [](const std::vector<double>& r) {
      double x = 0;
      for (double v : r) x += v * v;
      return x;
    };
    // chi^2 per dataset of the values y (fitted and held out)
    auto chi2_by_dataset = [&](const std::vector<double>& y) {
      std::vector<double> c(ds.size(), 0.0);
      for (std::size_t q = 0; q < ch.size(); ++q) {
        const double r = (y[q] - ch[q].measured) / s[q];
        c[ch[q].dataset] += r * r;
      }
      return c;
    };
    auto is_structured = [](const std::vector<std::pair<std::string, ResidualStructure>>& st) {
      bool x = false;
      for (const auto& [nm, v] : st) x |= v.structured;
      return x;
    };
    Model m0;
    m0.param_args = opt.params;
    m0.cal = before;
    m0.cal_dir = c0.out_dir;
    m0.y = y0, m0.r = r0, m0.st = st0;
    m0.chi2 = chi2_of(r0), m0.ho = chi2_of(residual(y0, nfit_ch, ch.size()));
    m0.p = p0;
    m0.name = "declared";
    std::vector<Model> models = {m0};  // the declared model, then after each kept effect
    std::vector<std::pair<std::string, std::vector<std::string>>> kept;  // (name, set) of the kept effects
    std::vector<std::size_t> kept_cands;
    std::vector<Pass> passes;
    std::string stop_why;
    const int ntry = std::max(1, opt.try_count);
    const std::vector<Channel> fit_ch(ch.begin(), ch.begin() + nfit_ch);
    for (int k = 1;; ++k) {
      Pass P;
      P.k = k;
      P.from = models.back();
      const Model& M = P.from;
      P.structured = is_structured(M.st);
      const std::string tag = k == 1 ? "" : fmtv("p%d-", k);
      log << fmtv("== loop pass %d (model: %s): ", k, M.name.c_str())
          << (P.structured ? "residual structured: " + structure_reasons(M.st) : std::string("residual random within the uncertainty"))
          << fmtv(" (chi^2 %.3g for %d dof)\n", M.st[0].second.chi2, M.st[0].second.dof);
      // The candidates: those not kept, and compatible with the kept ones (the rest skipped, with why)
      std::vector<std::size_t> traced;
      std::vector<Ranked> skipped;
      for (std::size_t q = 0; q < cands.size(); ++q) {
        if (std::find(kept_cands.begin(), kept_cands.end(), q) != kept_cands.end()) continue;
        const std::string why = incompatible_with_kept(cands[q].set, kept);
        if (why.empty()) traced.push_back(q);
        else skipped.push_back({q, {}, {}, "skipped: " + why});
      }
      PassEnd end = PassEnd::random;
      if (P.structured && !traced.empty()) {
        log << "== loop pass " << k << ": the trace (" << traced.size() << " candidate" << (traced.size() == 1 ? "" : "s")
            << ", a run each per fitted dataset)\n";
        for (const Ranked& sk : skipped) log << "  " << cands[sk.cand].name << ": " << sk.status << "\n";
        std::vector<DatasetRun> cr;
        for (std::size_t q : traced) {
          std::vector<std::string> set = M.set;
          for (const std::string& x : fitted_settings(M.cal)) set.push_back(x);
          set.insert(set.end(), cands[q].set.begin(), cands[q].set.end());
          set.insert(set.end(), cands[q].nominal.begin(), cands[q].nominal.end());
          add_runs(cr, tag + cands[q].name, set, nfit);
        }
        rc = run_dataset_jobs(opt, tdir, ds, cr, log);
        sims += static_cast<int>(cr.size()), P.sims += static_cast<int>(cr.size());
        if (rc == 130) return 130;
        const auto S = sensitivities(calibration_run_values(M.cal_dir, M.cal, fitted), M.cal, fitted, fit_ch, s);
        for (std::size_t j = 0; j < traced.size(); ++j) {
          Ranked rk{traced[j], {}, {}, "completed"};
          std::vector<double> y(ch.size(), kNaN);
          const std::string failed = mean_of(cr, j * nfit * nseeds, nfit, y);
          if (!failed.empty()) rk.status = failed;
          for (std::size_t q = 0; q < nfit_ch; ++q) {
            rk.sig.push_back((y[q] - M.y[q]) / s[q]);
            if (!std::isfinite(rk.sig.back()) && rk.status == "completed") rk.status = "its run does not give every channel";
          }
          if (rk.status == "completed") rk.m = match_signature(S, rk.sig, M.r);
          P.ranking.push_back(rk);
        }
        std::stable_sort(P.ranking.begin(), P.ranking.end(), [](const Ranked& a, const Ranked& b) {
          const bool ao = a.status == "completed", bo = b.status == "completed";
          if (ao != bo) return ao;
          return a.m.cosine > b.m.cosine;
        });
        for (const Ranked& rk : P.ranking)
          log << fmtv("  %-16s cosine %+.3f strength %.3g explains %.0f %%", cands[rk.cand].name.c_str(), rk.m.cosine,
                      rk.m.strength, 100 * rk.m.explained)
              << (rk.status == "completed" ? "" : " (" + rk.status + ")") << "\n";
        // Recalibrate the best-ranked that match (up to --try, cosine >= 0.5; none matching: the --try
        // best-ranked, a refit search); kept: the lowest BIC of those that pay and improve the held-out
        // data (choose_effect)
        std::vector<double> cosines;
        for (const Ranked& rk : P.ranking) cosines.push_back(rk.status == "completed" ? rk.m.cosine : kNaN);
        const RecalibrationPlan plan = plan_recalibrations(cosines, ntry, opt.refit_unmatched);
        P.refit_search = plan.refit_search;
        if (plan.refit_search)
          log << "== loop pass " << k << ": no candidate matches the residual (best cosine " << fmtv("%+.3f", cosines[0])
              << " < 0.5): a refit search, the " << plan.which.size() << " best-ranked recalibrated (--try)\n";
        for (const int q : plan.which) {
          const Candidate& best = cands[P.ranking[q].cand];
          Tried t;
          t.cand = P.ranking[q].cand;
          t.dir = (k == 1 ? std::string("after") : fmtv("after%d", k)) + (q == 0 && k == 1 ? "" : "-" + safe_name(best.name));
          log << "== loop pass " << k << ": add `" << best.name << "` and calibrate again (" << (out / t.dir).string() << ")\n";
          CalibrateOptions c1 = c0;
          // A candidate that replaces parameters of the model (Hertz's modulus for the linear k_n): they leave it
          for (const std::string& a : M.param_args) {
            const std::string key = parse_calibration_parameter(a).key;
            if (std::find(best.replaces.begin(), best.replaces.end(), key) == best.replaces.end()) t.param_args.push_back(a);
            else log << "`" << best.name << "` replaces the parameter `" << key << "`: it leaves the model\n";
          }
          for (const std::string& r : best.replaces)
            if (std::none_of(M.param_args.begin(), M.param_args.end(),
                             [&](const std::string& a) { return parse_calibration_parameter(a).key == r; }))
              log << "`" << best.name << "` replaces `" << r << "`, which is not a parameter of the model here: nothing replaced\n";
          t.param_args.insert(t.param_args.end(), best.params.begin(), best.params.end());
          t.set = M.set;
          t.set.insert(t.set.end(), best.set.begin(), best.set.end());
          c1.params = t.param_args;
          c1.extra_set = t.set;
          c1.out_dir = (out / t.dir).string();
          c1.budget = opt.budget_after;
          rc = run_calibrate_command(c1, log);
          // In the first pass a calibration that cannot fit ends the loop (its exit status); in a later one
          // the candidate is recorded as not fitted and the passes before it stand
          if (rc != 0 && (k == 1 || rc == 130)) return rc;
          if (rc != 0) {
            log << "  " << best.name << ": its calibration failed (exit " << rc << "): not fitted, not judged\n";
            t.p = static_cast<int>(c1.params.size());
            t.y1.assign(ch.size(), kNaN);
            t.r1.assign(nfit_ch, kNaN);
            P.tried.push_back(std::move(t));
            continue;
          }
          t.after = read_calibration(c1.out_dir, c1.params);
          sims += t.after.runs, P.sims += t.after.runs;
          t.p = static_cast<int>(c1.params.size());
          std::vector<DatasetRun> ar;
          std::vector<std::string> set = t.set;
          for (const std::string& x : fitted_settings(t.after)) set.push_back(x);
          add_runs(ar, tag + "after-" + best.name, set, ds.size());
          rc = run_dataset_jobs(opt, tdir, ds, ar, log);
          sims += static_cast<int>(ar.size()), P.sims += static_cast<int>(ar.size());
          if (rc == 130) return 130;
          t.y1.assign(ch.size(), kNaN);
          const bool ok = mean_of(ar, 0, ds.size(), t.y1).empty();
          t.r1 = residual(t.y1, 0, nfit_ch);
          t.chi2 = chi2_of(t.r1);
          t.ho = chi2_of(residual(t.y1, nfit_ch, ch.size()));
          if (!ok || !std::isfinite(t.chi2)) t.chi2 = kNaN;
          if (std::isfinite(t.chi2)) t.st = structures(t.r1, t.p);
          log << fmtv("  %-16s after its fit: chi^2 %.4g, BIC %.4g, held-out chi^2 %.4g\n", best.name.c_str(), t.chi2,
                      bic(t.chi2, t.p), t.ho);
          P.tried.push_back(std::move(t));
        }
        std::vector<TriedFit> tf;
        for (const Tried& t : P.tried) {
          // The candidate's own parameters are the last of its calibration's (its --params after the model's)
          const std::vector<bool>& b = t.after.at_bound;
          const std::size_t own = cands[t.cand].params.size();
          const bool at_bound = own > 0 && b.size() >= own && std::all_of(b.end() - own, b.end(), [](bool x) { return x; });
          tf.push_back({bic(t.chi2, t.p), t.ho, at_bound});
        }
        P.choice = choose_effect(tf, bic(M.chi2, M.p), M.ho, held);
        end = P.tried.empty() ? PassEnd::no_match : P.choice.kept ? PassEnd::kept : PassEnd::not_kept;
      } else if (P.structured) {
        for (const Ranked& sk : skipped) log << "  " << cands[sk.cand].name << ": " << sk.status << "\n";
        end = PassEnd::no_match;
      }
      if (P.structured) P.ranking.insert(P.ranking.end(), skipped.begin(), skipped.end());  // not traced: why
      const std::string of =
          P.tried.size() > 1 ? fmtv(" (the lowest BIC of the %zu recalibrated%s)", P.tried.size(),
                                    P.choice.kept ? " that pay and improve the held-out data" : "")
                             : std::string();
      const std::string search = P.refit_search ? " by a refit search (no candidate's signature matches the residual)" : "";
      const std::string chosen_name = P.choice.chosen >= 0 ? cands[P.tried[P.choice.chosen].cand].name : std::string();
      switch (end) {
        case PassEnd::random: P.conclusion = "the residual is random within the uncertainty: nothing is missing, nothing added"; break;
        case PassEnd::no_match:
          P.conclusion = traced.empty() ? "the residual is structured, but no candidate is left that could join the kept effects"
                                        : "the residual is structured, but no candidate matches it (best cosine below 0.5): nothing added";
          break;
        case PassEnd::not_kept:
          P.conclusion = chosen_name.empty() ? "nothing added: " + P.choice.why
                                             : "`" + chosen_name + "` tried" + search + of + " and not kept: " + P.choice.why;
          break;
        case PassEnd::kept: P.conclusion = "`" + chosen_name + "` added" + search + of + ": " + P.choice.why; break;
      }
      log << "loop pass " << k << ": " << P.conclusion << "\n";
      int left = 0;
      if (end == PassEnd::kept) {
        const Tried& t = P.tried[P.choice.chosen];
        kept.push_back({cands[t.cand].name, cands[t.cand].set});
        kept_cands.push_back(t.cand);
        Model nm;
        nm.param_args = t.param_args, nm.set = t.set, nm.cal = t.after, nm.cal_dir = (out / t.dir).string();
        nm.y = t.y1, nm.r = t.r1, nm.st = t.st, nm.chi2 = t.chi2, nm.ho = t.ho, nm.p = t.p;
        nm.name = (M.name == "declared" ? std::string() : M.name + " ") + "+ " + cands[t.cand].name;
        models.push_back(nm);
        for (std::size_t q = 0; q < cands.size(); ++q)
          left += std::find(kept_cands.begin(), kept_cands.end(), q) == kept_cands.end() &&
                  incompatible_with_kept(cands[q].set, kept).empty();
      }
      passes.push_back(std::move(P));
      const NextPass nx = next_pass(end, static_cast<int>(kept.size()), opt.max_effects, left);
      if (!nx.go_on) {
        stop_why = nx.why;
        break;
      }
    }

    // The outcome: the declared model against the last one kept
    const Model& first = models.front();
    const Model& last = models.back();
    const bool added_any = models.size() > 1;
    std::string added_list;
    for (const auto& [nm, st] : kept) added_list += (added_list.empty() ? "`" : ", `") + nm + "`";
    std::string conclusion;
    if (!added_any) conclusion = passes.front().conclusion;
    else
      conclusion = added_list + fmtv(" added (%zu pass%s); the loop stopped: ", passes.size(), passes.size() == 1 ? "" : "es") + stop_why;
    log << "loop: " << conclusion << fmtv("; %d simulations\n", sims);
    const std::vector<double> y1 = added_any ? last.y : std::vector<double>(ch.size(), kNaN);
    const Pass& p1 = passes.front();

    // 5. Outputs: loop.json
    auto params_json = [&](const CalResult& c) {
      ordered_json pa = ordered_json::object();
      for (std::size_t q = 0; q < c.params.size(); ++q) pa[c.params[q].key] = {{"value", c.theta[q]}, {"sd", num(c.sd[q])}};
      return pa;
    };
    auto structures_json = [&](const std::vector<std::pair<std::string, ResidualStructure>>& st) {
      ordered_json js = ordered_json::object();
      for (const auto& [nm, v] : st) js[nm] = structure_json(v);
      return js;
    };
    auto ranking_json = [&](const std::vector<Ranked>& rs) {
      ordered_json jr = ordered_json::array();
      for (const Ranked& rk : rs)
        jr.push_back({{"name", cands[rk.cand].name},
                      {"source", cands[rk.cand].source},
                      {"status", rk.status},
                      {"cosine", rk.m.cosine},
                      {"strength", rk.m.strength},
                      {"explained", rk.m.explained},
                      {"signature_norm", rk.m.norm}});
      return jr;
    };
    auto tried_json = [&](const std::vector<Tried>& ts) {
      ordered_json jt = ordered_json::array();
      for (const Tried& t : ts)
        jt.push_back({{"name", cands[t.cand].name}, {"folder", t.dir}, {"parameters", t.p}, {"chi2", num(t.chi2)},
                      {"BIC", num(bic(t.chi2, t.p))}, {"held_out_chi2", num(t.ho)}, {"parameters_after", params_json(t.after)},
                      {"simulations", t.after.runs}});
      return jt;
    };
    auto by_dataset_json = [&](const std::vector<double>& y) {
      ordered_json jd = ordered_json::object();
      const std::vector<double> c = chi2_by_dataset(y);
      for (std::size_t i = 0; i < ds.size(); ++i) jd[ds[i].name] = num(c[i]);
      return jd;
    };
    ordered_json j;
    j["command"] = "tiledem loop";
    j["conclusion"] = conclusion;
    ordered_json jadd = ordered_json::array();
    for (const auto& [nm, st] : kept) jadd.push_back(nm);
    j["added"] = jadd;
    j["stopped"] = stop_why;
    j["max_effects"] = opt.max_effects;
    // The first pass's trace and recalibrations (every pass's: "passes")
    j["tried"] = p1.choice.chosen >= 0 ? ordered_json(cands[p1.tried[p1.choice.chosen].cand].name) : ordered_json(nullptr);
    j["recalibrated"] = tried_json(p1.tried);
    j["ranking"] = ranking_json(p1.ranking);
    j["parameters_before"] = params_json(before);
    j["parameters_after"] = added_any ? params_json(last.cal) : ordered_json(nullptr);
    j["residual_before"] = structures_json(first.st);
    if (added_any) j["residual_after"] = structures_json(last.st);
    ordered_json jc = ordered_json::array();
    for (std::size_t c = 0; c < ch.size(); ++c)
      jc.push_back({{"id", ch[c].id},
                    {"fitted", c < nfit_ch},
                    {"measured", ch[c].measured},
                    {"s", s[c]},
                    {"before", num(y0[c])},
                    {"after", num(y1[c])},
                    {"residual_before", num((y0[c] - ch[c].measured) / s[c])},
                    {"residual_after", num((y1[c] - ch[c].measured) / s[c])}});
    j["channels"] = jc;
    j["information_criteria"] = {
        {"n", n},
        {"before", {{"parameters", first.p}, {"chi2", first.chi2}, {"AIC", first.chi2 + 2 * first.p}, {"BIC", bic(first.chi2, first.p)}}},
        {"after",
         {{"parameters", last.p},
          {"chi2", num(added_any ? last.chi2 : kNaN)},
          {"AIC", num(added_any ? last.chi2 + 2 * last.p : kNaN)},
          {"BIC", num(added_any ? bic(last.chi2, last.p) : kNaN)}}}};
    j["held_out"] = {{"channels", ch.size() - nfit_ch}, {"chi2_before", first.ho}, {"chi2_after", num(added_any ? last.ho : kNaN)}};
    j["chi2_by_dataset"] = {{"before", by_dataset_json(y0)}, {"after", added_any ? by_dataset_json(last.y) : ordered_json(nullptr)}};
    ordered_json jp = ordered_json::array();
    for (const Pass& P : passes) {
      ordered_json q;
      q["pass"] = P.k;
      q["model"] = P.from.name;
      q["model_set"] = P.from.set;
      q["model_parameters"] = params_json(P.from.cal);
      q["residual"] = structures_json(P.from.st);
      q["ranking"] = ranking_json(P.ranking);
      q["recalibrated"] = tried_json(P.tried);
      q["refit_search"] = P.refit_search;
      const bool kp = P.choice.kept;
      q["added"] = kp ? ordered_json(cands[P.tried[P.choice.chosen].cand].name) : ordered_json(nullptr);
      q["conclusion"] = P.conclusion;
      const Tried* t = P.choice.chosen >= 0 ? &P.tried[P.choice.chosen] : nullptr;
      q["chi2"] = {{"before", P.from.chi2}, {"after", t ? num(t->chi2) : ordered_json(nullptr)}};
      q["BIC"] = {{"before", bic(P.from.chi2, P.from.p)}, {"after", t ? num(bic(t->chi2, t->p)) : ordered_json(nullptr)}};
      q["held_out_chi2"] = {{"before", P.from.ho}, {"after", t ? num(t->ho) : ordered_json(nullptr)}};
      q["chi2_by_dataset"] = {{"before", by_dataset_json(P.from.y)}, {"after", t ? by_dataset_json(t->y1) : ordered_json(nullptr)}};
      q["simulations"] = P.sims;
      jp.push_back(q);
    }
    j["passes"] = jp;
    j["seeds"] = opt.seeds;
    j["simulations"] = sims;
    write_file_atomic((out / "loop.json").string(), j.dump(2) + "\n");

    // PNGs: per dataset the measured curves and each model's (the declared one, then after each kept
    // effect), and their residuals; per pass the candidates' signatures
    std::vector<std::string> pngs;
    if (opt.plots) {
      try {
        for (std::size_t i = 0; i < ds.size(); ++i) {
          std::vector<std::string> cols = {"x"}, rcols = {"x"};
          std::vector<std::size_t> idx;
          for (std::size_t c = 0; c < ch.size(); ++c)
            if (ch[c].dataset == i) idx.push_back(c);
          std::map<std::size_t, int> obs_col;
          for (std::size_t c : idx) obs_col.emplace(ch[c].observable, 0);
          const std::size_t nm_ = models.size();
          auto model_tag = [&](std::size_t mi) { return mi == 0 ? std::string("before") : nm_ == 2 ? std::string("after") : fmtv("after%zu", mi); };
          std::vector<std::string> meas;
          std::vector<std::vector<std::string>> mod(nm_), res(nm_);
          for (auto& [o, col] : obs_col) {
            const std::string on = safe_name(ds[i].observables[o].name);
            col = static_cast<int>(meas.size());
            meas.push_back("measured_" + on);
            for (std::size_t mi = 0; mi < nm_; ++mi)
              mod[mi].push_back(model_tag(mi) + "_" + on), res[mi].push_back("residual_" + model_tag(mi) + "_" + on);
          }
          const std::size_t no = meas.size();
          cols.insert(cols.end(), meas.begin(), meas.end());
          for (std::size_t mi = 0; mi < nm_; ++mi) {
            cols.insert(cols.end(), mod[mi].begin(), mod[mi].end());
            rcols.insert(rcols.end(), res[mi].begin(), res[mi].end());
          }
          const std::string dn = safe_name(ds[i].name);
          const std::string csv = (out / ("data_" + dn + ".csv")).string(), rcsv = (out / ("residuals_" + dn + ".csv")).string();
          for (const std::string& f : {csv, rcsv}) fs::remove(f);
          std::string xname;
          {
            CsvWriter w(csv, cols), wr(rcsv, rcols);
            for (std::size_t c : idx) {
              const Observable& o = ds[i].observables[ch[c].observable];
              if (xname.empty() && o.is_curve()) xname = o.x_column;
              const double x = o.is_curve() ? o.points[ch[c].point].x : 0.0;
              std::vector<double> row(1 + (1 + nm_) * no, kNaN), rr(1 + nm_ * no, kNaN);
              const int kc = obs_col[ch[c].observable];
              row[0] = rr[0] = x;
              row[1 + kc] = ch[c].measured;
              for (std::size_t mi = 0; mi < nm_; ++mi) {
                row[1 + (1 + mi) * no + kc] = models[mi].y[c];
                rr[1 + mi * no + kc] = (models[mi].y[c] - ch[c].measured) / s[c];
              }
              w.row(row);
              wr.row(rr);
            }
          }
          const bool fitted_ds = i < nfit;
          LinePlot m;
          m.csv_path = csv;
          m.x_column = "x";
          m.y_columns.assign(cols.begin() + 1, cols.end());
          m.point_columns = m.y_columns;
          m.title = ds[i].name + (fitted_ds ? " (fitted)" : " (held out)") + ": measured and the model before/after each kept effect";
          m.x_label = xname.empty() ? "channel" : xname;
          m.y_label = "value (SI, the observable's unit)";
          m.log_y = true;
          plot_csv_columns(m, (out / ("data_" + dn + ".png")).string());
          LinePlot r;
          r.csv_path = rcsv;
          r.x_column = "x";
          r.y_columns.assign(rcols.begin() + 1, rcols.end());
          r.point_columns = r.y_columns;
          r.title = ds[i].name + ": normalised residuals before and after each kept effect";
          r.x_label = m.x_label;
          r.y_label = "(model - measured) / s";
          plot_csv_columns(r, (out / ("residuals_" + dn + ".png")).string());
          pngs.push_back("data_" + dn + ".png");
          pngs.push_back("residuals_" + dn + ".png");
        }
        for (const Pass& P : passes) {
          std::vector<const Ranked*> rs;
          for (const Ranked& rk : P.ranking)
            if (!rk.sig.empty()) rs.push_back(&rk);
          if (rs.empty()) continue;
          const std::string base_name = P.k == 1 ? "signatures" : fmtv("signatures_pass%d", P.k);
          std::vector<std::string> cols = {"channel", "minus_residual"};
          for (const Ranked* rk : rs) cols.push_back("signature_" + safe_name(cands[rk->cand].name));
          const std::string csv = (out / (base_name + ".csv")).string();
          fs::remove(csv);
          {
            CsvWriter w(csv, cols);
            for (std::size_t c = 0; c < nfit_ch; ++c) {
              std::vector<double> row = {double(c), -P.from.r[c]};
              for (const Ranked* rk : rs) row.push_back(rk->sig[c]);
              w.row(row);
            }
          }
          LinePlot m;
          m.csv_path = csv;
          m.x_column = "channel";
          m.y_columns.assign(cols.begin() + 1, cols.end());
          m.point_columns = {"minus_residual"};
          m.title = fmtv("pass %d: what is missing (-residual) and each candidate's change at its nominal strength, in units of s", P.k);
          m.y_label = "per channel / s";
          plot_csv_columns(m, (out / (base_name + ".png")).string());
          pngs.push_back(base_name + ".png");
        }
      } catch (const PlotError& e) {
        log << "no loop plots: " << e.what() << "\n";
      }
    }

    // report.md
    std::string md = "# The loop: calibrate, residual, trace, add\n\n`tiledem loop`";
    for (const std::string& d : opt.datasets) md += " " + d;
    for (const std::string& d : opt.held_out) md += " --held-out " + d;
    for (const std::string& p : opt.params) md += " --params '" + p + "'";
    md += " --candidates " + opt.candidates;
    std::string seed_list;
    for (const std::string& sd : opt.seeds) seed_list += (seed_list.empty() ? "" : ",") + sd;
    if (!opt.seeds.empty()) md += " --seeds " + seed_list;
    if (opt.max_effects > 0) md += fmtv(" --max-effects %d", opt.max_effects);
    if (!opt.refit_unmatched) md += " --no-refit-search";
    md += "\n\n**Conclusion:** " + conclusion + fmtv(". Simulations: %d.\n", sims);
    if (!opt.seeds.empty())
      md += fmtv("\nEvery model value is the mean of %zu runs (case seeds ", opt.seeds.size()) + seed_list +
            "): every calibration fits seed means, and a candidate's signature is the mean of its paired differences.\n";
    md += "\n## Datasets\n\n| dataset | role | case | overrides | channels | source |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < ds.size(); ++i) {
      std::string set;
      for (const std::string& x : ds[i].overrides) set += (set.empty() ? "`" : ", `") + x + "`";
      std::size_t nc = 0;
      for (const Channel& c : ch) nc += c.dataset == i;
      md += "| " + ds[i].name + " | " + (i < nfit ? "fitted" : "held out") + " | " + ds[i].case_file + " | " + set + " | " +
            std::to_string(nc) + " | " + ds[i].source + " |\n";
    }
    auto pv = [](double v, double sd) { return fmtv("%.5g", v) + (std::isfinite(sd) ? fmtv(" ± %.3g", sd) : std::string(" (sd not determined)")); };
    // Fitted parameters: one column per model (the declared one, then after each kept effect)
    md += "\n## Fitted parameters\n\n| parameter |";
    for (const Model& m : models) md += " " + m.name + " |";
    md += "\n|---|";
    for (std::size_t q = 0; q < models.size(); ++q) md += "---|";
    md += "\n";
    std::vector<std::string> keys;
    for (const Model& m : models)
      for (const CalibrationParameter& p : m.cal.params)
        if (std::find(keys.begin(), keys.end(), p.key) == keys.end()) keys.push_back(p.key);
    for (const std::string& key : keys) {
      md += "| `" + key + "` |";
      std::string gone;  // the kept effect that replaced it
      bool seen = false;
      for (std::size_t mi = 0; mi < models.size(); ++mi) {
        const CalResult& c = models[mi].cal;
        int a = -1;
        for (std::size_t q = 0; q < c.params.size(); ++q)
          if (c.params[q].key == key) a = static_cast<int>(q);
        if (a < 0 && seen && gone.empty()) gone = kept[mi - 1].first;
        if (a >= 0) md += " " + pv(c.theta[a], c.sd[a]) + " |", seen = true;
        else md += seen ? " (replaced by `" + gone + "`) |" : std::string(" (not in the model) |");
      }
      md += "\n";
    }
    md += "\nCalibrations: `before/report.md`";
    for (const Pass& P : passes)
      for (const Tried& t : P.tried) md += ", `" + t.dir + "/report.md` (+ " + cands[t.cand].name + ")";
    md += ".\n";
    md += std::string("\n## Residuals\n\nr = (run at the fit − measured) / s, s² = uncertainty² + the simulation's scatter² (") +
          (rep_sd.empty() ? "the first calibration's surrogate noise"
                          : "of a mean over the seeds: the first calibration's replicates about their design points' means") +
          "; held-out channels: the uncertainty; the same s in every pass). Structure: least squares of r on an "
          "intercept, a trend against each curve's x normalised to [−1, 1] and a hysteresis term (+1 unloading, −1 "
          "loading); structured when χ²'s p < 0.01, a term is beyond 3 se, or the sign runs are too few (z < −2.58).\n\n"
          "| residual | dof | χ² | p | intercept | trend | hysteresis | sign runs (expected, z) | verdict |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const Model& m : models)
      for (const auto& [nm, st] : m.st) md += structure_row(m.name + ": " + nm, st);
    md += "\n| channel | role | measured | s |";
    for (const Model& m : models) md += " " + m.name + " | r |";
    md += "\n|---|---|---|---|";
    for (std::size_t q = 0; q < models.size(); ++q) md += "---|---|";
    md += "\n";
    for (std::size_t c = 0; c < ch.size(); ++c) {
      md += "| " + ch[c].id + " | " + (c < nfit_ch ? "fitted" : "held out") + fmtv(" | %.5g | %.3g |", ch[c].measured, s[c]);
      for (const Model& m : models)
        md += std::isfinite(m.y[c]) ? fmtv(" %.5g | %+.2f |", m.y[c], (m.y[c] - ch[c].measured) / s[c]) : std::string(" - | - |");
      md += "\n";
    }
    // Each pass
    for (const Pass& P : passes) {
      md += fmtv("\n## Pass %d: from the model `%s`\n\n", P.k, P.from.name.c_str()) + "**" + P.conclusion + ".** ";
      md += fmtv("Residual at its fit: χ² %.4g for %d dof, ", P.from.st[0].second.chi2, P.from.st[0].second.dof) +
            (P.structured ? "structured (" + structure_reasons(P.from.st) + ")" : std::string("random within the uncertainty")) +
            fmtv(". Simulations in this pass: %d.\n", P.sims);
      if (!P.from.set.empty()) {
        md += "\nThe model's settings (the kept effects): ";
        for (std::size_t q = 0; q < P.from.set.size(); ++q) md += (q ? ", `" : "`") + P.from.set[q] + "`";
        md += "; signatures at its fit with them on.\n";
      }
      if (P.ranking.empty()) md += "\nNot traced: the residual is random within the uncertainty.\n";
      else {
        md += "\nSignature: (run with the candidate at its nominal strength − run at the fit) / s per channel; both it and the "
              "residual projected off the model's parameters' sensitivities (slopes over its calibration's runs). cosine = "
              "−s·r/(|s||r|); strength α = −s·r/|s|² (in units of the nominal); explained = the share of |r|² that α s removes.\n\n"
              "| rank | candidate | set | nominal | cosine | strength | explained | source |\n|---|---|---|---|---|---|---|---|\n";
        for (std::size_t q = 0; q < P.ranking.size(); ++q) {
          const Candidate& c = cands[P.ranking[q].cand];
          std::string set, nom;
          for (const std::string& x : c.set) set += (set.empty() ? "`" : ", `") + x + "`";
          for (const std::string& x : c.nominal) nom += (nom.empty() ? "`" : ", `") + x + "`";
          const bool sk = P.ranking[q].status.rfind("skipped", 0) == 0;
          md += (sk ? std::string("| - | ") : fmtv("| %zu | ", q + 1)) + c.name + " | " + set + " | " + nom + " | " +
                (P.ranking[q].status == "completed" ? fmtv("%+.3f | %.3g | %.0f %%", P.ranking[q].m.cosine, P.ranking[q].m.strength,
                                                           100 * P.ranking[q].m.explained)
                                                    : "- | - | " + P.ranking[q].status) +
                " | " + c.source + " |\n";
        }
      }
      if (P.refit_search)
        md += fmtv("\nNo candidate's signature matches the residual (cosine < 0.5): a refit search recalibrated the %zu "
                   "best-ranked (--try) and judged them as any other.\n", P.tried.size());
      if (!P.tried.empty() || P.structured) {
        md += "\n| model | p | χ² (fitted) | AIC | BIC | χ² held out |";
        for (std::size_t i = 0; i < ds.size(); ++i) md += " χ² " + ds[i].name + " |";
        md += "\n|---|---|---|---|---|---|";
        for (std::size_t i = 0; i < ds.size(); ++i) md += "---|";
        md += "\n";
        auto row = [&](const std::string& what, int p, double chi2, double ho, const std::vector<double>& y) {
          std::string r = fmtv("| %s | %d | %.4g | %.4g | %.4g | %s |", what.c_str(), p, chi2, chi2 + 2 * p, bic(chi2, p),
                               held ? fmtv("%.4g", ho).c_str() : "-");
          for (double v : chi2_by_dataset(y)) r += fmtv(" %.4g |", v);
          return r + "\n";
        };
        md += row(P.from.name + " (before)", P.from.p, P.from.chi2, P.from.ho, P.from.y);
        for (std::size_t q = 0; q < P.tried.size(); ++q) {
          const Tried& t = P.tried[q];
          std::string pa;
          for (std::size_t a = 0; a < t.after.params.size(); ++a)
            pa += (a ? ", " : "") + t.after.params[a].key + " " + pv(t.after.theta[a], t.after.sd[a]);
          md += row("+ " + cands[t.cand].name +
                        (static_cast<int>(q) == P.choice.chosen ? (P.choice.kept ? " **kept**" : " (lowest BIC, not kept)") : "") +
                        " (" + pa + ")",
                    t.p, t.chi2, t.ho, t.y1);
        }
      }
    }
    md += fmtv("\nn = %d fitted channels, %zu held out. −2 ln L = χ² + const for Gaussian errors of known s; "
               "AIC = χ² + 2p, BIC = χ² + p ln n. The decision uses BIC: its penalty (ln n per parameter) is the larger "
               "for n ≥ 8 and it picks the true model as n grows, so the loop does not add an effect the data do not demand.\n",
               n, ch.size() - nfit_ch);
    md += fmtv("\n## Simulations\n\n%d in all: %d in the first calibration, %zu at its fit", sims, before.runs, base.size());
    for (const Pass& P : passes) md += fmtv("; pass %d: %d", P.k, P.sims);
    md += " (its signatures, calibrations and the runs at their fits).\n";
    if (!pngs.empty()) {
      md += "\n## Plots\n\n";
      for (const std::string& p : pngs) md += "- `" + p + "`\n";
    }
    write_file_atomic((out / "report.md").string(), md);
    log << "results in " << opt.out_dir << " (report.md, loop.json)\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace tiledem
