#include "dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "case_file.h"
#include "case_reader.h"
#include "csv_fields.h"
#include "input_file.h"
#include "observer.h"
#include "runner.h"

namespace tiledem {

namespace fs = std::filesystem;
using namespace casefile;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SchemaNode build_dataset_schema() {
  SchemaNode curve = map_key("curve", "two columns of a CSV file that the run writes, compared at the measured x",
                             {string_key("file", "the run's CSV file, relative to its folder (`timeseries.csv`)").req(),
                              string_key("x", "its x column (the unit is the name's suffix: `t_s`)").req(),
                              string_key("y", "its y column (`punch_pressure_Pa`)").req(),
                              string_key("points", "the measured points: a CSV file beside dataset.yaml, header "
                                                   "`<x>,<y>` or `<x>,<y>,uncertainty` (uncertainty in y's unit)")
                                  .req()});
  SchemaNode obs = map_key(
      "", "",
      {string_key("name", "unique within the dataset (default: the metric, or the curve's y column)"),
       string_key("metric", "a summary.json `metrics` key of the run (`compression_E_Pa`, `phi_lin_deg`)"), curve,
       number_key("value", "a metric's measured value, SI, in `unit`"),
       number_key("uncertainty", "standard uncertainty (one standard deviation) in `unit`; a curve: of the points "
                                 "whose file gives none")
           .above(0),
       string_key("unit", "the SI unit of the value, as the metric's or y column's suffix writes it (`Pa`, `deg`, "
                          "`N_m`; `1` for a number without unit)")
           .req(),
       string_key("source", "where this number comes from, when it is not the dataset's `source`"),
       enum_key("branch", {"loading", "unloading"},
                "which branch of a load cycle the observable measures (a loading or an unloading modulus): "
                "`tiledem loop` compares the residuals of the two (hysteresis)")});
  obs.one_of({"metric", "curve"});
  SchemaNode root = map_key(
      "", "",
      {string_key("name", "the dataset's name in reports (default: its folder's name)"),
       string_key("description", "one line: what was measured"),
       string_key("source", "where the numbers come from: publication, section, table or figure; lab and date").req(),
       string_key("case", "the case file the dataset measures, relative to its folder").req(),
       list_key("set", "overrides of the case for this measurement, `key.path=value` as `tiledem run --set`",
                string_key("", "")),
       list_of_maps_key("controls",
                        "conditions of the measurement (normal stress, speed, ...) kept with its residuals",
                        {string_key("name", "the condition, unit as its suffix (`sigma_n_Pa`)").req(),
                         number_key("value", "its value, SI").req()}),
       list_key("observables", "what was measured: metrics and curves", obs).req().items(1)});
  return root;
}

// Does `name` match one of `patterns` (file_name_matches)?
bool matches_any(const std::string& name, const std::vector<std::string>& patterns) {
  for (const std::string& p : patterns)
    if (file_name_matches(name, p)) return true;
  return false;
}

// "`a`, `b`, `c`" (at most `max`, then "...")
std::string name_list(const std::vector<std::string>& names, std::size_t max = 12) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < max; ++i) s += (i ? ", `" : "`") + names[i] + "`";
  if (names.size() > max) s += ", ...";
  return s;
}

// The header and rows of a small CSV file: fields per line, with their line numbers; blank lines and
// lines starting with `#` left out.
struct CsvText {
  std::vector<std::string> header;
  int header_line = 0;
  std::vector<std::pair<int, std::vector<std::string>>> rows;
};

CsvText split_csv(const std::string& text) {
  CsvText c;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = csv_trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (c.header.empty() && !c.header_line) {
      c.header = csv_fields(t);
      c.header_line = n;
    } else {
      c.rows.push_back({n, csv_fields(t)});
    }
  }
  return c;
}

// The names of `patterns` that are plain names (no `*`, `#`), for suggestions.
std::vector<std::string> plain_names(const std::vector<std::string>& patterns) {
  std::vector<std::string> r;
  for (const std::string& p : patterns)
    if (p.find_first_of("*#") == std::string::npos) r.push_back(p);
  return r;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string near = nearest_word(word, candidates);
  return near.empty() ? "" : ", did you mean `" + near + "`?";
}

// The unit check of a value named `key` (a metric or column) written in `unit`.
void check_unit(Context& ctx, const MapReader& m, const std::string& key, const std::string& unit) {
  const std::string want = unit_of_key(key), got = normalise_unit(unit);
  if (got == want) return;
  std::string msg = "unit `" + unit + "`";
  if (got == "?")
    msg += " is not one of the SI units of the key suffixes (Pa, m, s, N/m, kg, deg, ...; `1` for none)";
  else
    msg += " does not agree with `" + key + "`";
  msg += ": `" + key + "` is " + (want.empty() ? std::string("a number without unit (`unit: 1`)") : "in " + want) +
         "; values are SI, in the unit of the key's suffix";
  ctx.add(m.at("unit"), m.path("unit"), msg);
}

// The measured points of a curve: `<x>,<y>[,uncertainty]` under the run's column names.
void read_points(Context& ctx, const MapReader& m, const MapReader& c, Observable& o, bool default_sigma,
                 double sigma, const std::string& shown_path) {
  std::string text;
  try {
    text = read_input_file(o.points_file, "the points of " + m.path("curve"), kMaxTableFileBytes);
  } catch (const InputFileError& e) {
    ctx.add(c.at("points"), c.path("points"), std::string("cannot read the measured points: ") + e.what());
    return;
  }
  auto add = [&](int line, int col, const std::string& msg) {
    ctx.problems.push_back({shown_path, line, col, "", msg});
  };
  const CsvText t = split_csv(text);
  const std::vector<std::string> two = {o.x_column, o.y_column}, three = {o.x_column, o.y_column, "uncertainty"};
  if (t.header != two && t.header != three) {
    add(t.header_line ? t.header_line : 1, 0,
        "the header must be `" + o.x_column + "," + o.y_column + "` or `" + o.x_column + "," + o.y_column +
            ",uncertainty` (the run's columns of " + m.path("curve") + ", units in their suffixes), not `" +
            [&] {
              std::string h;
              for (std::size_t i = 0; i < t.header.size(); ++i) h += (i ? "," : "") + t.header[i];
              return h;
            }() +
            "`");
    return;
  }
  const bool own_sigma = t.header.size() == 3;
  if (!own_sigma && !default_sigma)
    ctx.add(m.at(), m.path("uncertainty"),
            "the points of `" + c.str("points") + "` have no uncertainty column: give `uncertainty` here or a third "
            "column `uncertainty` in the file");
  for (const auto& [line, f] : t.rows) {
    if (f.size() != t.header.size()) {
      add(line, 0, "has " + std::to_string(f.size()) + " fields, the header " + std::to_string(t.header.size()));
      continue;
    }
    CurvePoint p;
    p.line = line;
    double* dst[3] = {&p.x, &p.y, &p.uncertainty};
    bool ok = true;
    for (std::size_t k = 0; k < f.size(); ++k)
      if (!parse_number(f[k], *dst[k]) || !std::isfinite(*dst[k])) {
        add(line, 0, "`" + t.header[k] + "`: `" + f[k] + "` is not a finite number");
        ok = false;
      }
    if (!ok) continue;
    if (!own_sigma) p.uncertainty = sigma;
    if (own_sigma && !(p.uncertainty > 0)) {
      add(line, 0, "`uncertainty` must be > 0, got " + num(p.uncertainty));
      continue;
    }
    o.points.push_back(p);
  }
  if (t.rows.empty()) add(t.header_line, 0, "the curve has no points (only its header)");
}

}  // namespace

DeclaredOutputs declared_outputs(const CaseConfig& cfg) {
  DeclaredOutputs d;
  d.metrics = runner_metric_patterns();
  for (const ObserverConfig& o : cfg.output.observers) {
    const ObserverKind* k = find_observer_kind(o.kind);
    if (!k || !k->outputs) {
      if (std::find(d.undeclared_kinds.begin(), d.undeclared_kinds.end(), o.kind) == d.undeclared_kinds.end())
        d.undeclared_kinds.push_back(o.kind);
      continue;
    }
    ObserverOutputs out;
    k->outputs(out);
    d.metrics.insert(d.metrics.end(), out.metrics.begin(), out.metrics.end());
    for (auto& [file, cols] : out.csv_columns) {
      auto& c = d.csv[file];
      c.insert(c.end(), cols.begin(), cols.end());
    }
  }
  // A leading `*_` is a wall's name (ObserverOutputs): per wall of this case its name and the names of
  // its parts (a box's faces: `box_xlo_force_x_N`), so that a column of a wall the case does not have
  // is refused and the nearest real one suggested
  auto expand = [&](std::vector<std::string>& names) {
    std::vector<std::string> r;
    for (const std::string& n : names) {
      if (n.rfind("*_", 0) != 0) {
        r.push_back(n);
        continue;
      }
      for (const WallConfig& w : cfg.walls) {
        r.push_back(w.name + n.substr(1));
        r.push_back(w.name + "_*" + n.substr(1));
      }
    }
    names = r;
  };
  expand(d.metrics);
  for (auto& [file, cols] : d.csv) expand(cols);
  return d;
}

const SchemaNode& dataset_schema() {
  static const SchemaNode s = build_dataset_schema();
  return s;
}

std::string normalise_unit(const std::string& unit) {
  if (unit.empty() || unit == "1" || unit == "-") return "";
  for (const auto& [suffix, shown] : unit_suffixes())
    if (unit == suffix.substr(1) || unit == shown) return shown;
  return "?";
}

Dataset load_dataset(const std::string& path) {
  const bool is_dir = fs::is_directory(path);
  const std::string file = is_dir ? (fs::path(path) / "dataset.yaml").string() : path;
  const std::string text = read_yaml_input(file, "the dataset");
  Dataset d = load_dataset_from_string(text, file, fs::path(file).parent_path().string());
  d.dir = is_dir ? path : fs::path(file).parent_path().string();
  return d;
}

Dataset load_dataset_from_string(const std::string& yaml, const std::string& file, const std::string& dir) {
  YAML::Node root = parse_yaml_document(yaml, file);
  std::vector<CaseProblem> problems;
  validate_node(root, dataset_schema(), file, "", problems);
  if (!problems.empty()) throw CaseError(problems);

  Context ctx;
  ctx.file = file;
  ctx.base_dir = fs::absolute(dir.empty() ? fs::path(".") : fs::path(dir)).lexically_normal().string();
  MapReader r(root, dataset_schema(), "", Where{1, 1});
  Dataset d;
  d.file = file;
  d.dir = dir;
  d.name = r.has("name") ? r.str("name") : fs::absolute(fs::path(ctx.base_dir)).filename().string();
  if (r.has("description")) d.description = r.str("description");
  d.source = r.str("source");
  d.case_file = r.str("case");
  d.case_path = resolve_path(ctx, d.case_file);
  for (const auto& [s, w] : r.strings("set")) d.overrides.push_back(s);
  for (const MapReader& c : r.maps("controls")) {
    const std::string n = c.str("name");
    for (const Control& k : d.controls)
      if (k.name == n) ctx.add(c.at("name"), c.path("name"), "control `" + n + "` is given twice");
    d.controls.push_back({n, c.number("value")});
  }

  // The case it measures, with its overrides: the case loader's checks
  CaseConfig cfg;
  bool have_case = false;
  std::error_code ec;
  if (!fs::exists(d.case_path, ec)) {
    ctx.add(r.at("case"), "case",
            "the case file `" + d.case_file + "` does not exist (looked for " + d.case_path +
                "); the dataset measures a case that this checkout does not have");
  } else {
    try {
      cfg = load_case(d.case_path, d.overrides);
      have_case = true;
    } catch (const CaseError& e) {
      const auto sets = r.strings("set");
      for (CaseProblem p : e.problems()) {
        // A problem of an override: at its line of dataset.yaml
        for (std::size_t i = 0; i < sets.size(); ++i)
          if (p.file == "--set " + sets[i].first) {
            p.message = (p.path.empty() ? "" : p.path + ": ") + p.message;
            p.file = file;
            p.line = sets[i].second.line;
            p.column = sets[i].second.column;
            p.path = item_path("set", i);
          }
        ctx.problems.push_back(p);
      }
    }
  }
  const DeclaredOutputs out = have_case ? declared_outputs(cfg) : DeclaredOutputs{};
  const std::vector<std::string> known_metrics = plain_names(out.metrics);

  // The observables
  for (const MapReader& m : r.maps("observables")) {
    Observable o;
    o.line = m.at().line;
    o.unit = m.str("unit");
    if (m.has("source")) o.source = m.str("source");
    if (m.has("branch")) o.branch = m.str("branch");
    if (m.has("metric")) {
      o.metric = m.str("metric");
      o.name = m.has("name") ? m.str("name") : o.metric;
      check_unit(ctx, m, o.metric, o.unit);
      if (!m.has("value")) ctx.add(m.at(), m.path("value"), "a metric needs its measured `value` (in `unit`)");
      else o.value = m.number("value");
      if (!m.has("uncertainty"))
        ctx.add(m.at(), m.path("uncertainty"), "a metric needs its standard `uncertainty` (> 0, in `unit`)");
      else o.uncertainty = m.number("uncertainty");
      if (have_case && !matches_any(o.metric, out.metrics)) {
        if (out.undeclared_kinds.empty())
          ctx.add(m.at("metric"), m.path("metric"),
                  "unknown metric `" + o.metric + "`: the case's observers do not give it" +
                      did_you_mean(o.metric, known_metrics) + " (they give " + name_list(known_metrics) + ")");
        else
          d.deferred.push_back("metric " + o.metric);
      }
    } else {
      MapReader c = m.map("curve");
      o.file = c.str("file");
      o.x_column = c.str("x");
      o.y_column = c.str("y");
      o.name = m.has("name") ? m.str("name") : o.y_column;
      check_unit(ctx, m, o.y_column, o.unit);
      if (m.has("value"))
        ctx.add(m.at("value"), m.path("value"), "a curve takes its measured values from `curve.points`, not `value`");
      const std::string pts = c.str("points");
      o.points_file = resolve_path(ctx, pts);
      read_points(ctx, m, c, o, m.has("uncertainty"), m.has("uncertainty") ? m.number("uncertainty") : 0,
                  (fs::path(dir) / pts).lexically_normal().string());
      auto it = out.csv.find(o.file);
      for (const auto& [key, col] : {std::pair<const char*, std::string>{"x", o.x_column}, {"y", o.y_column}}) {
        if (!have_case) break;
        if (it == out.csv.end()) {
          // A CSV file no kind declares (a density map's, a new observer's): checked after the first run
          d.deferred.push_back(o.file + ":" + col);
        } else if (!matches_any(col, it->second)) {
          ctx.add(c.at(key), c.path(key),
                  "`" + o.file + "` has no column `" + col + "`" + did_you_mean(col, plain_names(it->second)) +
                      " (its columns: " + name_list(it->second, 40) + ")");
        }
      }
    }
    for (const Observable& p : d.observables)
      if (p.name == o.name)
        ctx.add(m.has("name") ? m.at("name") : m.at(), m.path("name"),
                "observable `" + o.name + "` is given twice (first at line " + std::to_string(p.line) +
                    "): give each a `name`");
    d.observables.push_back(std::move(o));
  }
  if (!ctx.problems.empty()) throw CaseError(ctx.problems);
  return d;
}

std::vector<Channel> dataset_channels(const std::vector<Dataset>& datasets) {
  std::vector<Channel> out;
  for (std::size_t i = 0; i < datasets.size(); ++i) {
    const Dataset& d = datasets[i];
    std::map<std::string, double> controls;
    for (const Control& c : d.controls) controls[c.name] = c.value;
    for (std::size_t k = 0; k < d.observables.size(); ++k) {
      const Observable& o = d.observables[k];
      Channel c;
      c.dataset = i;
      c.observable = k;
      c.unit = o.unit;
      c.controls = controls;
      if (!o.is_curve()) {
        c.id = d.name + "/" + o.name;
        c.measured = o.value;
        c.uncertainty = o.uncertainty;
        out.push_back(c);
        continue;
      }
      for (std::size_t p = 0; p < o.points.size(); ++p) {
        Channel q = c;
        q.point = static_cast<int>(p);
        q.id = d.name + "/" + o.name + "@" + o.x_column + "=" + num(o.points[p].x);
        q.measured = o.points[p].y;
        q.uncertainty = o.points[p].uncertainty;
        q.controls[o.x_column] = o.points[p].x;
        out.push_back(q);
      }
    }
  }
  return out;
}

namespace {

// The header of a run's CSV file ("" fields when it cannot be read).
std::vector<std::string> csv_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!in || !std::getline(in, line)) return {};
  return csv_fields(csv_trim(line));
}

// Columns x and y of a run's CSV, the rows where both are finite, ordered by increasing x. Empty and
// `why` set when the file or a column is missing or x is not monotonic.
std::vector<std::pair<double, double>> run_curve(const std::string& path, const std::string& xc, const std::string& yc,
                                                 std::string& why) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    why = "the run wrote no " + fs::path(path).filename().string();
    return {};
  }
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> h = csv_fields(csv_trim(line));
  const auto ix = std::find(h.begin(), h.end(), xc), iy = std::find(h.begin(), h.end(), yc);
  if (ix == h.end() || iy == h.end()) {
    why = fs::path(path).filename().string() + " has no column `" + (ix == h.end() ? xc : yc) + "`";
    return {};
  }
  const std::size_t kx = ix - h.begin(), ky = iy - h.begin();
  std::vector<std::pair<double, double>> xy;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = csv_fields(csv_trim(line));
    double x, y;
    if (f.size() != h.size() || !parse_number(f[kx], x) || !parse_number(f[ky], y)) continue;
    if (std::isfinite(x) && std::isfinite(y)) xy.push_back({x, y});
  }
  if (xy.size() >= 2 && xy.front().first > xy.back().first) std::reverse(xy.begin(), xy.end());
  for (std::size_t i = 1; i < xy.size(); ++i)
    if (xy[i].first < xy[i - 1].first) {
      why = "`" + xc + "` of " + fs::path(path).filename().string() +
            " is not monotonic (a curve is compared at x values it passes once)";
      return {};
    }
  if (xy.empty()) why = fs::path(path).filename().string() + " has no row with finite `" + xc + "` and `" + yc + "`";
  return xy;
}

}  // namespace

std::vector<double> simulated_values(const Dataset& ds, const std::string& run_dir,
                                     const std::map<std::string, double>& metrics, std::vector<std::string>& why) {
  std::vector<double> out;
  for (const Observable& o : ds.observables) {
    if (!o.is_curve()) {
      auto it = metrics.find(o.metric);
      const bool ok = it != metrics.end() && std::isfinite(it->second);
      if (!ok) why.push_back(ds.name + "/" + o.name + ": the run's summary.json has no finite `" + o.metric + "`");
      out.push_back(ok ? it->second : kNaN);
      continue;
    }
    std::string w;
    const auto xy = run_curve((fs::path(run_dir) / o.file).string(), o.x_column, o.y_column, w);
    for (const CurvePoint& p : o.points) {
      double v = kNaN;
      if (!xy.empty() && p.x >= xy.front().first && p.x <= xy.back().first) {
        auto hi = std::lower_bound(xy.begin(), xy.end(), p.x, [](const auto& a, double x) { return a.first < x; });
        if (hi->first == p.x || hi == xy.begin()) v = hi->second;
        else {
          const auto lo = hi - 1;
          v = lo->second + (hi->second - lo->second) * (p.x - lo->first) / (hi->first - lo->first);
        }
      } else if (w.empty()) {
        w = o.x_column + " = " + num(p.x) + " is outside the run's range [" + num(xy.front().first) + ", " +
            num(xy.back().first) + "]";
      }
      out.push_back(v);
    }
    if (!w.empty()) why.push_back(ds.name + "/" + o.name + ": " + w);
  }
  return out;
}

std::vector<CaseProblem> check_run_outputs(const Dataset& ds, const std::string& run_dir,
                                           const std::map<std::string, double>& metrics) {
  std::vector<CaseProblem> problems;
  std::vector<std::string> have;
  for (const auto& [k, v] : metrics) have.push_back(k);
  for (const std::string& name : ds.deferred)
    for (std::size_t k = 0; k < ds.observables.size(); ++k) {
      const Observable& o = ds.observables[k];
      const std::string at = item_path("observables", k);
      if (!o.is_curve() && name == "metric " + o.metric && !metrics.count(o.metric))
        problems.push_back({ds.file, o.line, 0, at + ".metric",
                            "unknown metric `" + o.metric + "`: the first completed run (" + run_dir +
                                ") does not give it" + did_you_mean(o.metric, have) + " (it gives " +
                                name_list(have) + ")"});
      if (o.is_curve())
        for (const std::string& col : {o.x_column, o.y_column}) {
          if (name != o.file + ":" + col) continue;
          const std::vector<std::string> h = csv_header((fs::path(run_dir) / o.file).string());
          if (h.empty())
            problems.push_back({ds.file, o.line, 0, at + ".curve.file",
                                "the first completed run (" + run_dir + ") wrote no `" + o.file + "`"});
          else if (std::find(h.begin(), h.end(), col) == h.end())
            problems.push_back({ds.file, o.line, 0, at + ".curve",
                                "`" + o.file + "` of the first completed run has no column `" + col + "`" +
                                    did_you_mean(col, h) + " (its columns: " + name_list(h, 20) + ")"});
        }
    }
  return problems;
}

}  // namespace tiledem
