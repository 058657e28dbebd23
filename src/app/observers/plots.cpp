// Observers `plots` and `wall_forces`: PNG plots drawn from timeseries.csv at the end of a completed
// run (needs gnuplot; a missing gnuplot is a warning). `plots`: kinetic energy and coordination number
// against time. `wall_forces`: the vertical force on every wall against time, and for every servo wall
// its load against its position (the compression curve).
#include <algorithm>
#include <filesystem>

#include "csv_writer.h"
#include "observer.h"
#include "plot.h"
#include "run_context.h"
#include "runner.h"

namespace tiledem {

namespace {

// A plot of columns `ys` against `x` of the CSV at `csv`, linear axes; empty y_label: from the columns
LinePlot line_plot(const std::string& csv, const std::string& x, const std::vector<std::string>& ys, const std::string& title,
                   const std::string& y_label = "") {
  LinePlot lp;
  lp.csv_path = csv;
  lp.x_column = x;
  lp.y_columns = ys;
  lp.title = title;
  lp.y_label = y_label;
  return lp;
}

namespace fs = std::filesystem;

// Draw `lp` into <out>/<name>; a failure is a warning, not an error of the run.
void plot(const RunContext& ctx, RunResult& res, const LinePlot& lp, const std::string& name) {
  const std::string png = (fs::path(ctx.out) / name).string();
  try {
    plot_csv_columns(lp, png);
    res.plots.push_back(png);
  } catch (const std::exception& e) {
    ctx.say(std::string("warning: no plot ") + name + ": " + e.what());
  }
}

// timeseries.csv when it has at least two rows (else null: nothing to draw).
std::unique_ptr<CsvTable> series(const RunContext& ctx, std::string& path) {
  path = (fs::path(ctx.out) / "timeseries.csv").string();
  if (!fs::exists(path)) return nullptr;
  auto t = std::make_unique<CsvTable>(read_csv(path));
  if (t->rows.size() < 2) return nullptr;
  return t;
}

class Plots : public Observer {
 public:
  std::vector<std::string> files() const override { return {"kinetic_energy.png", "coordination.png"}; }
  void finish(RunContext& ctx, RunResult& res) override {
    if (res.status != RunStatus::completed || !ctx.plots) return;
    std::string csv;
    auto t = series(ctx, csv);
    if (!t) return;
    bool ke_positive = false;
    const std::size_t ke = t->column("kinetic_energy_J");
    for (const auto& r : t->rows) ke_positive |= r[ke] > 0;
    LinePlot ke_plot = line_plot(csv, "t_s", {"kinetic_energy_J"}, "kinetic energy of the granules");
    ke_plot.log_y = ke_positive;
    plot(ctx, res, ke_plot, "kinetic_energy.png");
    plot(ctx, res, line_plot(csv, "t_s", {"mean_coordination"}, "mean coordination number (granule contacts per granule)"),
         "coordination.png");
  }
};

class WallForces : public Observer {
 public:
  std::vector<std::string> files() const override { return {"wall_forces.png", "*_compression.png"}; }
  void finish(RunContext& ctx, RunResult& res) override {
    if (res.status != RunStatus::completed || !ctx.plots) return;
    std::string csv;
    auto t = series(ctx, csv);
    if (!t) return;
    std::vector<std::string> fz;
    for (const std::string& c : t->columns)
      if (c.size() > 10 && c.compare(c.size() - 10, 10, "_force_z_N") == 0) fz.push_back(c);
    if (!fz.empty()) plot(ctx, res, line_plot(csv, "t_s", fz, "vertical force on the walls", "force z (N)"), "wall_forces.png");
    // Servo walls: load against position (the compression curve)
    for (std::size_t w = 0; w < ctx.walls.size(); ++w) {
      const Wall& wall = *ctx.eng.walls()[w];
      if (!wall.motion_has_end()) continue;
      const std::string c = column_safe(wall.name());
      const std::string y = wall.pressure_area() > 0 ? c + "_pressure_Pa" : c + "_force_z_N";
      if (std::find(t->columns.begin(), t->columns.end(), c + "_z_m") == t->columns.end()) continue;
      plot(ctx, res, line_plot(csv, c + "_z_m", {y}, "servo wall '" + wall.name() + "': load against position"),
           c + "_compression.png");
    }
  }
};

}  // namespace

ObserverKind plots_observer() {
  return with_outputs(plain_observer_kind<Plots>(
      "plots", "PNG plots of the kinetic energy and the coordination number against time, at the end."), no_outputs);
}

ObserverKind wall_forces_observer() {
  return with_outputs(plain_observer_kind<WallForces>(
      "wall_forces", "PNG plots of the vertical wall forces against time and of each servo wall's load against its position, at the end."), no_outputs);
}

}  // namespace tiledem
