// PNG plots through gnuplot (Debian's gnuplot-nox: the pngcairo terminal, or png when cairo is
// missing). C++ writes a gnuplot script and the data, runs `gnuplot SCRIPT` without a shell, and
// publishes the PNG atomically. Line plots of CSV columns (kinetic energy vs time, punch force vs
// displacement) and heat maps of 2-D arrays (a density map of the filled die).
#pragma once
#include <array>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tiledem {

// Any failure to make a plot: gnuplot missing (the message says so and how to install it), a
// column that is not there, gnuplot's own error output.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlotOptions {
  std::string gnuplot = "gnuplot";  // the executable, looked up on PATH when it has no '/'
  int width_px = 1000, height_px = 700;
};

// A line plot of columns of a CSV file (as CsvWriter writes it: a header of names with unit
// suffixes).
struct LinePlot {
  std::string csv_path;
  std::string x_column;                // e.g. "t_s"
  std::vector<std::string> y_columns;  // e.g. {"kinetic_energy_J"}
  std::string title;
  std::string x_label, y_label;        // empty: from the column names ("kinetic energy (J)")
  bool log_y = false;
  bool log_x = false;
  std::vector<std::string> point_columns;  // those of y_columns drawn as points (the others as lines)
  std::vector<std::string> dashed_columns; // those of y_columns drawn as dashed lines
  // Legend titles of columns (of y_columns, bands and error bars by their first column); default:
  // label_from_column of the column's name. An empty title leaves the element out of the legend.
  std::vector<std::pair<std::string, std::string>> titles;
  // Colours of y_columns (gnuplot colour names or "#rrggbb"); default: gnuplot's sequence.
  std::vector<std::pair<std::string, std::string>> colors;
  std::string key_position = "top right";  // of the legend: "top left", "bottom right", ...
  // A shaded band between two columns (a fit's 1-sigma band, a measured range), drawn under the rest;
  // rows where either is NaN are left out.
  struct Band {
    std::string low, high;
    std::string color = "#1f77b4";
  };
  std::vector<Band> bands;
  // Points with error bars: `y` +- `error` (vertical), or x +- `error` (horizontal) at height `y`.
  struct ErrorBars {
    std::string y, error;
    bool horizontal = false;
    std::string color = "black";
  };
  std::vector<ErrorBars> error_bars;
};

// A heat map of values on a regular 2-D grid: value(ix, iy) = values[iy * nx + ix] for the cell
// centred at (x_min + (ix + 0.5) dx, y_min + (iy + 0.5) dy), dx = (x_max - x_min) / nx. Non-finite
// values are cells without data (drawn blank).
struct HeatMap {
  std::vector<double> values;
  int nx = 0, ny = 0;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // extent, in the units of the labels (m)
  std::string title, x_label = "x (m)", y_label = "y (m)", value_label;
  // Rectangles drawn as black outlines over the map (a cavity's edge), in the units of the extent:
  // {x0, y0, x1, y1}.
  std::vector<std::array<double, 4>> outlines;
  double pad = 0;  // margin drawn around the extent (so that an outline on its edge shows), label units
  // Straight lines drawn over the map (fitted lines, marks), in the units of the extent.
  struct Line {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    std::string color = "red";
    bool dashed = false;
  };
  std::vector<Line> lines;
};

// Draw `plot` to the PNG `png_path`. Throws PlotError (columns missing, gnuplot missing or failing)
// or OutputError (files).
void plot_csv_columns(const LinePlot& plot, const std::string& png_path, const PlotOptions& options = {});

// Draw `map` to the PNG `png_path`, cells as rectangles, equal scales on both axes. Throws
// PlotError or OutputError.
void plot_heat_map(const HeatMap& map, const std::string& png_path, const PlotOptions& options = {});

// A plot drawn by the caller's own gnuplot script: script(temp_png, temp) returns the script, which
// must write the PNG temp_png; temp(suffix) gives the path of a temporary file next to the PNG (for
// data; removed afterwards, whatever happens). The PNG is published as `png_path` atomically. Throws
// PlotError or OutputError as the plots above.
void plot_with_script(const std::string& png_path, const PlotOptions& options,
                      const std::function<std::string(const std::string& temp_png,
                                                      const std::function<std::string(const std::string&)>& temp)>& script);

// Whether `gnuplot` (an executable name or path) runs; its version line in `version` when given.
bool gnuplot_available(const std::string& gnuplot = "gnuplot", std::string* version = nullptr);

// An axis label from a column name: "kinetic_energy_J" -> "kinetic energy (J)", "t_s" -> "t (s)".
std::string label_from_column(const std::string& column);

// A gnuplot single-quoted string literal of `s` (quotes doubled).
std::string gnuplot_quote(const std::string& s);

// The gnuplot script for a line plot: data from `csv_path`, columns 1-based, output `png_path`;
// `band_indices` and `error_bar_indices` the columns of plot.bands ({low, high}) and plot.error_bars
// ({y, error}), in their order.
std::string line_plot_script(const LinePlot& plot, std::size_t x_index, const std::vector<std::size_t>& y_indices,
                             const std::string& png_path, const PlotOptions& options,
                             const std::vector<std::array<std::size_t, 2>>& band_indices = {},
                             const std::vector<std::array<std::size_t, 2>>& error_bar_indices = {});

}  // namespace tiledem
