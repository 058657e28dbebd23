#include "plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "atomic_file.h"
#include "csv_writer.h"
#include "schema.h"

extern char** environ;

namespace tiledem {

namespace {

namespace fs = std::filesystem;

// Output of a program run without a shell.
struct RunResult {
  int spawn_error = 0;  // errno of the start (ENOENT: not found); 0: it ran
  int exit_code = -1;   // exit status, or -1 when killed by a signal
  std::string output;   // stdout and stderr together
};

RunResult run_program(const std::vector<std::string>& args) {
  RunResult r;
  // Capture stdout and stderr in an unlinked temporary file
  char name[] = "/tmp/tiledem-plot-XXXXXX";
  int fd = ::mkstemp(name);
  if (fd < 0) {
    r.spawn_error = errno;
    return r;
  }
  ::unlink(name);

  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  int err = ::posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    r.spawn_error = err;
    ::close(fd);
    return r;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;

  // Read back what it printed
  ::lseek(fd, 0, SEEK_SET);
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) r.output.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return r;
}

std::string not_found_message(const std::string& gnuplot, int err) {
  return "cannot run '" + gnuplot + "' (" + std::strerror(err) +
         "): plots need gnuplot; on Debian install it with `apt-get install gnuplot-nox`";
}

// Temporary files next to the PNG, removed whatever happens.
struct TempFiles {
  std::vector<std::string> paths;
  ~TempFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
  std::string make(const std::string& base, const std::string& suffix) {
    paths.push_back(base + ".tmp." + std::to_string(::getpid()) + suffix);
    return paths.back();
  }
};

// The terminal lines: pngcairo when gnuplot has it, else the libgd png terminal.
std::string terminal_lines(const PlotOptions& o, const std::string& png) {
  std::ostringstream s;
  s << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
    << "  set terminal pngcairo noenhanced size " << o.width_px << "," << o.height_px << " font 'sans,11'\n"
    << "} else {\n"
    << "  set terminal png noenhanced size " << o.width_px << "," << o.height_px << "\n"
    << "}\n"
    << "set output " << gnuplot_quote(png) << "\n";
  return s.str();
}

bool is_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return in.gcount() == 8 && std::memcmp(sig, png, 8) == 0;
}

// Run gnuplot on `script`, which writes `temp_png`; publish it as `png_path`.
void render(const std::string& script, const std::string& temp_png, const std::string& png_path,
            const PlotOptions& options, TempFiles& temps) {
  const std::string script_path = temps.make(png_path, ".gp");
  write_file_atomic(script_path, script);
  RunResult r = run_program({options.gnuplot, script_path});
  if (r.spawn_error) throw PlotError(not_found_message(options.gnuplot, r.spawn_error));
  if (r.exit_code != 0 || !is_png(temp_png))
    throw PlotError("gnuplot failed on the plot '" + png_path + "' (exit " + std::to_string(r.exit_code) +
                    "):\n" + r.output);
  if (std::rename(temp_png.c_str(), png_path.c_str()) != 0) {
    int err = errno;
    throw OutputError("cannot rename '" + temp_png + "' to '" + png_path + "': " + std::strerror(err));
  }
}

// Shortest exact text of a number, independent of the C locale (gnuplot wants a '.' decimal point).
std::string fmt(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::string gnuplot_quote(const std::string& s) {
  std::string r = "'";
  for (char c : s) {
    if (c == '\'') r += "''";
    else if (c == '\n') r += ' ';
    else r += c;
  }
  return r + "'";
}

std::string label_from_column(const std::string& column) {
  std::string base = strip_unit_suffix(column), unit = unit_of_key(column);
  std::replace(base.begin(), base.end(), '_', ' ');
  return unit.empty() ? base : base + " (" + unit + ")";
}

void plot_with_script(const std::string& png_path, const PlotOptions& options,
                      const std::function<std::string(const std::string&, const std::function<std::string(const std::string&)>&)>& script) {
  TempFiles temps;
  const std::string temp_png = temps.make(png_path, ".png");
  const std::string text = script(temp_png, [&](const std::string& suffix) { return temps.make(png_path, suffix); });
  render(text, temp_png, png_path, options, temps);
}

bool gnuplot_available(const std::string& gnuplot, std::string* version) {
  RunResult r = run_program({gnuplot, "--version"});
  if (r.spawn_error || r.exit_code != 0) return false;
  if (version) {
    *version = r.output;
    while (!version->empty() && (version->back() == '\n' || version->back() == '\r')) version->pop_back();
  }
  return true;
}

std::string line_plot_script(const LinePlot& plot, std::size_t x_index, const std::vector<std::size_t>& y_indices,
                             const std::string& png_path, const PlotOptions& options,
                             const std::vector<std::array<std::size_t, 2>>& band_indices,
                             const std::vector<std::array<std::size_t, 2>>& error_bar_indices) {
  std::ostringstream s;
  s << terminal_lines(options, png_path) << "set datafile separator ','\n"
    << "set grid\nset key " << (plot.key_position.empty() ? std::string("top right") : plot.key_position) << "\n";
  if (!plot.title.empty()) s << "set title " << gnuplot_quote(plot.title) << "\n";

  // Labels: given, or from the column names (one y column: its name; several: their common unit)
  std::string xl = plot.x_label.empty() ? label_from_column(plot.x_column) : plot.x_label;
  std::string yl = plot.y_label;
  if (yl.empty() && plot.y_columns.size() == 1) yl = label_from_column(plot.y_columns[0]);
  if (yl.empty() && !plot.y_columns.empty()) {
    std::string u = unit_of_key(plot.y_columns[0]);
    bool same = std::all_of(plot.y_columns.begin(), plot.y_columns.end(),
                            [&](const std::string& c) { return unit_of_key(c) == u; });
    if (same && !u.empty()) yl = "(" + u + ")";
  }
  s << "set xlabel " << gnuplot_quote(xl) << "\nset ylabel " << gnuplot_quote(yl) << "\n";
  if (plot.log_x) s << "set logscale x\n";
  if (plot.log_y) s << "set logscale y\n";

  auto title = [&](const std::string& column) {
    for (const auto& [c, t] : plot.titles)
      if (c == column) return t.empty() ? std::string("notitle") : "title " + gnuplot_quote(t);
    return "title " + gnuplot_quote(label_from_column(column));
  };
  auto color = [&](const std::string& column) {
    for (const auto& [c, col] : plot.colors)
      if (c == column) return " lc rgb " + gnuplot_quote(col);
    return std::string();
  };
  auto has = [](const std::vector<std::string>& v, const std::string& c) { return std::count(v.begin(), v.end(), c) > 0; };
  // Bands first (under the rest), then the columns, then the error bars
  std::vector<std::string> items;
  const std::string xs = std::to_string(x_index);
  for (std::size_t k = 0; k < plot.bands.size() && k < band_indices.size(); ++k)
    items.push_back("using " + xs + ":" + std::to_string(band_indices[k][0]) + ":" + std::to_string(band_indices[k][1]) +
                    " skip 1 with filledcurves fs transparent solid 0.25 noborder lc rgb " +
                    gnuplot_quote(plot.bands[k].color) + " " + title(plot.bands[k].low));
  for (std::size_t k = 0; k < y_indices.size(); ++k)
    items.push_back("using " + xs + ":" + std::to_string(y_indices[k]) + " skip 1 with " +
                    (has(plot.point_columns, plot.y_columns[k])    ? std::string("points pt 7 ps 1.5")
                     : has(plot.dashed_columns, plot.y_columns[k]) ? std::string("lines lw 2 dt 2")
                                                                   : std::string("lines lw 2")) +
                    color(plot.y_columns[k]) + " " + title(plot.y_columns[k]));
  for (std::size_t k = 0; k < plot.error_bars.size() && k < error_bar_indices.size(); ++k) {
    const LinePlot::ErrorBars& e = plot.error_bars[k];
    items.push_back("using " + xs + ":" + std::to_string(error_bar_indices[k][0]) + ":" +
                    std::to_string(error_bar_indices[k][1]) + " skip 1 with " +
                    (e.horizontal ? "xerrorbars" : "yerrorbars") + " pt 5 ps 1.2 lw 2 lc rgb " + gnuplot_quote(e.color) +
                    " " + title(e.y));
  }
  s << "plot ";
  for (std::size_t k = 0; k < items.size(); ++k)
    s << (k ? ", \\\n     " : "") << (k ? "''" : gnuplot_quote(plot.csv_path)) << " " << items[k];
  s << "\nset output\n";
  return s.str();
}

void plot_csv_columns(const LinePlot& plot, const std::string& png_path, const PlotOptions& options) {
  // Resolve the columns by name (clear errors before gnuplot runs)
  if (plot.y_columns.empty()) throw PlotError("plot '" + png_path + "': no y columns");
  CsvTable t = read_csv(plot.csv_path);
  std::size_t xi;
  std::vector<std::size_t> yi;
  std::vector<std::array<std::size_t, 2>> bi, ei;
  try {
    xi = t.column(plot.x_column) + 1;
    for (const std::string& c : plot.y_columns) yi.push_back(t.column(c) + 1);
    for (const LinePlot::Band& b : plot.bands) bi.push_back({t.column(b.low) + 1, t.column(b.high) + 1});
    for (const LinePlot::ErrorBars& e : plot.error_bars) ei.push_back({t.column(e.y) + 1, t.column(e.error) + 1});
  } catch (const OutputError& e) {
    throw PlotError("plot '" + png_path + "' of '" + plot.csv_path + "': " + e.what());
  }
  if (t.rows.empty()) throw PlotError("plot '" + png_path + "': '" + plot.csv_path + "' has no data rows");

  TempFiles temps;
  const std::string temp_png = temps.make(png_path, ".png");
  render(line_plot_script(plot, xi, yi, temp_png, options, bi, ei), temp_png, png_path, options, temps);
}

void plot_heat_map(const HeatMap& map, const std::string& png_path, const PlotOptions& options) {
  // Check the grid
  if (map.nx <= 0 || map.ny <= 0 || map.values.size() != static_cast<std::size_t>(map.nx) * static_cast<std::size_t>(map.ny))
    throw PlotError("heat map '" + png_path + "': " + std::to_string(map.values.size()) + " values for a " +
                    std::to_string(map.nx) + " x " + std::to_string(map.ny) + " grid");
  if (!(map.x_max > map.x_min) || !(map.y_max > map.y_min))
    throw PlotError("heat map '" + png_path + "': empty extent");
  double lo = INFINITY, hi = -INFINITY;
  for (double v : map.values)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(lo <= hi)) throw PlotError("heat map '" + png_path + "': no finite values");
  if (lo == hi) {
    double pad = std::abs(lo) > 0 ? 0.01 * std::abs(lo) : 1.0;
    lo -= pad, hi += pad;
  }

  // Data. A grid of at least 2 x 2 cells is drawn `with image`: one pixel block per cell, edge to
  // edge, so no seams (filled rectangles, anti-aliased at their borders, left faint lines between
  // cells); a cell without a value is NaN, drawn as background. A single row or column (which
  // gnuplot's image style cannot factor into a grid) is drawn as filled rectangles.
  TempFiles temps;
  const std::string data = temps.make(png_path, ".dat");
  const double dx = (map.x_max - map.x_min) / map.nx, dy = (map.y_max - map.y_min) / map.ny;
  const bool image = map.nx >= 2 && map.ny >= 2;
  std::string text;
  for (int iy = 0; iy < map.ny; ++iy)
    for (int ix = 0; ix < map.nx; ++ix) {
      double v = map.values[static_cast<std::size_t>(iy) * map.nx + ix];
      const std::string xy = fmt(map.x_min + (ix + 0.5) * dx) + " " + fmt(map.y_min + (iy + 0.5) * dy);
      if (image)
        text += xy + " " + (std::isfinite(v) ? fmt(v) : std::string("NaN")) + "\n";
      else if (std::isfinite(v))
        text += xy + " " + fmt(0.5 * dx) + " " + fmt(0.5 * dy) + " " + fmt(v) + "\n";
    }
  write_file_atomic(data, text);

  // Coloured by value (viridis-like palette), equal axis scales
  const std::string temp_png = temps.make(png_path, ".png");
  std::ostringstream s;
  s << terminal_lines(options, temp_png);
  if (!map.title.empty()) s << "set title " << gnuplot_quote(map.title) << "\n";
  s << "set xlabel " << gnuplot_quote(map.x_label) << "\nset ylabel " << gnuplot_quote(map.y_label) << "\n"
    << "set cblabel " << gnuplot_quote(map.value_label) << "\n"
    << "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n"
    << "set size ratio -1\nunset key\n"
    << "set xrange [" << fmt(map.x_min - map.pad) << ":" << fmt(map.x_max + map.pad) << "]\n"
    << "set yrange [" << fmt(map.y_min - map.pad) << ":" << fmt(map.y_max + map.pad) << "]\n"
    << "set cbrange [" << fmt(lo) << ":" << fmt(hi) << "]\n";
  for (std::size_t k = 0; k < map.outlines.size(); ++k) {
    const auto& r = map.outlines[k];
    s << "set object " << k + 1 << " rect from " << fmt(r[0]) << "," << fmt(r[1]) << " to " << fmt(r[2]) << ","
      << fmt(r[3]) << " front fillstyle empty border lc rgb 'black' lw 2\n";
  }
  for (std::size_t k = 0; k < map.lines.size(); ++k) {
    const HeatMap::Line& l = map.lines[k];
    s << "set arrow " << k + 1 << " from " << fmt(l.x0) << "," << fmt(l.y0) << " to " << fmt(l.x1) << "," << fmt(l.y1)
      << " nohead front lc rgb " << gnuplot_quote(l.color) << " lw 2" << (l.dashed ? " dt 2" : "") << "\n";
  }
  if (image)
    s << "plot " << gnuplot_quote(data) << " using 1:2:3 with image\n";
  else
    s << "plot " << gnuplot_quote(data) << " using 1:2:3:4:5 with boxxyerror fill solid 1.0 noborder lc palette\n";
  s << "set output\n";
  render(s.str(), temp_png, png_path, options, temps);
}

}  // namespace tiledem
