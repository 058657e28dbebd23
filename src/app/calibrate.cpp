#include "calibrate.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>

#include "atomic_file.h"
#include "case_file.h"
#include "csv_writer.h"
#include "dataset.h"
#include "format.h"
#include "jobs.h"
#include "plot.h"
#include "schema.h"
#include "surrogate.h"
#include "sweep.h"

namespace tiledem {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

}  // namespace

// A value for a --set argument: the shortest text that reads back to the same double
std::string value_text(double v) {
  for (int p = 6; p <= 17; ++p) {
    const std::string s = fmtv("%.*g", p, v);
    if (std::stod(s) == v) return s;
  }
  return fmtv("%.17g", v);
}

// Letters, digits and `._-` kept, the rest `_` (folder and column names)
std::string safe_name(const std::string& s) {
  std::string r;
  for (char c : s) r += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ? c : '_';
  return r.empty() ? "_" : r;
}

// ---- Parameters ------------------------------------------------------------------------------------

double CalibrationParameter::value(double u) const {
  return log ? std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))) : lo + u * (hi - lo);
}
double CalibrationParameter::unit(double v) const {
  return log ? (std::log(v) - std::log(lo)) / (std::log(hi) - std::log(lo)) : (v - lo) / (hi - lo);
}
double CalibrationParameter::slope(double u) const {
  return log ? value(u) * (std::log(hi) - std::log(lo)) : hi - lo;
}
std::string CalibrationParameter::setting(double v) const { return key + "=" + value_text(v); }

CalibrationParameter parse_calibration_parameter(const std::string& arg) {
  auto refuse = [&](const std::string& msg) { throw CaseError({{"--params " + arg, 0, 0, "", msg}}); };
  const std::size_t eq = arg.find('=');
  if (eq == std::string::npos) refuse("expected key.path=[lo,hi] (e.g. `pairs.0.friction=[0.2,0.8]`)");
  CalibrationParameter p;
  p.arg = arg;
  p.key = trim(arg.substr(0, eq));
  if (p.key.empty()) refuse("the key path before `=` is empty");
  std::string r = trim(arg.substr(eq + 1));
  if (r.rfind("log", 0) == 0) p.log = true, r = trim(r.substr(3));
  if (r.size() < 2 || r.front() != '[' || r.back() != ']')
    refuse("the range must be `[lo,hi]` or `log[lo,hi]`, got `" + arg.substr(eq + 1) + "`");
  const std::vector<std::string> b = split_values(r.substr(1, r.size() - 2));
  if (b.size() != 2) refuse("the range needs two bounds, `[lo,hi]`");
  if (!parse_number(b[0], p.lo) || !std::isfinite(p.lo) || !parse_number(b[1], p.hi) || !std::isfinite(p.hi))
    refuse("the bounds must be finite numbers, got `" + b[0] + "` and `" + b[1] + "`");
  if (!(p.lo < p.hi)) refuse("the lower bound must be below the upper one");
  if (p.log && !(p.lo > 0)) refuse("a log range needs bounds > 0");
  return p;
}

namespace {

// ---- The state of a calibration -----------------------------------------------------------------

// One design point: its unit-cube coordinates and the batch it belongs to.
struct DesignPoint {
  std::vector<double> u;
  int batch = 1;
  int index = 0;  // within its batch
};

// One run: a dataset at a design point with one seed.
struct CalRun : DatasetRun {
  std::size_t point = 0;
  std::string seed;              // "" : the case's own
};

struct Fit {
  std::vector<GaussianProcess> gps;  // one per channel
  MisfitMinimum min;
  std::vector<double> theta, sd;     // parameters at the minimum and their standard deviations
  Eigen::MatrixXd cov_theta, corr;
};

// The runs of design points [first, points.size()), every dataset and seed.
std::vector<CalRun> make_runs(const std::vector<Dataset>& ds, const std::vector<CalibrationParameter>& params,
                              const std::vector<DesignPoint>& points, std::size_t first,
                              const std::vector<std::string>& seeds) {
  std::vector<CalRun> runs;
  const std::vector<std::string> seed_list = seeds.empty() ? std::vector<std::string>{""} : seeds;
  for (std::size_t p = first; p < points.size(); ++p)
    for (std::size_t i = 0; i < ds.size(); ++i)
      for (const std::string& s : seed_list) {
        // DIR/runs/<dataset>/b<batch>p<index>[-s<seed>]~<hash of its settings>
        std::vector<std::string> set;
        for (std::size_t k = 0; k < params.size(); ++k) set.push_back(params[k].setting(params[k].value(points[p].u[k])));
        if (!s.empty()) set.push_back("seed=" + s);
        const std::string label = fmtv("b%dp%03d", points[p].batch, points[p].index) + (s.empty() ? "" : "-s" + safe_name(s));
        runs.push_back(CalRun{dataset_run(ds[i], i, label, set), p, s});
      }
  return runs;
}

// The deferred names of every dataset checked against its first completed run.
std::vector<CaseProblem> check_deferred(const CalibrateOptions& opt, const std::vector<Dataset>& ds,
                                        const std::vector<CalRun>& runs) {
  std::vector<CaseProblem> problems;
  for (std::size_t i = 0; i < ds.size(); ++i) {
    if (ds[i].deferred.empty()) continue;
    for (const CalRun& r : runs)
      if (r.dataset == i && r.run.status == "completed") {
        auto p = check_run_outputs(ds[i], (fs::path(opt.out_dir) / r.run.folder).string(), r.run.metrics);
        problems.insert(problems.end(), p.begin(), p.end());
        break;
      }
  }
  return problems;
}

// Channel c's training data: the unit-cube points and values of the completed runs that gave it.
void channel_data(const std::vector<Channel>& channels, std::size_t c, const std::vector<DesignPoint>& points,
                  const std::vector<CalRun>& runs, std::vector<std::vector<double>>& x, std::vector<double>& y) {
  // The channel's position among its dataset's channels
  std::size_t pos = 0;
  for (std::size_t k = 0; k < c; ++k) pos += channels[k].dataset == channels[c].dataset;
  x.clear();
  y.clear();
  for (const CalRun& r : runs)
    if (r.dataset == channels[c].dataset && pos < r.values.size() && std::isfinite(r.values[pos])) {
      x.push_back(points[r.point].u);
      y.push_back(r.values[pos]);
    }
}

// Fit the surrogates and minimise the misfit. Returns false (with the reason in `why`) when a channel
// has too few runs.
bool fit_all(const std::vector<Channel>& channels, const std::vector<CalibrationParameter>& params,
             const std::vector<DesignPoint>& points, const std::vector<CalRun>& runs, Fit& fit, std::string& why) {
  const int d = static_cast<int>(params.size());
  const std::size_t need = static_cast<std::size_t>(d) + 2;
  fit.gps.assign(channels.size(), GaussianProcess());
  std::vector<MisfitTerm> terms;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    std::vector<std::vector<double>> x;
    std::vector<double> y;
    channel_data(channels, c, points, runs, x, y);
    if (x.size() < need) {
      why = channels[c].id + " has " + std::to_string(x.size()) + " completed runs, a surrogate in " +
            std::to_string(d) + " parameter" + (d == 1 ? "" : "s") + " needs " + std::to_string(need);
      return false;
    }
    fit.gps[c].fit(x, y);
  }
  for (std::size_t c = 0; c < channels.size(); ++c)
    terms.push_back({&fit.gps[c], channels[c].measured, channels[c].uncertainty});
  // Starts: the three design points with the smallest misfit on the surrogates
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t p = 0; p < points.size(); ++p) order.push_back({misfit(terms, points[p].u), p});
  std::sort(order.begin(), order.end());
  std::vector<std::vector<double>> starts;
  for (std::size_t k = 0; k < order.size() && k < 3; ++k) starts.push_back(points[order[k].second].u);
  fit.min = minimise_misfit(terms, d, starts);
  // The parameters: value(u) and the covariance through its slope, C_theta = J C_u J
  fit.theta.resize(d);
  fit.sd.assign(d, kNaN);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(d, d);
  for (int k = 0; k < d; ++k) {
    fit.theta[k] = params[k].value(fit.min.u[k]);
    J(k, k) = params[k].slope(fit.min.u[k]);
  }
  fit.cov_theta.resize(0, 0);
  fit.corr.resize(0, 0);
  if (fit.min.identified) {
    fit.cov_theta = J * fit.min.covariance * J;
    fit.corr.resize(d, d);
    for (int k = 0; k < d; ++k) fit.sd[k] = std::sqrt(fit.cov_theta(k, k));
    for (int a = 0; a < d; ++a)
      for (int b = 0; b < d; ++b) fit.corr(a, b) = fit.cov_theta(a, b) / (fit.sd[a] * fit.sd[b]);
  }
  return true;
}

// The second batch: the minimum and a Latin hypercube of n - 1 points in the box of three standard
// deviations (at least 0.05 of the range, 0.15 when the minimum is not identified) around it.
void add_refinement(const Fit& fit, int n, std::uint64_t seed, std::vector<DesignPoint>& points) {
  const int d = static_cast<int>(fit.min.u.size());
  std::vector<double> lo(d), hi(d);
  for (int k = 0; k < d; ++k) {
    const double sd_u = fit.min.identified ? std::sqrt(fit.min.covariance(k, k)) : 0.05;
    const double w = std::clamp(3 * sd_u, 0.05, 0.5);
    lo[k] = std::max(0.0, fit.min.u[k] - w);
    hi[k] = std::min(1.0, fit.min.u[k] + w);
  }
  points.push_back({fit.min.u, 2, 0});
  if (n > 1) {
    const auto box = latin_hypercube(n - 1, d, seed + 1);
    for (int i = 0; i < n - 1; ++i) {
      std::vector<double> u(d);
      for (int k = 0; k < d; ++k) u[k] = lo[k] + box[i][k] * (hi[k] - lo[k]);
      points.push_back({u, 2, i + 1});
    }
  }
}

// chi^2 of a design point from its runs' simulated values (mean over its seeds), NaN unless every
// channel has a value.
std::vector<double> point_values(const std::vector<Channel>& channels, std::size_t point, const std::vector<CalRun>& runs) {
  std::vector<double> sum(channels.size(), 0.0);
  std::vector<int> n(channels.size(), 0);
  std::map<std::size_t, std::size_t> first;  // dataset -> its first channel
  for (std::size_t c = channels.size(); c-- > 0;) first[channels[c].dataset] = c;
  for (const CalRun& r : runs) {
    if (r.point != point) continue;
    for (std::size_t k = 0; k < r.values.size(); ++k)
      if (std::isfinite(r.values[k])) sum[first[r.dataset] + k] += r.values[k], ++n[first[r.dataset] + k];
  }
  std::vector<double> v(channels.size(), kNaN);
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (n[c]) v[c] = sum[c] / n[c];
  return v;
}

// chi^2 of simulated values v with the misfit's weights (the measurement's uncertainty and the
// surrogate's noise, as misfit() weighs the surrogates), so that runs and surrogate plot on one scale;
// `residuals` the normalised residuals.
double chi2_of(const std::vector<MisfitTerm>& terms, const std::vector<double>& v, std::vector<double>* residuals = nullptr) {
  double chi2 = 0;
  if (residuals) residuals->assign(terms.size(), kNaN);
  for (std::size_t c = 0; c < terms.size(); ++c) {
    const double ns = terms[c].gp->noise_sd();
    const double r = (v[c] - terms[c].measured) / std::sqrt(terms[c].uncertainty * terms[c].uncertainty + ns * ns);
    if (residuals) (*residuals)[c] = r;
    chi2 += r * r;
  }
  return std::isfinite(chi2) ? chi2 : kNaN;
}

// ---- Outputs -------------------------------------------------------------------------------------

void write_runs_csv(const std::string& path, const std::vector<Dataset>& ds, const std::vector<CalibrationParameter>& params,
                    const std::vector<DesignPoint>& points, const std::vector<CalRun>& runs) {
  std::string out = "dataset,batch,point,seed";
  for (const CalibrationParameter& p : params) out += "," + p.key;
  out += ",status,wall_s,folder,message\n";
  auto quote = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  for (const CalRun& r : runs) {
    const DesignPoint& p = points[r.point];
    out += quote(ds[r.dataset].name) + "," + std::to_string(p.batch) + "," + std::to_string(p.index) + "," + quote(r.seed);
    for (std::size_t k = 0; k < params.size(); ++k) out += "," + value_text(params[k].value(p.u[k]));
    std::string msg = r.run.message;
    for (const std::string& w : r.why) msg += (msg.empty() ? "" : "; ") + w;
    out += "," + quote(r.run.status) + "," + (r.run.skipped ? std::string("") : fmtv("%.3f", r.run.wall_s)) + "," +
           quote(r.run.folder) + "," + quote(msg) + "\n";
  }
  write_file_atomic(path, out);
}

// misfit_<k>.png and residuals_<k>.png: along parameter k through the minimum (the others there), the
// surrogates' chi^2 and normalised residuals; the runs' own values as points against their value of k.
void write_plots(const std::string& dir, const std::vector<Channel>& channels,
                 const std::vector<CalibrationParameter>& params, const std::vector<DesignPoint>& points,
                 const std::vector<CalRun>& runs, const Fit& fit, std::ostream& log) {
  std::vector<MisfitTerm> terms;
  for (std::size_t c = 0; c < channels.size(); ++c)
    terms.push_back({&fit.gps[c], channels[c].measured, channels[c].uncertainty});
  const std::size_t shown = std::min<std::size_t>(channels.size(), 8);  // legible legends
  for (std::size_t k = 0; k < params.size(); ++k) {
    const std::string col = safe_name(params[k].key);
    std::vector<std::string> cols = {col, "chi2_surrogate", "chi2_runs"};
    std::vector<std::string> rcols = {col};
    for (std::size_t c = 0; c < shown; ++c) rcols.push_back("surrogate_" + safe_name(channels[c].id));
    for (std::size_t c = 0; c < shown; ++c) rcols.push_back("runs_" + safe_name(channels[c].id));
    const std::string csv = (fs::path(dir) / ("misfit_" + std::to_string(k + 1) + ".csv")).string();
    const std::string rcsv = (fs::path(dir) / ("residuals_" + std::to_string(k + 1) + ".csv")).string();
    for (const std::string& f : {csv, rcsv}) {
      std::error_code ec;
      fs::remove(f, ec);
    }
    {
      CsvWriter w(csv, cols), wr(rcsv, rcols);
      for (int i = 0; i <= 100; ++i) {
        std::vector<double> u = fit.min.u;
        u[k] = i / 100.0;
        std::vector<double> res;
        const double chi2 = misfit(terms, u, &res);
        w.row({params[k].value(u[k]), chi2, kNaN});
        std::vector<double> row = {params[k].value(u[k])};
        for (std::size_t c = 0; c < shown; ++c) row.push_back(res[c]);
        for (std::size_t c = 0; c < shown; ++c) row.push_back(kNaN);
        wr.row(row);
      }
      for (std::size_t p = 0; p < points.size(); ++p) {
        const std::vector<double> v = point_values(channels, p, runs);
        std::vector<double> rv;
        w.row({params[k].value(points[p].u[k]), kNaN, chi2_of(terms, v, &rv)});
        std::vector<double> row = {params[k].value(points[p].u[k])};
        for (std::size_t c = 0; c < shown; ++c) row.push_back(kNaN);
        for (std::size_t c = 0; c < shown; ++c) row.push_back(rv[c]);
        wr.row(row);
      }
    }
    try {
      LinePlot m;
      m.csv_path = csv;
      m.x_column = col;
      m.y_columns = {"chi2_surrogate", "chi2_runs"};
      m.point_columns = {"chi2_runs"};
      m.log_y = true;
      m.log_x = params[k].log;
      m.title = "misfit along " + params[k].key + " (others at the fit); points: the runs (all parameters varying)";
      m.x_label = params[k].key;
      m.y_label = "chi^2 (sum of squared normalised residuals)";
      plot_csv_columns(m, (fs::path(dir) / ("misfit_" + std::to_string(k + 1) + ".png")).string());
      LinePlot r;
      r.csv_path = rcsv;
      r.x_column = col;
      r.y_columns.assign(rcols.begin() + 1, rcols.end());
      r.point_columns.assign(rcols.begin() + 1 + shown, rcols.end());
      r.title = "normalised residuals along " + params[k].key;
      r.x_label = params[k].key;
      r.log_x = params[k].log;
      r.y_label = "(model - measured) / s, s^2 = uncertainty^2 + simulation scatter^2";
      plot_csv_columns(r, (fs::path(dir) / ("residuals_" + std::to_string(k + 1) + ".png")).string());
    } catch (const PlotError& e) {
      log << "no calibration plots: " << e.what() << "\n";
      return;
    }
  }
}

struct Counts {
  int runs = 0, completed = 0, failed = 0, timed_out = 0, other = 0, before = 0, run_now = 0;
  double wall_s = 0;
};

Counts count_runs(const std::vector<CalRun>& runs) {
  Counts n;
  for (const CalRun& r : runs) {
    ++n.runs;
    if (r.run.skipped) ++n.before;
    else if (r.run.exit_code >= 0) ++n.run_now, n.wall_s += r.run.wall_s;
    if (r.run.status == "completed") ++n.completed;
    else if (r.run.status == "failed") ++n.failed;
    else if (r.run.status == "timed out") ++n.timed_out;
    else ++n.other;
  }
  return n;
}

void write_report(const CalibrateOptions& opt, const std::vector<Dataset>& ds, const std::vector<Channel>& channels,
                  const std::vector<CalibrationParameter>& params, const std::vector<DesignPoint>& points,
                  const std::vector<CalRun>& runs, const Fit& fit, const std::vector<Fit>& history, std::ostream& log) {
  const int d = static_cast<int>(params.size());
  std::vector<MisfitTerm> terms;
  for (std::size_t c = 0; c < channels.size(); ++c)
    terms.push_back({&fit.gps[c], channels[c].measured, channels[c].uncertainty});
  std::vector<double> res;
  misfit(terms, fit.min.u, &res);
  const Counts n = count_runs(runs);
  // The runs at the minimum of the first fit (the second batch's first point), when there is a second
  // batch: a check of the surrogates by simulation near the final fit (the final minimum itself is not
  // simulated; an invocation with a larger --budget would)
  std::vector<double> at_min(channels.size(), kNaN);
  for (std::size_t p = 0; p < points.size(); ++p)
    if (points[p].batch == 2 && points[p].index == 0) at_min = point_values(channels, p, runs);
  const int dof = static_cast<int>(channels.size()) - d;

  // calibration.json
  ordered_json j;
  j["command"] = "tiledem calibrate";
  ordered_json jd = ordered_json::array();
  for (const Dataset& x : ds) {
    ordered_json e;
    e["name"] = x.name;
    e["folder"] = x.dir;
    e["case"] = x.case_file;
    e["set"] = x.overrides;
    e["source"] = x.source;
    jd.push_back(e);
  }
  j["datasets"] = jd;
  ordered_json jp = ordered_json::array();
  for (int k = 0; k < d; ++k) {
    ordered_json e;
    e["key"] = params[k].key;
    e["lo"] = params[k].lo;
    e["hi"] = params[k].hi;
    e["scale"] = params[k].log ? "log" : "linear";
    e["value"] = fit.theta[k];
    e["sd"] = num(fit.sd[k]);
    e["at_bound"] = static_cast<bool>(fit.min.at_bound[k]);
    jp.push_back(e);
  }
  j["parameters"] = jp;
  j["identified"] = fit.min.identified;
  if (fit.min.identified) {
    ordered_json corr = ordered_json::array(), cov = ordered_json::array();
    for (int a = 0; a < d; ++a) {
      ordered_json rc = ordered_json::array(), rv = ordered_json::array();
      for (int b = 0; b < d; ++b) rc.push_back(fit.corr(a, b)), rv.push_back(fit.cov_theta(a, b));
      corr.push_back(rc);
      cov.push_back(rv);
    }
    j["correlation"] = corr;
    j["covariance"] = cov;
  }
  j["uncertainty_method"] =
      "Laplace: covariance 2 H^-1 of chi^2 on the Gaussian-process surrogates at the minimum (central differences), "
      "through d value / d u";
  j["chi2"] = fit.min.chi2;
  j["channels"] = channels.size();
  j["degrees_of_freedom"] = dof;
  j["chi2_per_dof"] = dof > 0 ? num(fit.min.chi2 / dof) : ordered_json(nullptr);
  ordered_json jr = ordered_json::array();
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const Channel& ch = channels[c];
    const Observable& o = ds[ch.dataset].observables[ch.observable];
    ordered_json e;
    e["id"] = ch.id;
    e["dataset"] = ds[ch.dataset].name;
    e["observable"] = o.name;
    e["kind"] = o.is_curve() ? "curve" : "metric";
    e["quantity"] = o.is_curve() ? o.file + ":" + o.y_column : o.metric;
    e["unit"] = ch.unit;
    e["controls"] = ch.controls;
    e["measured"] = ch.measured;
    e["uncertainty"] = ch.uncertainty;
    e["surrogate"] = fit.gps[c].mean(fit.min.u);
    e["surrogate_sd"] = std::sqrt(fit.gps[c].variance(fit.min.u));
    e["simulation_noise_sd"] = fit.gps[c].noise_sd();
    e["normalised_residual"] = res[c];  // (surrogate - measured) / sqrt(uncertainty^2 + noise^2)
    e["simulated_at_first_fit"] = num(at_min[c]);  // the run at the first batch's minimum
    e["normalised_residual_simulated_at_first_fit"] = num((at_min[c] - ch.measured) / ch.uncertainty);
    ordered_json g;
    g["length_scales"] = fit.gps[c].hyper().length;
    g["signal_var"] = fit.gps[c].hyper().signal_var;
    g["noise_var"] = fit.gps[c].hyper().noise_var;
    g["log_likelihood"] = fit.gps[c].hyper().log_likelihood;
    g["points"] = fit.gps[c].size();
    e["gp"] = g;
    jr.push_back(e);
  }
  j["residuals"] = jr;
  ordered_json jh = ordered_json::array();
  for (std::size_t b = 0; b < history.size(); ++b) {
    ordered_json e;
    e["batch"] = b + 1;
    e["values"] = history[b].theta;
    e["sd"] = history[b].sd;
    e["chi2"] = history[b].min.chi2;
    jh.push_back(e);
  }
  j["fits"] = jh;
  ordered_json js;
  js["design"] = "maximin Latin hypercube, seed " + std::to_string(opt.design_seed);
  js["design_points"] = points.size();
  js["runs"] = n.runs;
  js["completed"] = n.completed;
  js["failed"] = n.failed;
  js["timed_out"] = n.timed_out;
  js["not_finished"] = n.other;
  js["completed_before"] = n.before;
  js["run_now"] = n.run_now;
  js["wall_s_of_runs_now"] = n.wall_s;
  ordered_json jruns = ordered_json::array();
  for (const CalRun& r : runs) {
    ordered_json e;
    e["dataset"] = ds[r.dataset].name;
    e["batch"] = points[r.point].batch;
    e["point"] = points[r.point].index;
    ordered_json v = ordered_json::array();
    for (int k = 0; k < d; ++k) v.push_back(params[k].value(points[r.point].u[k]));
    e["values"] = v;
    e["seed"] = r.seed;
    e["folder"] = r.run.folder;
    e["status"] = r.run.status;
    e["message"] = r.run.message;
    e["missing"] = r.why;
    jruns.push_back(e);
  }
  js["list"] = jruns;
  j["simulations"] = js;
  write_file_atomic((fs::path(opt.out_dir) / "calibration.json").string(), j.dump(2) + "\n");

  // report.md
  std::string md = "# Calibration\n\n";
  md += "`tiledem calibrate`";
  for (const Dataset& x : ds) md += " " + x.dir;
  for (const CalibrationParameter& p : params) md += " --params '" + p.arg + "'";
  md += "\n\n## Datasets\n\n| dataset | case | overrides | observables | source |\n|---|---|---|---|---|\n";
  for (const Dataset& x : ds) {
    std::string set, obs;
    for (const std::string& s : x.overrides) set += (set.empty() ? "`" : ", `") + s + "`";
    for (const Observable& o : x.observables)
      obs += (obs.empty() ? "" : "; ") + o.name + (o.is_curve() ? fmtv(" (curve, %zu points)", o.points.size())
                                                               : fmtv(" = %.6g ± %.3g %s", o.value, o.uncertainty, o.unit.c_str()));
    md += "| " + x.name + " | " + x.case_file + " | " + set + " | " + obs + " | " + x.source + " |\n";
  }
  md += "\n## Fitted parameters\n\n| parameter | range | fitted | standard deviation | note |\n|---|---|---|---|---|\n";
  for (int k = 0; k < d; ++k)
    md += "| `" + params[k].key + "` | " + (params[k].log ? "log " : "") + fmtv("[%.6g, %.6g]", params[k].lo, params[k].hi) +
          " | " + fmtv("%.6g", fit.theta[k]) + " | " + (std::isfinite(fit.sd[k]) ? fmtv("%.3g", fit.sd[k]) : "not determined") +
          " | " + (fit.min.at_bound[k] ? "at the bound of its range: widen it" : "") + " |\n";
  if (fit.min.identified && d > 1) {
    md += "\nCorrelations:\n\n|   |";
    for (int k = 0; k < d; ++k) md += " " + params[k].key + " |";
    md += "\n|---|" + [&] { std::string s; for (int k = 0; k < d; ++k) s += "---|"; return s; }() + "\n";
    for (int a = 0; a < d; ++a) {
      md += "| " + params[a].key + " |";
      for (int b = 0; b < d; ++b) md += fmtv(" %.3f |", fit.corr(a, b));
      md += "\n";
    }
  }
  if (!fit.min.identified)
    md += "\nThe misfit's Hessian is not positive definite at the minimum: the data do not determine every "
          "parameter (a flat direction); no standard deviations.\n";
  md += "\nUncertainties: the Laplace approximation, covariance 2 H⁻¹ of χ² at its minimum on the surrogates "
        "(each term weighted by the measurement's uncertainty and the simulation's own scatter, the surrogate's "
        "noise).\n";
  md += fmtv("\n## Residuals\n\nχ² = %.4g over %zu channel%s, %d parameter%s", fit.min.chi2, channels.size(),
            channels.size() == 1 ? "" : "s", d, d == 1 ? "" : "s");
  md += dof > 0 ? fmtv(" (χ²/dof = %.3g)", fit.min.chi2 / dof) : std::string(" (no degrees of freedom left: as many parameters as channels or more)");
  md += ".\n\n| channel | measured | uncertainty | surrogate at fit | simulated at the first fit's minimum | (surrogate − measured)/s | "
        "simulation scatter |\n|---|---|---|---|---|---|---|\n";
  for (std::size_t c = 0; c < channels.size(); ++c)
    md += "| " + channels[c].id + " | " + fmtv("%.6g", channels[c].measured) + " | " + fmtv("%.3g", channels[c].uncertainty) +
          " | " + fmtv("%.6g", fit.gps[c].mean(fit.min.u)) + " | " +
          (std::isfinite(at_min[c]) ? fmtv("%.6g", at_min[c]) : std::string("-")) + " | " + fmtv("%+.3f", res[c]) + " | " +
          fmtv("%.3g", fit.gps[c].noise_sd()) + " |\n";
  md += fmtv("\n## Simulations\n\n%zu design points (%d runs: %d completed, %d failed, %d timed out, %d not finished; "
            "%d completed before this invocation). A run that failed or timed out is left out of "
            "the surrogates (rejected) and tried again when the same command is run again.\n",
            points.size(), n.runs, n.completed, n.failed, n.timed_out, n.other, n.before);
  for (const CalRun& r : runs)
    if (r.run.status != "completed")
      md += "- " + r.run.folder + ": " + r.run.status + (r.run.message.empty() ? "" : ": " + r.run.message) + "\n";
  if (history.size() > 1) {
    md += "\nFit after each batch:\n\n| batch | chi² |";
    for (int k = 0; k < d; ++k) md += " " + params[k].key + " |";
    md += "\n|---|---|" + [&] { std::string s; for (int k = 0; k < d; ++k) s += "---|"; return s; }() + "\n";
    for (std::size_t b = 0; b < history.size(); ++b) {
      md += fmtv("| %zu | %.4g |", b + 1, history[b].min.chi2);
      for (int k = 0; k < d; ++k)
        md += fmtv(" %.6g", history[b].theta[k]) + (std::isfinite(history[b].sd[k]) ? fmtv(" ± %.3g", history[b].sd[k]) : "") + " |";
      md += "\n";
    }
  }
  if (opt.plots) md += "\n## Plots\n\n";
  for (int k = 0; k < d && opt.plots; ++k)
    md += fmtv("- `misfit_%d.png`, `residuals_%d.png`: along `", k + 1, k + 1) + params[k].key + "`\n";
  write_file_atomic((fs::path(opt.out_dir) / "report.md").string(), md);
  (void)log;
}

void print_fit(const std::vector<CalibrationParameter>& params, const Fit& fit, std::ostream& log) {
  log << fmtv("chi^2 %.4g at", fit.min.chi2);
  for (std::size_t k = 0; k < params.size(); ++k)
    log << " " << params[k].key << " = " << fmtv("%.6g", fit.theta[k])
        << (std::isfinite(fit.sd[k]) ? fmtv(" +- %.3g", fit.sd[k]) : std::string(" (sd not determined)"))
        << (fit.min.at_bound[k] ? " (at its bound)" : "");
  log << "\n";
}

}  // namespace

int run_calibrate_command(const CalibrateOptions& opt, std::ostream& log) {
  std::vector<std::string> problems;
  auto note = [&](const std::string& p) {
    if (std::find(problems.begin(), problems.end(), p) == problems.end()) problems.push_back(p);
  };
  auto note_all = [&](const CaseError& e) {
    for (const CaseProblem& p : e.problems()) note(p.text());
  };
  // Parameters, datasets, options: every problem before anything runs
  std::vector<CalibrationParameter> params;
  for (const std::string& a : opt.params) {
    try {
      params.push_back(parse_calibration_parameter(a));
    } catch (const CaseError& e) {
      note_all(e);
    }
  }
  if (opt.params.empty()) note("--params: give at least one parameter, key.path=[lo,hi]");
  for (std::size_t a = 0; a < params.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (params[a].key == params[b].key) note("--params " + params[a].arg + ": `" + params[a].key + "` is given twice");
  if (opt.datasets.empty()) note("give at least one dataset (a folder with dataset.yaml)");
  if (opt.out_dir.empty()) note("--out: the calibration needs an output folder");
  if (opt.jobs < 1) note("--jobs must be >= 1");
  if (!(opt.refine >= 0 && opt.refine < 1)) note("--refine must be in [0, 1)");
  std::vector<Dataset> ds;
  for (const std::string& p : opt.datasets) {
    try {
      ds.push_back(load_dataset(p));
      ds.back().overrides.insert(ds.back().overrides.end(), opt.extra_set.begin(), opt.extra_set.end());
    } catch (const CaseError& e) {
      note_all(e);
    }
  }
  for (std::size_t a = 0; a < ds.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (safe_name(ds[a].name) == safe_name(ds[b].name))
        note(ds[a].file + ": dataset name `" + ds[a].name + "` is also that of " + ds[b].file + ": give one a `name`");
  for (const std::string& s : opt.seeds)
    if (s.empty()) note("--seeds: an empty seed");
  // Every parameter on every dataset's case, at both ends of its range (the others at their lower
  // bounds: a parameter may need another, as k2_over_k1 needs the hysteretic law's every pair)
  for (const Dataset& x : ds)
    for (const CalibrationParameter& p : params)
      for (double v : {p.lo, p.hi}) {
        std::vector<std::string> sets = x.overrides;
        for (const CalibrationParameter& o : params)
          if (o.key != p.key) sets.push_back(o.setting(o.lo));
        sets.push_back(p.setting(v));
        if (!opt.seeds.empty()) sets.push_back("seed=" + opt.seeds.front());
        try {
          load_case(x.case_path, sets);
        } catch (const CaseError& e) {
          for (const CaseProblem& q : e.problems())
            note(x.file + ": the case " + x.case_file + " with --params " + p.arg + ": " + q.text());
        }
      }
  const int d = static_cast<int>(params.size());
  const int budget = opt.budget > 0 ? opt.budget : opt.points_per_param * std::max(d, 1);
  const int n2 = opt.refine > 0 ? std::max(1, static_cast<int>(std::lround(budget * opt.refine))) : 0;
  const int n1 = budget - n2;
  if (problems.empty() && n1 < d + 2)
    note(fmtv("%s: the first batch (%d points) needs at least %d points for %d parameter%s",
              opt.budget > 0 ? fmtv("--budget %d", budget).c_str()
                             : fmtv("--points-per-param %d (budget %d)", opt.points_per_param, budget).c_str(),
              n1, d + 2, d, d == 1 ? "" : "s"));
  if (!problems.empty()) {
    for (const std::string& p : problems) std::cerr << p << "\n";
    std::cerr << "tiledem: the calibration has " << problems.size() << " problem" << (problems.size() == 1 ? "" : "s")
              << "; nothing was run\n";
    return 2;
  }

  try {
    const std::vector<Channel> channels = dataset_channels(ds);
    log << "calibrate " << d << " parameter" << (d == 1 ? "" : "s") << " on " << ds.size() << " dataset"
        << (ds.size() == 1 ? "" : "s") << " (" << channels.size() << " channel" << (channels.size() == 1 ? "" : "s")
        << "): " << n1 << " + " << n2 << " design points, " << ds.size() * std::max<std::size_t>(1, opt.seeds.size())
        << " run" << (ds.size() * std::max<std::size_t>(1, opt.seeds.size()) == 1 ? "" : "s") << " each\n";
    for (const Dataset& x : ds)
      for (const std::string& n : x.deferred)
        log << x.file << ": " << n << ": no observer of the case declares it; checked after the first run\n";
    fs::create_directories(opt.out_dir);

    // Batch 1: the Latin hypercube
    std::vector<DesignPoint> points;
    const auto lhs = latin_hypercube(n1, d, opt.design_seed);
    for (int i = 0; i < n1; ++i) points.push_back({lhs[i], 1, i});
    std::vector<CalRun> runs = make_runs(ds, params, points, 0, opt.seeds);
    int rc = run_dataset_jobs(opt, opt.out_dir, ds, runs, log);
    write_runs_csv((fs::path(opt.out_dir) / "runs.csv").string(), ds, params, points, runs);
    if (rc == 130) {
      log << "interrupted: run the same command again to continue\n";
      return 130;
    }
    const std::vector<CaseProblem> bad = check_deferred(opt, ds, runs);
    if (!bad.empty()) {
      for (const CaseProblem& p : bad) std::cerr << p.text() << "\n";
      std::cerr << "tiledem: the datasets have " << bad.size() << " problem" << (bad.size() == 1 ? "" : "s")
                << " that the first run shows; the calibration stopped\n";
      return 2;
    }
    std::vector<Fit> history(1);
    std::string why;
    if (!fit_all(channels, params, points, runs, history[0], why)) {
      std::cerr << "tiledem: error: cannot fit: " << why << " (runs.csv lists the runs and why they failed)\n";
      return 3;
    }
    log << "fit on the first batch: ";
    print_fit(params, history[0], log);

    // Batch 2: near the minimum
    if (n2 > 0) {
      const std::size_t first = points.size();
      add_refinement(history[0], n2, opt.design_seed, points);
      std::vector<CalRun> more = make_runs(ds, params, points, first, opt.seeds);
      rc = run_dataset_jobs(opt, opt.out_dir, ds, more, log);
      runs.insert(runs.end(), more.begin(), more.end());
      write_runs_csv((fs::path(opt.out_dir) / "runs.csv").string(), ds, params, points, runs);
      if (rc == 130) {
        log << "interrupted: run the same command again to continue\n";
        return 130;
      }
      history.emplace_back();
      if (!fit_all(channels, params, points, runs, history.back(), why)) {
        std::cerr << "tiledem: error: cannot fit: " << why << "\n";
        return 3;
      }
      log << "fit on both batches: ";
      print_fit(params, history.back(), log);
    }
    const Fit& fit = history.back();
    write_report(opt, ds, channels, params, points, runs, fit, history, log);
    if (opt.plots) write_plots(opt.out_dir, channels, params, points, runs, fit, log);
    const Counts n = count_runs(runs);
    log << "simulations: " << n.runs << " runs (" << n.completed << " completed, " << n.failed << " failed, "
        << n.timed_out << " timed out; " << n.before << " completed before); results in " << opt.out_dir
        << " (calibration.json, report.md, runs.csv)\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace tiledem
