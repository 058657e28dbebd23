#include "sweep.h"

#include "input_file.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "atomic_file.h"
#include "binary_io.h"
#include "case_file.h"
#include "csv_writer.h"
#include "schema.h"
#include "signal_scope.h"

extern char** environ;

namespace tiledem {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string hex8(std::uint64_t h) {
  char b[16];
  std::snprintf(b, sizeof b, "%08llx", static_cast<unsigned long long>(h & 0xffffffffull));
  return b;
}

}  // namespace

std::vector<std::string> split_values(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  std::vector<char> open;  // brackets not yet closed
  char quote = 0;
  for (char c : text) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      open.push_back(c == '[' ? ']' : '}');
    } else if (c == ']' || c == '}') {
      if (open.empty() || open.back() != c) throw std::invalid_argument(std::string("unbalanced `") + c + "`");
      open.pop_back();
    } else if (c == ',' && open.empty()) {
      out.push_back(trim(cur));
      cur.clear();
      continue;
    }
    cur += c;
  }
  if (quote) throw std::invalid_argument(std::string("unclosed quote `") + quote + "`");
  if (!open.empty()) throw std::invalid_argument(std::string("unclosed `") + (open.back() == ']' ? '[' : '{') + "`");
  out.push_back(trim(cur));
  return out;
}

SweepAxis parse_sweep_axis(const std::string& arg) {
  auto refuse = [&](const std::string& msg) { throw CaseError({{"--set " + arg, 0, 0, "", msg}}); };
  const std::size_t eq = arg.find('=');
  if (!arg.empty() && arg[0] == '~')
    refuse("a removal (`~key.path`) is not a sweep axis: remove the key in the case file the sweep runs");
  if (eq == std::string::npos) refuse("expected key.path=value1,value2,... (e.g. `pairs.0.kn_N_m=250,400`)");
  SweepAxis a;
  a.arg = arg;
  a.key = trim(arg.substr(0, eq));
  if (a.key.empty()) refuse("the key path before `=` is empty");
  try {
    a.values = split_values(arg.substr(eq + 1));
  } catch (const std::invalid_argument& e) {
    refuse(std::string("the value list: ") + e.what());
  }
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (a.values[i].empty())
      refuse("value " + std::to_string(i + 1) + " of " + std::to_string(a.values.size()) + " is empty");
  return a;
}

std::vector<std::vector<std::string>> sweep_product(const std::vector<SweepAxis>& axes) {
  std::vector<std::vector<std::string>> runs = {{}};
  for (const SweepAxis& a : axes) {
    std::vector<std::vector<std::string>> next;
    for (const auto& r : runs)
      for (const std::string& v : a.values) {
        next.push_back(r);
        next.back().push_back(a.key + "=" + v);
      }
    runs = std::move(next);
  }
  return runs;
}

std::vector<std::string> run_folder_names(const std::vector<SweepAxis>& axes,
                                          const std::vector<std::vector<std::string>>& runs) {
  constexpr std::size_t kMax = 96;
  std::vector<std::string> names, full;
  for (const auto& r : runs) {
    std::string name, all;
    for (std::size_t i = 0; i < r.size(); ++i) {
      all += r[i] + "\n";
      if (i < axes.size() && axes[i].values.size() < 2) continue;
      if (!name.empty()) name += ',';
      for (char c : r[i])
        name += std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._-=,+", c) ? c : '_';
    }
    if (name.empty()) name = "run";
    if (name.size() > kMax) name = name.substr(0, kMax - 9) + "~" + hex8(binary::fnv1a64(all));
    names.push_back(name);
    full.push_back(all);
  }
  // Names two runs would share get the hash too
  for (std::size_t i = 0; i < names.size(); ++i) {
    bool shared = false;
    for (std::size_t j = 0; j < names.size(); ++j) shared |= j != i && names[j] == names[i] && full[j] != full[i];
    if (shared) names[i] += "~" + hex8(binary::fnv1a64(full[i]));
  }
  return names;
}

bool read_run_summary(const std::string& dir, SweepRun& run) {
  std::ifstream in(fs::path(dir) / "summary.json", std::ios::binary);
  if (!in) return false;
  try {
    nlohmann::json j = nlohmann::json::parse(in);
    run.status = j.value("status", std::string("unknown"));
    run.message = j.value("message", std::string());
    run.metrics.clear();
    if (j.contains("metrics") && j["metrics"].is_object())
      for (auto it = j["metrics"].begin(); it != j["metrics"].end(); ++it)
        run.metrics[it.key()] = it.value().is_number() ? it.value().get<double>() : NAN;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string error_from_log(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "run.log", std::ios::binary);
  std::string line, error, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t cr = line.rfind('\r');  // a redrawn progress line: its last state
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (line.rfind("tiledem: error: ", 0) == 0) error = line.substr(16);
    else if (!trim(line).empty() && line.rfind("tiledem: ", 0) != 0 && line.find('%') == std::string::npos)
      last = trim(line);
  }
  return error.empty() ? last : error;
}

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::vector<std::string> identical_runs_warnings(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs) {
  std::vector<std::string> out;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    bool found = false;
    for (std::size_t i = 0; i < runs.size() && !found; ++i)
      for (std::size_t j = i + 1; j < runs.size() && !found; ++j) {
        const SweepRun &x = runs[i], &y = runs[j];
        if (x.status != "completed" || y.status != "completed" || x.metrics.empty() || x.metrics != y.metrics) continue;
        if (x.values.size() != axes.size() || y.values.size() != axes.size()) continue;
        bool only_this = x.values[a] != y.values[a];
        for (std::size_t b = 0; b < axes.size() && only_this; ++b)
          if (b != a && x.values[b] != y.values[b]) only_this = false;
        if (!only_this) continue;
        found = true;
        out.push_back("`" + axes[a].key + "` changed nothing: runs " + x.folder + " and " + y.folder +
                      " differ only in it and wrote the same " + std::to_string(x.metrics.size()) +
                      " metrics, bit for bit (does the case use it? e.g. the top-level `seed` is not used by a "
                      "source that sets its own `seed`)");
      }
  }
  return out;
}

std::string sweep_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs) {
  std::set<std::string> keys;
  for (const SweepRun& r : runs)
    for (const auto& [k, v] : r.metrics) keys.insert(k);
  std::string out = "run";
  for (const SweepAxis& a : axes) out += "," + csv_field(a.key);
  out += ",status,error";
  for (const std::string& k : keys) out += "," + csv_field(k);
  out += "\n";
  for (const SweepRun& r : runs) {
    out += csv_field(r.folder);
    for (std::size_t i = 0; i < axes.size(); ++i) out += "," + csv_field(i < r.values.size() ? r.values[i] : "");
    out += "," + csv_field(r.status) + "," + csv_field(r.message);
    for (const std::string& k : keys) {
      auto it = r.metrics.find(k);
      out += ",";
      if (it != r.metrics.end() && std::isfinite(it->second)) out += csv_number(it->second);
    }
    out += "\n";
  }
  return out;
}

// ---- The command ---------------------------------------------------------------------------------

namespace {

volatile sig_atomic_t g_sweep_signals = 0;
extern "C" void on_sweep_signal(int) { g_sweep_signals = g_sweep_signals + 1; }

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void sleep_s(double s) {
  timespec ts{0, static_cast<long>(s * 1e9)};
  nanosleep(&ts, nullptr);
}

const char* status_from_exit(int code) {
  switch (code) {
    case 0: return "completed";
    case 130: return "interrupted";
    default: return "failed";
  }
}

// Start `tiledem run` for one combination; its stdout and stderr to <dir>/run.log. Returns the pid.
pid_t spawn_run(const SweepOptions& opt, const SweepRun& run, const std::string& dir, bool restart) {
  std::vector<std::string> args = {"tiledem", "run", run.case_path.empty() ? opt.case_path : run.case_path};
  for (const std::string& s : run.settings) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), {"--out", dir, "--threads", std::to_string(opt.threads)});
  if (!opt.plots) args.push_back("--no-plots");
  if (restart) args.push_back("--restart");
  if (!opt.sdf_cache_dir.empty()) args.insert(args.end(), {"--sdf-cache", opt.sdf_cache_dir});
  if (!opt.max_memory.empty()) args.insert(args.end(), {"--max-memory", opt.max_memory});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  // The environment with OMP_NUM_THREADS set
  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e)
    if (std::strncmp(*e, "OMP_NUM_THREADS=", 16) != 0) env.emplace_back(*e);
  env.push_back("OMP_NUM_THREADS=" + std::to_string(opt.threads));
  std::vector<char*> envp;
  for (std::string& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  const std::string log = (fs::path(dir) / "run.log").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND | (restart ? 0 : O_TRUNC), 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // Its own process group: a Ctrl-C on the terminal reaches the sweep only, which passes it on once
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&attr, 0);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, opt.exe.c_str(), &fa, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw OutputError("cannot start " + opt.exe + ": " + std::strerror(rc));
  return pid;
}

std::string fmt_time(double s) {
  char b[32];
  if (s < 100) std::snprintf(b, sizeof b, "%.1f s", s);
  else std::snprintf(b, sizeof b, "%.0f s", s);
  return b;
}

}  // namespace

int run_sweep_jobs(const SweepOptions& opt, std::vector<SweepRun>& runs, std::ostream& log) {
  std::vector<std::size_t> todo;
  fs::create_directories(opt.out_dir);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    runs[i].status = "not run";
    const std::string dir = (fs::path(opt.out_dir) / runs[i].folder).string();
    SweepRun before = runs[i];
    if (read_run_summary(dir, before) && before.status == "completed") {
      runs[i] = before;
      runs[i].skipped = true;
    } else {
      todo.push_back(i);
    }
  }
  log << (opt.case_path.empty() ? std::string("runs") : "sweep of " + opt.case_path) << ": " << runs.size() << " run"
      << (runs.size() == 1 ? "" : "s") << " in " << opt.out_dir << " (" << runs.size() - todo.size()
      << " completed before), " << opt.jobs << " at a time on " << opt.threads << " thread"
      << (opt.threads == 1 ? "" : "s") << " each\n";

  // SIGINT/SIGTERM: pass them on to the runs (which checkpoint and stop), start no more
  g_sweep_signals = 0;
  SignalScope signals(on_sweep_signal, 0);

  struct Child {
    pid_t pid;
    std::size_t run;
    double t0;
    bool timed_out = false;  // stopped (SIGINT) for the time limit
  };
  std::vector<Child> running;
  std::size_t next = 0, done = 0;
  int forwarded = 0;
  const std::size_t total = todo.size();
  bool spawn_failed = false;
  while (next < todo.size() || !running.empty()) {
    // Pass each new signal on to the runs
    while (forwarded < g_sweep_signals) {
      ++forwarded;
      for (const Child& c : running) kill(c.pid, SIGINT);
      if (forwarded == 1) log << "interrupted: the running runs write a checkpoint and stop (again to stop them at once)\n";
    }
    // The time limit: SIGINT (the run checkpoints and stops), SIGKILL when it has not stopped 10 s later
    if (opt.timeout_s > 0)
      for (Child& c : running) {
        const double age = now_s() - c.t0;
        if (!c.timed_out && age > opt.timeout_s) {
          c.timed_out = true;
          kill(c.pid, SIGINT);
        } else if (c.timed_out && age > opt.timeout_s + 10) {
          kill(c.pid, SIGKILL);
        }
      }
    // Start runs while there is room
    while (g_sweep_signals == 0 && !spawn_failed && next < todo.size() &&
           static_cast<int>(running.size()) < opt.jobs) {
      SweepRun& r = runs[todo[next]];
      const std::string dir = (fs::path(opt.out_dir) / r.folder).string();
      const bool restart = fs::exists(fs::path(dir) / "checkpoint.state");
      try {
        fs::create_directories(dir);
        pid_t pid = spawn_run(opt, r, dir, restart);
        running.push_back({pid, todo[next], now_s()});
        log << "[" << ++done << "/" << total << "] " << (restart ? "continue " : "start ") << r.folder << "\n";
      } catch (const std::exception& e) {
        r.status = "failed";
        r.message = e.what();
        spawn_failed = true;
        std::cerr << "tiledem: error: " << e.what() << "\n";
      }
      ++next;
    }
    if (running.empty()) break;
    // Reap what has ended
    int st = 0;
    const pid_t pid = waitpid(-1, &st, WNOHANG);
    if (pid <= 0) {
      sleep_s(0.05);
      continue;
    }
    auto it = std::find_if(running.begin(), running.end(), [&](const Child& c) { return c.pid == pid; });
    if (it == running.end()) continue;
    SweepRun& r = runs[it->run];
    const bool timed_out = it->timed_out;
    r.wall_s = now_s() - it->t0;
    r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    running.erase(it);
    const std::string dir = (fs::path(opt.out_dir) / r.folder).string();
    const bool has_summary = read_run_summary(dir, r);
    if (!has_summary || r.status == "running") r.status = status_from_exit(r.exit_code);
    if (r.exit_code != 0 && r.message.empty()) r.message = error_from_log(dir);
    if (!WIFEXITED(st)) r.message = "killed by signal " + std::to_string(WTERMSIG(st)) + (r.message.empty() ? "" : ": " + r.message);
    if (timed_out && r.status != "completed") {
      r.status = "timed out";
      r.message = "stopped after the time limit of " + fmt_time(opt.timeout_s) + (r.message.empty() ? "" : ": " + r.message);
    }
    log << "      " << r.status << " " << r.folder << " in " << fmt_time(r.wall_s)
        << (r.message.empty() ? "" : ": " + r.message) << "\n";
  }
  return g_sweep_signals ? 130 : 0;
}

int run_sweep_command(const SweepOptions& opt, std::ostream& log) {
  // The axes and every combination, checked before anything runs
  std::vector<SweepAxis> axes;
  std::vector<std::string> problems;
  auto note = [&](const std::string& p) {
    if (std::find(problems.begin(), problems.end(), p) == problems.end()) problems.push_back(p);
  };
  for (const std::string& s : opt.sets) {
    try {
      axes.push_back(parse_sweep_axis(s));
    } catch (const CaseError& e) {
      for (const CaseProblem& p : e.problems()) note(p.text());
    }
  }
  if (opt.jobs < 1) note("--jobs must be >= 1");
  if (opt.threads < 1) note("--threads must be >= 1");
  if (opt.out_dir.empty()) note("--out: the sweep needs an output folder");
  if (!opt.max_memory.empty()) {
    try {
      parse_memory_size(opt.max_memory);
    } catch (const std::invalid_argument& e) {
      note(std::string("--max-memory: ") + e.what());
    }
  }
  std::vector<std::vector<std::string>> combos;
  if (problems.empty()) {
    combos = sweep_product(axes);
    for (const auto& c : combos) {
      try {
        load_case(opt.case_path, c);
      } catch (const CaseError& e) {
        for (const CaseProblem& p : e.problems()) note(p.text());
      }
    }
  }
  if (!problems.empty()) {
    for (const std::string& p : problems) std::cerr << p << "\n";
    std::cerr << "tiledem: the sweep has " << problems.size() << " problem" << (problems.size() == 1 ? "" : "s")
              << "; nothing was run\n";
    return 2;
  }

  const std::vector<std::string> names = run_folder_names(axes, combos);
  std::vector<SweepRun> runs(combos.size());
  for (std::size_t i = 0; i < combos.size(); ++i) {
    runs[i].folder = names[i];
    runs[i].settings = combos[i];
    for (const std::string& s : combos[i]) runs[i].values.push_back(s.substr(s.find('=') + 1));
  }
  int jobs_rc = 0;
  try {
    jobs_rc = run_sweep_jobs(opt, runs, log);
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  }

  // sweep.csv and the table
  const std::string csv = (fs::path(opt.out_dir) / "sweep.csv").string();
  try {
    write_file_atomic(csv, sweep_csv(axes, runs));
  } catch (const std::exception& e) {
    std::cerr << "tiledem: error: " << e.what() << "\n";
    return 4;
  }
  std::size_t width = 3;
  for (const SweepRun& r : runs) width = std::max(width, r.folder.size());
  width = std::min<std::size_t>(width, 60);
  log << "\n" << std::string("run") + std::string(width - 3, ' ') << "  status       time     error\n";
  int failed = 0, unfinished = 0;
  for (const SweepRun& r : runs) {
    std::string name = r.folder.size() > width ? r.folder.substr(0, width - 1) + "~" : r.folder;
    char line[64];
    std::snprintf(line, sizeof line, "  %-11s  %-7s  ", r.status.c_str(),
                  r.skipped ? "before" : (r.exit_code < 0 ? "-" : fmt_time(r.wall_s).c_str()));
    log << name << std::string(width - name.size(), ' ') << line << r.message << "\n";
    if (r.status == "failed" || r.status == "timed out") ++failed;
    else if (r.status != "completed") ++unfinished;
  }
  log << "\n" << runs.size() - failed - unfinished << " of " << runs.size() << " completed";
  if (failed) log << ", " << failed << " failed";
  if (unfinished) log << ", " << unfinished << " not finished (run the sweep again to continue them)";
  log << "; results in " << csv << "\n";
  for (const std::string& w : identical_runs_warnings(axes, runs)) log << "tiledem: warning: " << w << "\n";
  if (jobs_rc == 130) return 130;
  if (failed) return 3;
  if (unfinished) return 130;
  return 0;
}

}  // namespace tiledem
