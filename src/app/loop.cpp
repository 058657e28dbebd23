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
    log << "residual: " << (structured ? "structured: " + st0[0].second.reasons : "random within the uncertainty: nothing missing")
        << fmtv(" (chi^2 %.3g for %d dof)\n", st0[0].second.chi2, st0[0].second.dof);

    // 3. The trace
    struct Ranked {
      std::size_t cand;
      SignatureMatch m;
      std::vector<double> sig;
      std::string status;
    };
    std::vector<Ranked> ranking;
    const auto S = sensitivities(before_runs, before, fitted, std::vector<Channel>(ch.begin(), ch.begin() + nfit_ch), s);
    if (structured) {
      log << "== loop 3/4: the trace (" << cands.size() << " candidate" << (cands.size() == 1 ? "" : "s") << ", a run each per fitted dataset)\n";
      std::vector<DatasetRun> cr;
      for (std::size_t k = 0; k < cands.size(); ++k) {
        std::vector<std::string> set = fitted_settings(before);
        set.insert(set.end(), cands[k].set.begin(), cands[k].set.end());
        set.insert(set.end(), cands[k].nominal.begin(), cands[k].nominal.end());
        add_runs(cr, cands[k].name, set, nfit);
      }
      rc = run_dataset_jobs(opt, tdir, ds, cr, log);
      sims += static_cast<int>(cr.size());
      if (rc == 130) return 130;
      for (std::size_t k = 0; k < cands.size(); ++k) {
        Ranked rk{k, {}, {}, "completed"};
        std::vector<double> y(ch.size(), kNaN);
        const std::string failed = mean_of(cr, k * nfit * nseeds, nfit, y);
        if (!failed.empty()) rk.status = failed;
        for (std::size_t q = 0; q < nfit_ch; ++q) {
          rk.sig.push_back((y[q] - y0[q]) / s[q]);
          if (!std::isfinite(rk.sig.back()) && rk.status == "completed") rk.status = "its run does not give every channel";
        }
        if (rk.status == "completed") rk.m = match_signature(S, rk.sig, r0);
        ranking.push_back(rk);
      }
      std::stable_sort(ranking.begin(), ranking.end(), [](const Ranked& a, const Ranked& b) {
        const bool ao = a.status == "completed", bo = b.status == "completed";
        if (ao != bo) return ao;
        return a.m.cosine > b.m.cosine;
      });
      for (const Ranked& rk : ranking)
        log << fmtv("  %-16s cosine %+.3f strength %.3g explains %.0f %%", cands[rk.cand].name.c_str(), rk.m.cosine,
                    rk.m.strength, 100 * rk.m.explained)
            << (rk.status == "completed" ? "" : " (" + rk.status + ")") << "\n";
    } else {
      log << "== loop 3/4: no trace: the residual is random within the uncertainty, nothing is missing\n";
    }

    // 4. Add the best: recalibrate the best-ranked candidates that match (up to --try of them, cosine >= 0.5)
    // and take the one with the lowest BIC (the trace's linear match ranks; the second fit decides)
    struct Tried {
      std::size_t cand = 0;
      CalResult after;
      std::vector<double> y1, r1;
      double chi2 = kNaN, ho = kNaN;
      int p = 0;
      std::vector<std::pair<std::string, ResidualStructure>> st;
      std::string dir;
    };
    std::vector<Tried> tried;
    double chi2_0 = 0, ho0 = 0;
    for (std::size_t c = 0; c < nfit_ch; ++c) chi2_0 += r0[c] * r0[c];
    const std::vector<double> h0 = residual(y0, nfit_ch, ch.size());
    for (double v : h0) ho0 += v * v;
    const int n = static_cast<int>(nfit_ch);
    const int ntry = std::max(1, opt.try_count);
    for (std::size_t q = 0; structured && q < ranking.size() && static_cast<int>(tried.size()) < ntry; ++q) {
      if (ranking[q].status != "completed" || !(ranking[q].m.cosine >= 0.5)) break;  // sorted: the rest match less
      const Candidate& best = cands[ranking[q].cand];
      Tried t;
      t.cand = ranking[q].cand;
      t.dir = q == 0 ? "after" : "after-" + safe_name(best.name);
      log << "== loop 4/4: add `" << best.name << "` and calibrate again (" << (out / t.dir).string() << ")\n";
      CalibrateOptions c1 = c0;
      // A candidate that replaces declared parameters (Hertz's modulus for the linear k_n): they leave the model
      c1.params.clear();
      for (std::size_t k = 0; k < params.size(); ++k)
        if (std::find(best.replaces.begin(), best.replaces.end(), params[k].key) == best.replaces.end())
          c1.params.push_back(opt.params[k]);
        else
          log << "`" << best.name << "` replaces the declared parameter `" << params[k].key << "`: it leaves the model\n";
      for (const std::string& r : best.replaces)
        if (std::none_of(params.begin(), params.end(), [&](const CalibrationParameter& p) { return p.key == r; }))
          log << "`" << best.name << "` replaces `" << r << "`, which is not a declared parameter here: nothing replaced\n";
      c1.params.insert(c1.params.end(), best.params.begin(), best.params.end());
      c1.extra_set = best.set;
      c1.out_dir = (out / t.dir).string();
      c1.budget = opt.budget_after;
      rc = run_calibrate_command(c1, log);
      if (rc != 0) return rc;
      t.after = read_calibration(c1.out_dir, c1.params);
      sims += t.after.runs;
      t.p = static_cast<int>(c1.params.size());
      std::vector<DatasetRun> ar;
      std::vector<std::string> set = best.set;
      for (const std::string& x : fitted_settings(t.after)) set.push_back(x);
      add_runs(ar, "after-" + best.name, set, ds.size());
      rc = run_dataset_jobs(opt, tdir, ds, ar, log);
      sims += static_cast<int>(ar.size());
      if (rc == 130) return 130;
      t.y1.assign(ch.size(), kNaN);
      const bool ok = mean_of(ar, 0, ds.size(), t.y1).empty();
      t.r1 = residual(t.y1, 0, nfit_ch);
      t.chi2 = 0;
      for (double v : t.r1) t.chi2 += v * v;
      t.ho = 0;
      for (double v : residual(t.y1, nfit_ch, ch.size())) t.ho += v * v;
      if (!ok || !std::isfinite(t.chi2)) t.chi2 = kNaN;
      if (std::isfinite(t.chi2)) t.st = structures(t.r1, t.p);
      log << fmtv("  %-16s after its fit: chi^2 %.4g, BIC %.4g, held-out chi^2 %.4g\n", best.name.c_str(), t.chi2,
                  t.chi2 + t.p * std::log(double(n)), t.ho);
      tried.push_back(std::move(t));
    }
    // Information criteria: -2 ln L = chi^2 + const for Gaussian errors of known s
    auto bic_of = [&](const Tried& t) { return t.chi2 + t.p * std::log(double(n)); };
    std::size_t sel = 0;
    for (std::size_t k = 1; k < tried.size(); ++k)
      if (std::isfinite(bic_of(tried[k])) && !(bic_of(tried[sel]) <= bic_of(tried[k]))) sel = k;
    const bool have_best = !tried.empty();
    static const Tried kNone{};
    const Tried& chosen = have_best ? tried[sel] : kNone;
    const CalResult& after = chosen.after;
    const std::vector<double> y1 = have_best ? chosen.y1 : std::vector<double>(ch.size(), kNaN);
    const double chi2_1 = have_best ? chosen.chi2 : kNaN, ho1 = have_best ? chosen.ho : kNaN;
    const int p1 = have_best ? chosen.p : p0;
    const auto& st1 = chosen.st;
    const std::string chosen_name = have_best ? cands[chosen.cand].name : std::string();
    const double bic0 = chi2_0 + p0 * std::log(double(n)), aic0 = chi2_0 + 2 * p0;
    const double bic1 = chi2_1 + p1 * std::log(double(n)), aic1 = chi2_1 + 2 * p1;
    const bool held = ch.size() > nfit_ch;
    bool kept = false;
    if (have_best && std::isfinite(chi2_1)) kept = bic1 < bic0 && (!held || ho1 < ho0);
    std::string conclusion;
    const std::string of = tried.size() > 1 ? fmtv(" (the lowest BIC of the %zu recalibrated)", tried.size()) : std::string();
    if (!structured) conclusion = "the residual is random within the uncertainty: nothing is missing, nothing added";
    else if (!have_best) conclusion = "the residual is structured, but no candidate matches it (best cosine below 0.5): nothing added";
    else if (kept) conclusion = "`" + chosen_name + "` added" + of + ": BIC and the held-out error improve";
    else conclusion = "`" + chosen_name + "` tried" + of + " and not kept: " +
                      (!(bic1 < bic0) ? std::string("it does not pay for its parameters (BIC)") : std::string("the held-out datasets do not improve"));
    log << "loop: " << conclusion << fmtv("; %d simulations\n", sims);

    // 5. Outputs: loop.json
    ordered_json j;
    j["command"] = "tiledem loop";
    j["conclusion"] = conclusion;
    j["added"] = kept ? ordered_json(chosen_name) : ordered_json(nullptr);
    j["tried"] = have_best ? ordered_json(chosen_name) : ordered_json(nullptr);
    ordered_json jt = ordered_json::array();
    for (const Tried& t : tried) {
      ordered_json pa;
      for (std::size_t k = 0; k < t.after.params.size(); ++k)
        pa[t.after.params[k].key] = {{"value", t.after.theta[k]}, {"sd", num(t.after.sd[k])}};
      jt.push_back({{"name", cands[t.cand].name}, {"folder", t.dir}, {"parameters", t.p}, {"chi2", num(t.chi2)},
                    {"BIC", num(bic_of(t))}, {"held_out_chi2", num(t.ho)}, {"parameters_after", pa},
                    {"simulations", t.after.runs}});
    }
    j["recalibrated"] = jt;
    ordered_json jb;
    for (std::size_t k = 0; k < params.size(); ++k) jb[params[k].key] = {{"value", before.theta[k]}, {"sd", num(before.sd[k])}};
    j["parameters_before"] = jb;
    if (have_best) {
      ordered_json ja;
      for (std::size_t k = 0; k < after.params.size(); ++k)
        ja[after.params[k].key] = {{"value", after.theta[k]}, {"sd", num(after.sd[k])}};
      j["parameters_after"] = ja;
    }
    ordered_json js0 = ordered_json::object(), js1 = ordered_json::object();
    for (const auto& [name, st] : st0) js0[name] = structure_json(st);
    for (const auto& [name, st] : st1) js1[name] = structure_json(st);
    j["residual_before"] = js0;
    if (!st1.empty()) j["residual_after"] = js1;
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
    ordered_json jr = ordered_json::array();
    for (const Ranked& rk : ranking)
      jr.push_back({{"name", cands[rk.cand].name},
                    {"source", cands[rk.cand].source},
                    {"status", rk.status},
                    {"cosine", rk.m.cosine},
                    {"strength", rk.m.strength},
                    {"explained", rk.m.explained},
                    {"signature_norm", rk.m.norm}});
    j["ranking"] = jr;
    j["information_criteria"] = {{"n", n},
                                 {"before", {{"parameters", p0}, {"chi2", chi2_0}, {"AIC", aic0}, {"BIC", bic0}}},
                                 {"after", {{"parameters", p1}, {"chi2", num(chi2_1)}, {"AIC", num(aic1)}, {"BIC", num(bic1)}}}};
    j["held_out"] = {{"channels", ch.size() - nfit_ch}, {"chi2_before", ho0}, {"chi2_after", num(ho1)}};
    j["seeds"] = opt.seeds;
    j["simulations"] = sims;
    write_file_atomic((out / "loop.json").string(), j.dump(2) + "\n");

    // PNGs: per dataset the measured and model curves, and the residuals, before and after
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
          std::vector<std::string> meas, mod0, mod1, res0, res1;
          for (auto& [o, col] : obs_col) {
            const std::string nm = safe_name(ds[i].observables[o].name);
            col = static_cast<int>(meas.size());
            meas.push_back("measured_" + nm), mod0.push_back("before_" + nm), mod1.push_back("after_" + nm);
            res0.push_back("residual_before_" + nm), res1.push_back("residual_after_" + nm);
          }
          const std::size_t no = meas.size();
          for (auto* v : {&meas, &mod0, &mod1}) cols.insert(cols.end(), v->begin(), v->end());
          for (auto* v : {&res0, &res1}) rcols.insert(rcols.end(), v->begin(), v->end());
          const std::string nm = safe_name(ds[i].name);
          const std::string csv = (out / ("data_" + nm + ".csv")).string(), rcsv = (out / ("residuals_" + nm + ".csv")).string();
          for (const std::string& f : {csv, rcsv}) fs::remove(f);
          std::string xname;
          {
            CsvWriter w(csv, cols), wr(rcsv, rcols);
            for (std::size_t c : idx) {
              const Observable& o = ds[i].observables[ch[c].observable];
              if (xname.empty() && o.is_curve()) xname = o.x_column;
              const double x = o.is_curve() ? o.points[ch[c].point].x : 0.0;
              std::vector<double> row(1 + 3 * no, kNaN), rr(1 + 2 * no, kNaN);
              const int k = obs_col[ch[c].observable];
              row[0] = rr[0] = x;
              row[1 + k] = ch[c].measured, row[1 + no + k] = y0[c], row[1 + 2 * no + k] = y1[c];
              rr[1 + k] = (y0[c] - ch[c].measured) / s[c], rr[1 + no + k] = (y1[c] - ch[c].measured) / s[c];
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
          m.title = ds[i].name + (fitted_ds ? " (fitted)" : " (held out)") + ": measured and the model before/after";
          m.x_label = xname.empty() ? "channel" : xname;
          m.y_label = "value (SI, the observable's unit)";
          m.log_y = true;
          plot_csv_columns(m, (out / ("data_" + nm + ".png")).string());
          LinePlot r;
          r.csv_path = rcsv;
          r.x_column = "x";
          r.y_columns.assign(rcols.begin() + 1, rcols.end());
          r.point_columns = r.y_columns;
          r.title = ds[i].name + ": normalised residuals before and after";
          r.x_label = m.x_label;
          r.y_label = "(model - measured) / s";
          plot_csv_columns(r, (out / ("residuals_" + nm + ".png")).string());
          pngs.push_back("data_" + nm + ".png");
          pngs.push_back("residuals_" + nm + ".png");
        }
        if (!ranking.empty()) {
          std::vector<std::string> cols = {"channel", "minus_residual"};
          for (const Ranked& rk : ranking) cols.push_back("signature_" + safe_name(cands[rk.cand].name));
          const std::string csv = (out / "signatures.csv").string();
          fs::remove(csv);
          {
            CsvWriter w(csv, cols);
            for (std::size_t c = 0; c < nfit_ch; ++c) {
              std::vector<double> row = {double(c), -r0[c]};
              for (const Ranked& rk : ranking) row.push_back(rk.sig.empty() ? kNaN : rk.sig[c]);
              w.row(row);
            }
          }
          LinePlot m;
          m.csv_path = csv;
          m.x_column = "channel";
          m.y_columns.assign(cols.begin() + 1, cols.end());
          m.point_columns = {"minus_residual"};
          m.title = "what is missing (-residual) and each candidate's change at its nominal strength, in units of s";
          m.y_label = "per channel / s";
          plot_csv_columns(m, (out / "signatures.png").string());
          pngs.push_back("signatures.png");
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
    md += "\n\n**Conclusion:** " + conclusion + fmtv(". Simulations: %d.\n", sims);
    if (!opt.seeds.empty())
      md += fmtv("\nEvery model value is the mean of %zu runs (case seeds ", opt.seeds.size()) + seed_list +
            "): both calibrations fit seed means, and a candidate's signature is the mean of its paired differences.\n";
    md += "\n## Datasets\n\n| dataset | role | case | overrides | channels | source |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < ds.size(); ++i) {
      std::string set;
      for (const std::string& x : ds[i].overrides) set += (set.empty() ? "`" : ", `") + x + "`";
      std::size_t nc = 0;
      for (const Channel& c : ch) nc += c.dataset == i;
      md += "| " + ds[i].name + " | " + (i < nfit ? "fitted" : "held out") + " | " + ds[i].case_file + " | " + set + " | " +
            std::to_string(nc) + " | " + ds[i].source + " |\n";
    }
    md += "\n## Fitted parameters\n\n| parameter | before | after |\n|---|---|---|\n";
    auto pv = [](double v, double sd) { return fmtv("%.5g", v) + (std::isfinite(sd) ? fmtv(" ± %.3g", sd) : std::string(" (sd not determined)")); };
    // The declared parameters (after: fitted again, or replaced by the candidate), then the candidate's
    auto after_index = [&](const std::string& key) -> int {
      for (std::size_t q = 0; q < after.params.size(); ++q)
        if (after.params[q].key == key) return static_cast<int>(q);
      return -1;
    };
    for (std::size_t k = 0; k < params.size(); ++k) {
      const int a = have_best ? after_index(params[k].key) : -1;
      md += "| `" + params[k].key + "` | " + pv(before.theta[k], before.sd[k]) + " | " +
            (!have_best ? std::string("-") : a >= 0 ? pv(after.theta[a], after.sd[a])
                                                    : "(replaced by `" + chosen_name + "`)") + " |\n";
    }
    for (std::size_t q = 0; have_best && q < after.params.size(); ++q)
      if (std::none_of(params.begin(), params.end(), [&](const CalibrationParameter& p) { return p.key == after.params[q].key; }))
        md += "| `" + after.params[q].key + "` | (not in the model) | " + pv(after.theta[q], after.sd[q]) + " |\n";
    md += "\nCalibrations: `before/report.md`";
    for (const Tried& t : tried) md += ", `" + t.dir + "/report.md` (+ " + cands[t.cand].name + ")";
    md += ".\n";
    md += std::string("\n## Residuals\n\nr = (run at the fit − measured) / s, s² = uncertainty² + the simulation's scatter² (") +
          (rep_sd.empty() ? "the first calibration's surrogate noise"
                          : "of a mean over the seeds: the first calibration's replicates about their design points' means") +
          "; held-out channels: the uncertainty). Structure: least squares of r on an "
          "intercept, a trend against each curve's x normalised to [−1, 1] and a hysteresis term (+1 unloading, −1 "
          "loading); structured when χ²'s p < 0.01, a term is beyond 3 se, or the sign runs are too few (z < −2.58).\n\n"
          "| residual | dof | χ² | p | intercept | trend | hysteresis | sign runs (expected, z) | verdict |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& [name, st] : st0) md += structure_row("before: " + name, st);
    for (const auto& [name, st] : st1) md += structure_row("after: " + name, st);
    md += "\n| channel | role | measured | s | before | r before | after | r after |\n|---|---|---|---|---|---|---|---|\n";
    for (std::size_t c = 0; c < ch.size(); ++c)
      md += "| " + ch[c].id + " | " + (c < nfit_ch ? "fitted" : "held out") + fmtv(" | %.5g | %.3g | %.5g | %+.2f | ", ch[c].measured, s[c], y0[c], (y0[c] - ch[c].measured) / s[c]) +
            (std::isfinite(y1[c]) ? fmtv("%.5g | %+.2f |", y1[c], (y1[c] - ch[c].measured) / s[c]) : std::string("- | - |")) + "\n";
    md += "\n## Candidates\n\n";
    if (ranking.empty()) md += "Not traced: the residual is random within the uncertainty.\n";
    else {
      md += "Signature: (run with the candidate at its nominal strength − run at the fit) / s per channel; both it and the "
            "residual projected off the declared parameters' sensitivities (slopes over the calibration's runs). cosine = "
            "−s·r/(|s||r|); strength α = −s·r/|s|² (in units of the nominal); explained = the share of |r|² that α s removes.\n\n"
            "| rank | candidate | set | nominal | cosine | strength | explained | source |\n|---|---|---|---|---|---|---|---|\n";
      for (std::size_t k = 0; k < ranking.size(); ++k) {
        const Candidate& c = cands[ranking[k].cand];
        std::string set, nom;
        for (const std::string& x : c.set) set += (set.empty() ? "`" : ", `") + x + "`";
        for (const std::string& x : c.nominal) nom += (nom.empty() ? "`" : ", `") + x + "`";
        md += fmtv("| %zu | ", k + 1) + c.name + " | " + set + " | " + nom + " | " +
              (ranking[k].status == "completed" ? fmtv("%+.3f | %.3g | %.0f %%", ranking[k].m.cosine, ranking[k].m.strength,
                                                      100 * ranking[k].m.explained)
                                                : "- | - | " + ranking[k].status) +
              " | " + c.source + " |\n";
      }
    }
    md += "\n## Information criteria and held-out error\n\n−2 ln L = χ² + const for Gaussian errors of known s; "
          "AIC = χ² + 2p, BIC = χ² + p ln n (n = fitted channels). The decision uses BIC: its penalty (ln n per "
          "parameter) is the larger for n ≥ 8 and it picks the true model as n grows, so the loop does not add an "
          "effect the data do not demand.\n\n| model | p | χ² (fitted) | AIC | BIC | χ² held out |\n|---|---|---|---|---|---|\n";
    md += fmtv("| before | %d | %.4g | %.4g | %.4g | %s |\n", p0, chi2_0, aic0, bic0, held ? fmtv("%.4g", ho0).c_str() : "-");
    for (std::size_t k = 0; k < tried.size(); ++k) {
      const Tried& t = tried[k];
      md += fmtv("| after (+ %s)%s | %d | %.4g | %.4g | %.4g | %s |\n", cands[t.cand].name.c_str(),
                 k == sel ? (tried.size() > 1 ? " **lowest BIC**" : "") : "", t.p, t.chi2, t.chi2 + 2 * t.p, bic_of(t),
                 held ? fmtv("%.4g", t.ho).c_str() : "-");
    }
    md += fmtv("\nn = %d fitted channels, %zu held out.\n", n, ch.size() - nfit_ch);
    md += fmtv("\n## Simulations\n\n%d in all: %d in the first calibration, %zu at its fit, %zu for the signatures",
               sims, before.runs, base.size(), structured ? cands.size() * nfit : std::size_t(0));
    for (const Tried& t : tried)
      md += fmtv(", %d in the second calibration with %s, %zu at its fit", t.after.runs, cands[t.cand].name.c_str(), ds.size());
    md += ".\n";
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
