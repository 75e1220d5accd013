/// @file
/// `skyarm sweep`: runs the realtime distributed loop (a launch file, deploy/launch/demo.yaml by
/// default) once per injected delay on one link, with and/or without the controller's latency
/// compensation, and writes
///     <out>/sweep.csv, <out>/sweep.md    one row per run (tools/skyarm/sweep.h has the columns'
///                                         meaning, the links and the budget rule)
///     <out>/sweep.png                    residual error and settling time against the delay
///                                         (tools/plot/plot_sweep.py)
///     <out>/latency_budget.yaml          monitor config fragment: the largest delay at which
///                                         every promise held
///     <out>/runs/<link>-<d>ms-comp-<off|on>/  each run's logger outputs, monitor report, the
///                                         generated controller.yaml / scenario.yaml, launch.log
/// and prints progress, the table and the budget.
///
/// Each run: the launch file is loaded with --set/--domain and out = the run's folder; the
/// link's processes get `--netem delay=<d>ms`; every controller process gets a generated copy
/// of its --config with compensation.enabled set for the run; --duration rewrites the scenario
/// (a copy, passed to every process). The monitor (components/monitor) is used through its
/// report only: if the launch file has a `monitor` process its --report is used (or added);
/// if it has none and the `monitor` executable is built, the sweep adds one (the controller's
/// common flags, <config_dir>/monitor.yaml, --report). The launcher runs in a child process
/// whose output goes to the run's launch.log (the terminal shows the sweep's progress only).
///
/// SIGINT/SIGTERM: the running launch is stopped (the signal is forwarded to it), the tables
/// are written with the finished runs, exit 130.
///
/// Exit codes: 0 (a broken promise is a finding), 2 bad flags or launch file, 1 runtime failure
/// (cannot write, plot failed). A run that fails (exit 1: a process died, the loop never closed)
/// is a row with its exit code and the reason, not a failure of the sweep.

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"
#include "common/config/config_file.h"
#include "common/config/scenario_loader.h"
#include "common/sim/plots.h"
#include "tools/skyarm/commands.h"
#include "tools/skyarm/launch_file.h"
#include "tools/skyarm/launcher.h"
#include "tools/skyarm/sweep.h"

namespace skyarm::tools {

namespace {

namespace fs = std::filesystem;

/// The source tree, from the plot script's compiled-in path (tools/plot/plot_run.py).
fs::path source_dir() { return fs::path(sim::plot_run_script()).parent_path().parent_path().parent_path(); }
constexpr const char* kPython = sim::kPlotPython;

struct SweepOptions {
  std::string launch_file;
  std::string out_dir = "sweep-out";
  std::string link = "roundtrip";
  std::string delays = "0,1,2,5,10,20,50,100";
  std::string compensation = "off";
  std::optional<double> duration;
  std::string scenario;  ///< --scenario: every process's scenario (default: the launch file's)
  std::vector<std::string> sets;
  int domain = 0;
  bool no_plot = false;
  bool no_run = false;  ///< --no-run: rebuild the tables from <out>/runs (an earlier sweep)
  double timeout_margin = 120.0;
};

/// SIGINT/SIGTERM/SIGHUP during a run: forwarded to the launcher child (which stops its
/// processes), then the sweep writes what it has and exits 130.
volatile sig_atomic_t g_child = 0;
volatile sig_atomic_t g_stop = 0;
extern "C" void forward_signal(int sig) {
  g_stop = 1;
  if (g_child > 0) ::kill(static_cast<pid_t>(g_child), sig == SIGHUP ? SIGTERM : sig);
}

std::string own_bin_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  buf[n] = '\0';
  return fs::path(buf).parent_path().string();
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string utc_now() {
  char buf[64];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

/// Index of the value after `flag` in args, or -1.
int arg_value_index(const std::vector<std::string>& args, const std::string& flag) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == flag) return static_cast<int>(i + 1);
  }
  return -1;
}

LaunchProcess* find_process(LaunchSpec& spec, const std::string& name) {
  for (LaunchProcess& p : spec.processes) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

/// One run's launch spec (see the file comment). Throws ConfigError on a launch file that
/// lacks what the sweep needs.
LaunchSpec prepare_run(const SweepOptions& opt, const LaunchVariables& base_vars, sweep::Link link,
                       double delay_ms, bool compensation, const std::string& run_dir,
                       std::string* monitor_report) {
  LaunchVariables vars = base_vars;
  vars["out"] = run_dir;
  LaunchSpec spec = load_launch_file(opt.launch_file, vars);

  for (const std::string& name : sweep::netem_processes(link)) {
    LaunchProcess* p = find_process(spec, name);
    if (p == nullptr) {
      throw config::ConfigError(opt.launch_file, "processes",
                                "no process named '" + name + "' (--link " + sweep::to_string(link) +
                                    " puts the delay on it)");
    }
    p->args.push_back("--netem");
    p->args.push_back(sweep::netem_spec(delay_ms));
  }

  // Scenario (rewritten for --scenario / --duration).
  if (opt.duration || !opt.scenario.empty()) {
    std::string scenario_path = opt.scenario;
    for (const LaunchProcess& p : spec.processes) {
      const int i = arg_value_index(p.args, "--scenario");
      if (i >= 0 && scenario_path.empty()) {
        scenario_path = p.args[static_cast<std::size_t>(i)];
        break;
      }
    }
    if (scenario_path.empty()) {
      throw config::ConfigError(opt.launch_file, "processes", "no process has --scenario (needed for --duration)");
    }
    sim::Scenario scenario = config::load_scenario(scenario_path);
    if (opt.duration) scenario.duration = *opt.duration;
    try {
      scenario.validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--duration: ") + e.what());
    }
    const std::string path = run_dir + "/sweep_scenario.yaml";
    write_text(path, config::emit_scenario_yaml(scenario));
    for (LaunchProcess& p : spec.processes) {
      const int i = arg_value_index(p.args, "--scenario");
      if (i >= 0) p.args[static_cast<std::size_t>(i)] = path;
    }
  }

  // Controllers: a copy of their --config with compensation.enabled for this run.
  std::string controller_config;
  const LaunchProcess* controller = nullptr;
  for (LaunchProcess& p : spec.processes) {
    if (fs::path(p.executable).filename() != "controller") continue;
    const int i = arg_value_index(p.args, "--config");
    if (i < 0) {
      throw config::ConfigError(opt.launch_file, "processes." + p.name + ".args",
                                "the controller has no --config (the sweep sets compensation.enabled in a copy)");
    }
    const std::string original = p.args[static_cast<std::size_t>(i)];
    YAML::Node root = config::load_yaml_file(original, "controller configuration");
    root["compensation"]["enabled"] = compensation;
    YAML::Emitter emitter;
    emitter << root;
    const std::string path = run_dir + "/" + p.name + ".yaml";
    write_text(path, std::string("# generated by skyarm sweep from ") + original + "\n" + emitter.c_str() + "\n");
    p.args[static_cast<std::size_t>(i)] = path;
    if (controller == nullptr) {
      controller = &p;
      controller_config = original;
    }
  }
  if (controller == nullptr) {
    throw config::ConfigError(opt.launch_file, "processes", "no controller process (executable 'controller')");
  }

  // Monitor, through its report only.
  monitor_report->clear();
  LaunchProcess* monitor = find_process(spec, "monitor");
  if (monitor != nullptr) {
    const int i = arg_value_index(monitor->args, "--report");
    if (i >= 0) {
      *monitor_report = monitor->args[static_cast<std::size_t>(i)];
    } else {
      *monitor_report = run_dir + "/monitor.json";
      monitor->args.push_back("--report");
      monitor->args.push_back(*monitor_report);
    }
  } else {
    const fs::path exe = fs::path(base_vars.at("bin")) / "monitor";
    const fs::path config = fs::path(controller_config).parent_path() / "monitor.yaml";
    if (::access(exe.c_str(), X_OK) == 0 && fs::exists(config)) {
      LaunchProcess m;
      m.name = "monitor";
      m.executable = exe.string();
      for (const char* flag : {"--mode", "--domain", "--scenario", "--profiles", "--participant-profile",
                               "--startup-timeout", "--log-level"}) {
        const int i = arg_value_index(controller->args, flag);
        if (i >= 0) {
          m.args.push_back(flag);
          m.args.push_back(controller->args[static_cast<std::size_t>(i)]);
        }
      }
      m.args.push_back("--config");
      m.args.push_back(config.string());
      *monitor_report = run_dir + "/monitor.json";
      m.args.push_back("--report");
      m.args.push_back(*monitor_report);
      // Readers first: right after the first process (the logger in demo.yaml).
      spec.processes.insert(spec.processes.begin() + (spec.processes.empty() ? 0 : 1), m);
    }
  }
  return spec;
}

/// The launcher in a child process (its output to `log_path`); returns its exit code.
/// Progress on the terminal while it runs.
int run_in_child(const LaunchSpec& spec, const LauncherOptions& options, const std::string& log_path,
                 const std::string& label) {
  std::cout.flush();
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) ::_exit(1);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);
    int rc = 1;
    try {
      rc = run_launch(spec, options);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[sweep] launch failed: %s\n", e.what());
    }
    std::fflush(stdout);
    std::fflush(stderr);
    ::_exit(rc);
  }
  g_child = pid;
  const bool tty = ::isatty(STDOUT_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  long last_print = -1;
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    const long elapsed = static_cast<long>(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (elapsed != last_print && (tty || elapsed % 10 == 0)) {
      if (tty) {
        std::printf("\r  %s: running %ld s ", label.c_str(), elapsed);
      } else {
        std::printf("  %s: running %ld s\n", label.c_str(), elapsed);
      }
      std::fflush(stdout);
      last_print = elapsed;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  g_child = 0;
  if (tty) std::printf("\r");
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// A short reason from a failed run's log: the launcher's failure line, else the first error.
std::string failure_reason(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line, launch_line, error_line;
  while (std::getline(in, line)) {
    if (launch_line.empty() && line.rfind("[launch]", 0) == 0 &&
        (line.find("died") != std::string::npos || line.find("exited") != std::string::npos ||
         line.find("fail") != std::string::npos)) {
      launch_line = line;
    }
    if (error_line.empty() && line.rfind("[launch] started", 0) != 0 &&
        (line.find("[error]") != std::string::npos || line.find("[critical]") != std::string::npos)) {
      error_line = line;
    }
  }
  std::string r = !error_line.empty() ? error_line : launch_line;
  if (r.size() > 240) r = r.substr(0, 240) + "...";
  return r;
}

/// Plant command rejections for staleness (its exit summary), e.g. "plant rejected 1234 stale commands".
std::string plant_stale_note(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("[plant]") == std::string::npos) continue;
    const std::size_t p = line.find("stale ");
    if (p == std::string::npos || line.find("rejected") == std::string::npos) continue;
    const long long n = std::atoll(line.c_str() + p + 6);
    if (n > 0) return "plant rejected " + std::to_string(n) + " stale commands (stale.hold_after)";
  }
  return {};
}

/// Lines saying the plant's state was non-finite (the consumers reject such samples): the loop
/// diverged. The logger then records only up to the divergence and cannot evaluate Tc2 + Tc3.
long long nonfinite_state_lines(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line;
  long long n = 0;
  while (std::getline(in, line)) {
    if (line.find("PlantState.") != std::string::npos && line.find("is not finite") != std::string::npos) ++n;
  }
  return n;
}

void plot(const std::string& out_dir, const std::string& title) {
  const fs::path script = source_dir() / "tools/plot/plot_sweep.py";
  if (!fs::exists(kPython)) throw std::runtime_error(std::string("the plot needs ") + kPython + " with matplotlib; use --no-plot");
  if (!fs::exists(script)) throw std::runtime_error("plot script not found: " + script.string() + " (use --no-plot)");
  std::vector<std::string> args{kPython, script.string(), "--csv", out_dir + "/sweep.csv",
                                "--out", out_dir + "/sweep.png", "--title", title};
  if (sim::run_process(args) != 0) {
    throw std::runtime_error("plotting failed (" + script.string() + "); sweep.csv and sweep.md are written");
  }
}

int run_sweep(const SweepOptions& opt) {
  // Flags first: every bad one is exit 2 before anything runs.
  const sweep::Link link = sweep::parse_link(opt.link);
  const std::vector<double> delays = sweep::parse_delays(opt.delays);
  const std::vector<bool> comps = sweep::compensation_runs(sweep::parse_compensation(opt.compensation));
  sweep::check_duration(opt.duration);
  if (opt.domain < 0 || opt.domain > 232) {
    throw std::invalid_argument("--domain " + std::to_string(opt.domain) + ": must be in [0, 232]");
  }
  LaunchVariables vars;
  vars["bin"] = own_bin_dir();
  vars["domain"] = std::to_string(opt.domain);
  for (const std::string& kv : opt.sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw config::ConfigError("(command line)", "--set", "expected KEY=VALUE, got '" + kv + "'");
    }
    const std::string key = kv.substr(0, eq);
    if (key == "bin" || key == "launch_dir" || key == "domain" || key == "out") {
      throw config::ConfigError("(command line)", "--set " + key, "built in; the sweep sets it");
    }
    vars[key] = kv.substr(eq + 1);
  }
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + opt.out_dir + ": " + ec.message());
  const std::string out_dir = fs::absolute(opt.out_dir).lexically_normal().string();
  // Validate the launch file and what the sweep needs from it once, before the first run.
  if (!opt.no_run) {
    std::string report;
    const std::string probe = out_dir + "/runs/.check";
    fs::create_directories(probe);
    (void)prepare_run(opt, vars, link, delays.front(), comps.front(), probe, &report);
    fs::remove_all(probe);
  }

  for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, forward_signal);
  const std::string load_start = load_average();
  const std::string started = utc_now();
  std::printf("skyarm sweep: %s link, delays %s ms, compensation %s, %zu runs -> %s\n",
              sweep::to_string(link), opt.delays.c_str(), opt.compensation.c_str(), delays.size() * comps.size(),
              out_dir.c_str());
  std::vector<sweep::RunRow> rows;
  auto context = [&](const std::string& load_end) {
    std::ostringstream c;
    c << "Launch file `" << fs::path(opt.launch_file).filename().string() << "`, link `" << sweep::to_string(link)
      << "` (netem `delay=<d>ms` on: ";
    const auto procs = sweep::netem_processes(link);
    for (std::size_t i = 0; i < procs.size(); ++i) c << (i ? ", " : "") << procs[i];
    c << "), scenario " << (opt.scenario.empty() ? std::string("of the launch file") : "`" + opt.scenario + "`")
      << ", duration " << (opt.duration ? std::to_string(*opt.duration) + " s" : std::string("of the scenario"))
      << ". Started " << started << "; load average " << load_start << " at the start";
    if (!load_end.empty()) c << ", " << load_end << " at the end";
    c << " (2-core VM shared with other builds).";
    return c.str();
  };
  auto write_tables = [&](const std::string& load_end) {
    write_text(out_dir + "/sweep.csv", sweep::csv_table(rows, sweep::to_string(link)));
    write_text(out_dir + "/sweep.md", sweep::markdown_table(rows, sweep::to_string(link), context(load_end)));
  };

  std::size_t index = 0;
  for (const bool comp : comps) {
    for (const double d : delays) {
      ++index;
      char name[128];
      std::snprintf(name, sizeof name, "%s-%gms-comp-%s", sweep::to_string(link), d, comp ? "on" : "off");
      const std::string run_dir = out_dir + "/runs/" + name;
      const std::string log_path = run_dir + "/launch.log";
      std::string report = run_dir + "/monitor.json";
      sweep::RunRow row;
      row.delay_ms = d;
      row.compensation = comp;
      const auto t0 = std::chrono::steady_clock::now();
      char label[160];
      std::snprintf(label, sizeof label, "[%zu/%zu] %s %g ms, compensation %s", index, delays.size() * comps.size(),
                    sweep::to_string(link), d, comp ? "on" : "off");
      if (opt.no_run) {
        // An earlier sweep's run: its exit code file, else 0 if the logger wrote its summary.
        std::ifstream code(run_dir + "/exit_code");
        if (!(code >> row.exit_code)) row.exit_code = fs::exists(run_dir + "/summary.json") ? 0 : 1;
        // The monitor report: the sweep's own name, or the launch file's (demo.yaml: monitor_report.json).
        if (!fs::exists(report)) report = run_dir + "/monitor_report.json";
        if (!fs::exists(report)) report.clear();
      } else {
      fs::remove_all(run_dir, ec);
      fs::create_directories(run_dir);
      const LaunchSpec spec = prepare_run(opt, vars, link, d, comp, run_dir, &report);
      std::printf("%s ...\n", label);
      std::fflush(stdout);
      LauncherOptions lo;
      lo.verbose = true;
      double duration = opt.duration.value_or(0.0);
      if (!opt.duration) duration = 60.0;  // the scenario's; the margin below covers it
      lo.duration_s = duration + opt.timeout_margin;  // a safety stop only: the plant ends the run
      row.exit_code = run_in_child(spec, lo, log_path, label);
      write_text(run_dir + "/exit_code", std::to_string(row.exit_code) + "\n");
      }
      sweep::read_run_outputs(run_dir + "/summary.json", report, &row);
      if (const long long bad = nonfinite_state_lines(log_path); bad >= 100) {
        row.residual = INFINITY;
        row.tracking_verdict = "violated";
        row.settling_s.reset();
        row.note = "diverged: the plant's state became non-finite (" + std::to_string(bad) +
                   " samples rejected as such)" + (row.note.empty() ? "" : "; " + row.note);
      }
      if (row.exit_code != 0) {
        const std::string why = failure_reason(log_path);
        if (!why.empty()) row.note = why + (row.note.empty() ? "" : "; " + row.note);
      }
      const std::string stale = plant_stale_note(log_path);
      if (!stale.empty()) row.note += (row.note.empty() ? "" : "; ") + stale;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%s: %s in %.0f s: residual %s, settling %s, tracking %s, observer %s, monitor %s%s%s\n", label,
                  row.exit_code == 0 ? "done" : ("exit " + std::to_string(row.exit_code)).c_str(), wall,
                  !row.residual ? "n/a (run shorter than Tc2+Tc3)"
                  : std::isfinite(*row.residual) ? std::to_string(*row.residual).c_str() : "inf",
                  row.settling_s ? (std::to_string(*row.settling_s) + " s").c_str() : "not settled",
                  row.tracking_verdict.c_str(), row.observer_verdict.c_str(), row.monitor_verdict.c_str(),
                  row.note.empty() ? "" : "; ", row.note.c_str());
      std::fflush(stdout);
      rows.push_back(row);
      write_tables("");  // partial results survive an interrupted sweep
      if (g_stop) {
        std::printf("skyarm sweep: interrupted; %zu run(s) in %s/sweep.csv\n", rows.size(), out_dir.c_str());
        return 130;
      }
    }
  }
  const std::string load_end = load_average();
  write_tables(load_end);
  const auto budget_off = sweep::latency_budget_ms(rows, false);
  const auto budget_on = sweep::latency_budget_ms(rows, true);
  const bool ran_off = comps.front() == false;
  const bool ran_on = comps.back() == true;
  write_text(out_dir + "/latency_budget.yaml",
             sweep::budget_yaml(ran_off ? budget_off : std::nullopt, ran_on ? budget_on : std::nullopt,
                                sweep::to_string(link), context(load_end)));
  std::printf("\n%s", sweep::markdown_table(rows, sweep::to_string(link), context(load_end)).c_str());
  auto say = [](const char* what, const std::optional<double>& b) {
    if (b) {
      std::printf("latency budget (%s): %g ms\n", what, *b);
    } else {
      std::printf("latency budget (%s): none (the promise broke at the smallest delay)\n", what);
    }
  };
  if (ran_off) say("compensation off", budget_off);
  if (ran_on) say("compensation on", budget_on);
  if (!opt.no_plot) plot(out_dir, std::string("SkyArm latency sweep: ") + sweep::to_string(link) + " link");
  std::printf("outputs in %s (sweep.csv, sweep.md%s, latency_budget.yaml)\n", out_dir.c_str(),
              opt.no_plot ? "" : ", sweep.png");
  return 0;
}

}  // namespace

void register_sweep_commands(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<SweepOptions>();
  opt->launch_file = (source_dir() / "deploy/launch/demo.yaml").string();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Run the realtime distributed loop once per injected delay on one link and tabulate settling "
      "time, residual error after Tc2+Tc3, deadline misses and the monitor's verdict; write the "
      "latency budget (tools/skyarm/sweep.h)");
  cmd->add_option("--launch", opt->launch_file, "launch file")->capture_default_str();
  cmd->add_option("--out", opt->out_dir, "output directory")->capture_default_str();
  cmd->add_option("--link", opt->link, "estimate | state | command | roundtrip")->capture_default_str();
  cmd->add_option("--delays", opt->delays, "one-way delays in ms, comma-separated, increasing")->capture_default_str();
  cmd->add_option("--compensation", opt->compensation, "off | on | both (the controller's latency compensation)")
      ->capture_default_str();
  cmd->add_option_function<double>("--duration", [opt](double d) { opt->duration = d; },
                                   "s of simulated time per run (default: the scenario's)");
  cmd->add_option("--scenario", opt->scenario, "scenario YAML for every process (default: the launch file's)");
  cmd->add_option("--set", opt->sets, "KEY=VALUE for ${KEY} in the launch file (repeatable)");
  cmd->add_option("--domain", opt->domain, "DDS domain id")->capture_default_str();
  cmd->add_flag("--no-plot", opt->no_plot, "skip sweep.png");
  cmd->add_flag("--no-run", opt->no_run,
                "rebuild the tables, plot and budget from <out>/runs of an earlier sweep (same flags), running nothing");
  cmd->add_option("--timeout-margin", opt->timeout_margin,
                  "s beyond the run's duration after which a run is stopped (a safety stop)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([opt, exit_code] { *exit_code = run_sweep(*opt); });
}

}  // namespace skyarm::tools
