/// @file
/// The process supervisor behind `skyarm launch` (contract in launcher.h).
///
/// One thread, one poll() loop over a signalfd and every child's stdout/stderr pipe. Signals
/// the launcher handles (INT, TERM, HUP, CHLD) are blocked and read from the signalfd, so no
/// work happens in a signal handler; children get an empty mask and default dispositions back
/// before exec.

#include "tools/skyarm/launcher.h"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config/duration.h"
#include "common/runtime/clock.h"

extern char** environ;

namespace skyarm::tools {
namespace {

constexpr std::size_t kMaxLineBytes = 16 * 1024;
constexpr double kDrainAfterExitS = 2.0;  // pipes held open by strays after every child is gone

double monotonic_s() { return config::to_seconds(runtime::monotonic_ns()); }

/// write() all of `data`, retrying on EINTR; output errors (closed terminal, EPIPE) are
/// dropped: the launch goes on supervising even when nobody reads its output.
void write_all(int fd, const std::string& data) {
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN) {
        pollfd pfd{fd, POLLOUT, 0};
        ::poll(&pfd, 1, 100);
        continue;
      }
      return;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

std::string signal_name(int sig) {
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "was killed by signal " + std::to_string(sig) + " (" + signal_name(sig) + ")" +
           (WCOREDUMP(status) ? ", core dumped" : "");
  }
  return "ended with wait status " + std::to_string(status);
}

struct Stream {
  int fd = -1;
  int out_fd = 1;  // where its lines go
  std::string buffer;
};

struct Child {
  const LaunchProcess* spec = nullptr;
  enum class State { kPending, kRunning, kExited, kSkipped } state = State::kPending;
  pid_t pid = -1;
  Stream out;
  Stream err;
  int wait_status = 0;
  std::string exec_error;  // non-empty: execve failed with this message
  bool got_sigkill = false;
  double kill_at = 0.0;  // monotonic s: SIGKILL if still running once stopping
};

class Supervisor {
 public:
  Supervisor(const LaunchSpec& spec, const LauncherOptions& options)
      : spec_(spec), options_(options) {
    for (const auto& p : spec_.processes) {
      Child child;
      child.spec = &p;
      children_.push_back(std::move(child));
      prefix_width_ = std::max(prefix_width_, p.name.size() + 2);
    }
  }

  ~Supervisor() {
    for (auto& c : children_) {
      close_stream(c, c.out);
      close_stream(c, c.err);
    }
    if (signal_fd_ >= 0) ::close(signal_fd_);
    ::sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
  }

  int run() {
    setup_signals();
    if (::prctl(PR_SET_CHILD_SUBREAPER, 1) != 0) {
      say("warning: PR_SET_CHILD_SUBREAPER failed (" + std::string(std::strerror(errno)) +
          "); orphaned grandchildren cannot be collected");
    }
    start_time_ = monotonic_s();
    if (options_.verbose) {
      say(spec_.name + ": " + std::to_string(children_.size()) + " process(es) from " + spec_.file +
          (options_.duration_s > 0 ? ", for " + format_seconds(options_.duration_s) : ""));
    }
    while (true) {
      const double now = monotonic_s();
      if (phase_ == Phase::kRunning) start_due_children(now);
      if (phase_ == Phase::kRunning && options_.duration_s > 0 &&
          now - start_time_ >= options_.duration_s) {
        begin_stop("duration of " + format_seconds(options_.duration_s) + " elapsed", false);
      }
      if (phase_ == Phase::kRunning && others_deadline_ >= 0 && now >= others_deadline_) stop_lingering();
      if (phase_ == Phase::kStopping && !sigkill_sent_) kill_overdue(now);
      if (all_children_done()) {
        if (drain_deadline_ < 0) {
          drain_deadline_ = now + kDrainAfterExitS;
        } else if (now >= drain_deadline_) {
          break;  // a stray holds a pipe open; it is killed below
        }
        if (!any_stream_open()) break;
      }
      poll_once(next_timeout_ms(monotonic_s()));
    }
    for (auto& c : children_) {
      flush_stream(c, c.out);
      flush_stream(c, c.err);
      close_stream(c, c.out);
      close_stream(c, c.err);
    }
    kill_remaining_descendants();
    if (!failure_.empty()) {
      say("failed: " + failure_);
      return 1;
    }
    if (options_.verbose) say("done: " + stop_reason_);
    return 0;
  }

 private:
  enum class Phase { kRunning, kStopping };

  static std::string format_seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g s", s);
    return buf;
  }

  void say(const std::string& message) { write_all(2, "[launch] " + message + "\n"); }

  void setup_signals() {
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGHUP);
    sigaddset(&mask, SIGCHLD);
    if (::sigprocmask(SIG_BLOCK, &mask, &old_mask_) != 0) {
      throw std::runtime_error(std::string("sigprocmask: ") + std::strerror(errno));
    }
    signal_fd_ = ::signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
    if (signal_fd_ < 0) throw std::runtime_error(std::string("signalfd: ") + std::strerror(errno));
    std::signal(SIGPIPE, SIG_IGN);
  }

  void start_due_children(double now) {
    for (auto& c : children_) {
      if (c.state != Child::State::kPending) continue;
      if (now - start_time_ < c.spec->start_delay_s) continue;
      start(c);
      if (phase_ != Phase::kRunning) return;
    }
  }

  void start(Child& c) {
    const LaunchProcess& p = *c.spec;
    // Everything the child needs is built before fork(): after it, only async-signal-safe calls.
    std::vector<std::string> argv_store;
    argv_store.push_back(p.executable);
    argv_store.insert(argv_store.end(), p.args.begin(), p.args.end());
    std::vector<char*> argv;
    for (auto& a : argv_store) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::vector<std::string> env_store;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry(*e);
      const std::string key = entry.substr(0, entry.find('='));
      const bool overridden = std::any_of(p.env.begin(), p.env.end(),
                                          [&](const auto& kv) { return kv.first == key; });
      if (!overridden) env_store.push_back(entry);
    }
    for (const auto& kv : p.env) env_store.push_back(kv.first + "=" + kv.second);
    // -q: components that honour it (the monitor) print only their verdicts.
    if (!options_.verbose) env_store.push_back("SKYARM_QUIET=1");
    std::vector<char*> envp;
    for (auto& e : env_store) envp.push_back(e.data());
    envp.push_back(nullptr);

    int out_pipe[2];
    int err_pipe[2];
    int exec_pipe[2];
    if (::pipe2(out_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    if (::pipe2(err_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    if (::pipe2(exec_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    const int dev_null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
      const std::string why = std::strerror(errno);
      for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1], exec_pipe[0], exec_pipe[1],
                     dev_null}) {
        if (fd >= 0) ::close(fd);
      }
      c.state = Child::State::kExited;
      c.exec_error = "fork failed: " + why;
      record_unexpected(c, p.name + " could not be started: " + c.exec_error);
      return;
    }
    if (pid == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);  // the launcher died before prctl took effect
      struct sigaction dfl {};
      dfl.sa_handler = SIG_DFL;
      for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGCHLD, SIGPIPE, SIGQUIT}) ::sigaction(sig, &dfl, nullptr);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      if (dev_null >= 0) ::dup2(dev_null, 0);
      ::dup2(out_pipe[1], 1);
      ::dup2(err_pipe[1], 2);
      ::execve(argv[0], argv.data(), envp.data());
      const int err = errno;
      ssize_t ignored = ::write(exec_pipe[1], &err, sizeof err);
      (void)ignored;
      ::_exit(127);
    }
    ::setpgid(pid, pid);  // also here, so the group exists before we might signal it
    ::close(out_pipe[1]);
    ::close(err_pipe[1]);
    ::close(exec_pipe[1]);
    if (dev_null >= 0) ::close(dev_null);
    int exec_errno = 0;
    ssize_t n;
    do {
      n = ::read(exec_pipe[0], &exec_errno, sizeof exec_errno);
    } while (n < 0 && errno == EINTR);
    ::close(exec_pipe[0]);
    c.pid = pid;
    c.state = Child::State::kRunning;
    c.out.fd = out_pipe[0];
    c.out.out_fd = 1;
    c.err.fd = err_pipe[0];
    c.err.out_fd = 2;
    ::fcntl(c.out.fd, F_SETFL, O_NONBLOCK);
    ::fcntl(c.err.fd, F_SETFL, O_NONBLOCK);
    if (n == static_cast<ssize_t>(sizeof exec_errno)) {
      c.exec_error = "cannot execute " + p.executable + ": " + std::strerror(exec_errno);
      return;  // it exits 127; reported when reaped
    }
    if (options_.verbose) {
      std::string cmd = p.executable;
      for (const auto& a : p.args) cmd += " " + a;
      say("started " + p.name + " (pid " + std::to_string(pid) + "): " + cmd);
    }
  }

  bool all_children_done() const {
    for (const auto& c : children_) {
      if (c.state == Child::State::kRunning) return false;
      if (c.state == Child::State::kPending && phase_ == Phase::kRunning) return false;
    }
    return true;
  }

  bool any_stream_open() const {
    for (const auto& c : children_) {
      if (c.out.fd >= 0 || c.err.fd >= 0) return true;
    }
    return false;
  }

  int next_timeout_ms(double now) const {
    double next = std::numeric_limits<double>::infinity();
    if (phase_ == Phase::kRunning) {
      for (const auto& c : children_) {
        if (c.state == Child::State::kPending) {
          next = std::min(next, start_time_ + c.spec->start_delay_s);
        }
      }
      if (options_.duration_s > 0) next = std::min(next, start_time_ + options_.duration_s);
      if (others_deadline_ >= 0) next = std::min(next, others_deadline_);
    } else if (!sigkill_sent_) {
      for (const auto& c : children_) {
        if (c.state == Child::State::kRunning && !c.got_sigkill) next = std::min(next, c.kill_at);
      }
    }
    if (drain_deadline_ >= 0) next = std::min(next, drain_deadline_);
    if (!std::isfinite(next)) return 1000;  // periodic reap as a safety net
    const double ms = std::ceil((next - now) * 1000.0);
    return static_cast<int>(std::clamp(ms, 0.0, 1000.0));
  }

  void poll_once(int timeout_ms) {
    std::vector<pollfd> fds;
    std::vector<std::pair<Child*, Stream*>> owners;
    fds.push_back({signal_fd_, POLLIN, 0});
    owners.emplace_back(nullptr, nullptr);
    for (auto& c : children_) {
      for (Stream* s : {&c.out, &c.err}) {
        if (s->fd >= 0) {
          fds.push_back({s->fd, POLLIN, 0});
          owners.emplace_back(&c, s);
        }
      }
    }
    const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
    if (ready < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    for (std::size_t i = 1; i < fds.size(); ++i) {
      if (fds[i].revents != 0) read_stream(*owners[i].first, *owners[i].second);
    }
    if (fds[0].revents != 0) read_signals();
    reap();  // also without SIGCHLD: signals coalesce, waitpid does not miss anything
  }

  void read_signals() {
    signalfd_siginfo info{};
    while (::read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      const int sig = static_cast<int>(info.ssi_signo);
      if (sig == SIGCHLD) continue;  // reap() follows
      if (phase_ == Phase::kRunning) {
        begin_stop("received " + signal_name(sig), false);
      } else if (!sigkill_sent_) {
        say("received " + signal_name(sig) + " again: killing everything now");
        kill_all(SIGKILL);
      }
    }
  }

  void read_stream(Child& c, Stream& s) {
    char buf[8192];
    while (true) {
      const ssize_t n = ::read(s.fd, buf, sizeof buf);
      if (n > 0) {
        s.buffer.append(buf, static_cast<std::size_t>(n));
        emit_lines(c, s, false);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && errno == EAGAIN) return;
      flush_stream(c, s);  // EOF or error
      close_stream(c, s);
      return;
    }
  }

  void emit_lines(Child& c, Stream& s, bool flush_partial) {
    std::string prefix = "[" + c.spec->name + "]";
    prefix.resize(prefix_width_ + 1, ' ');
    std::size_t begin = 0;
    std::string out;
    while (true) {
      const std::size_t nl = s.buffer.find('\n', begin);
      if (nl == std::string::npos) break;
      out += prefix;
      out.append(s.buffer, begin, nl - begin + 1);
      begin = nl + 1;
    }
    s.buffer.erase(0, begin);
    while (s.buffer.size() >= kMaxLineBytes || (flush_partial && !s.buffer.empty())) {
      const std::size_t take = std::min(s.buffer.size(), kMaxLineBytes);
      out += prefix;
      out.append(s.buffer, 0, take);
      out += '\n';
      s.buffer.erase(0, take);
    }
    if (!out.empty()) write_all(s.out_fd, out);
  }

  void flush_stream(Child& c, Stream& s) {
    if (!s.buffer.empty()) emit_lines(c, s, true);
  }

  static void close_stream(Child&, Stream& s) {
    if (s.fd >= 0) ::close(s.fd);
    s.fd = -1;
  }

  Child* find_child(pid_t pid) {
    for (auto& c : children_) {
      if (c.pid == pid && c.state == Child::State::kRunning) return &c;
    }
    return nullptr;
  }

  void reap() {
    while (true) {
      // Peek first (WNOWAIT): while the zombie exists its pid (= its process group id) cannot
      // be reused, so killing what is left of its group cannot hit an unrelated process.
      siginfo_t info{};
      if (::waitid(P_ALL, 0, &info, WEXITED | WNOHANG | WNOWAIT) != 0 || info.si_pid == 0) return;
      const pid_t pid = info.si_pid;
      Child* c = find_child(pid);
      if (c != nullptr) ::kill(-pid, SIGKILL);  // strays of its group die with it
      int status = 0;
      if (::waitpid(pid, &status, 0) != pid) return;
      if (c != nullptr) on_child_exit(*c, status);
      // else: a reparented descendant (we are its subreaper): reaped, nothing to report.
    }
  }

  void on_child_exit(Child& c, int status) {
    c.state = Child::State::kExited;
    c.wait_status = status;
    const std::string& name = c.spec->name;
    const std::string how =
        !c.exec_error.empty() ? "could not be started (" + c.exec_error + ")" : describe_status(status);
    const bool clean_exit = WIFEXITED(status) && WEXITSTATUS(status) == 0 && c.exec_error.empty();
    if (phase_ == Phase::kRunning) {
      if (clean_exit) {
        if (c.spec->exit_ends_launch) {
          begin_stop(name + " finished", false);
          return;
        }
        if (options_.verbose) say(name + " exited normally (status 0)");
        if (c.spec->others_exit_within_s >= 0 && others_deadline_ < 0) {
          others_deadline_ = monotonic_s() + c.spec->others_exit_within_s;
          others_after_ = name + " finished " + format_seconds(c.spec->others_exit_within_s) + " ago";
        }
      } else {
        record_unexpected(c, name + " (pid " + std::to_string(c.pid) + ") " + how);
      }
      return;
    }
    // Stopping: exits are expected now; say which ones were not clean.
    if (c.got_sigkill && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) {
      say("warning: " + name + " did not stop within the grace period; killed (SIGKILL)");
    } else if (clean_exit || (WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM)) {
      if (options_.verbose) say(name + " stopped (" + how + ")");
    } else {
      say("warning: " + name + " " + how + " while stopping");
    }
  }

  /// The others_exit_within of a finished process passed: whoever still runs did not see the
  /// run end (a lost shutdown sample) or hangs at exit. Stopped, and the launch fails.
  void stop_lingering() {
    std::string names;
    for (const auto& c : children_) {
      if (c.state == Child::State::kRunning) names += (names.empty() ? "" : ", ") + c.spec->name;
    }
    others_deadline_ = -1;
    if (names.empty()) return;
    const std::string message = names + " still running; " + others_after_ +
                                " (others_exit_within): the end of the run did not reach it, or it hangs at exit";
    if (failure_.empty()) failure_ = message;
    say(message + "; stopping it");
    begin_stop(message, true);
  }

  void record_unexpected(Child& c, const std::string& message) {
    (void)c;
    if (failure_.empty()) failure_ = message;
    say(message + "; stopping the others");
    begin_stop(message, true);
  }

  void begin_stop(const std::string& reason, bool failure) {
    if (phase_ == Phase::kStopping) return;
    phase_ = Phase::kStopping;
    stop_reason_ = reason;
    for (auto& c : children_) {
      if (c.state == Child::State::kPending) c.state = Child::State::kSkipped;
    }
    if (!failure && options_.verbose) say(reason + ": stopping all processes");
    // Each process gets its own grace (stop_grace, e.g. the logger writing its outputs), else
    // the launch's grace_period.
    const double now = monotonic_s();
    for (auto& c : children_) {
      c.kill_at = now + (c.spec->stop_grace_s >= 0 ? c.spec->stop_grace_s : spec_.grace_period_s);
    }
    kill_all(SIGTERM);
    kill_overdue(now);
  }

  void kill_overdue(double now) {
    for (auto& c : children_) {
      if (c.state != Child::State::kRunning || c.got_sigkill || now < c.kill_at) continue;
      ::kill(-c.pid, SIGKILL);
      c.got_sigkill = true;
    }
  }

  void kill_all(int sig) {
    if (sig == SIGKILL) sigkill_sent_ = true;
    for (auto& c : children_) {
      if (c.state != Child::State::kRunning) continue;
      ::kill(-c.pid, sig);
      if (sig == SIGKILL) c.got_sigkill = true;
    }
  }

  /// Kills and reaps every process still reparented to us (children of children that outlived
  /// their parent), repeatedly, since killing one can orphan its own children onto us.
  void kill_remaining_descendants() {
    const pid_t self = ::getpid();
    for (int round = 0; round < 100; ++round) {
      std::vector<pid_t> strays;
      DIR* proc = ::opendir("/proc");
      if (proc == nullptr) return;
      while (dirent* entry = ::readdir(proc)) {
        char* end = nullptr;
        const long pid = std::strtol(entry->d_name, &end, 10);
        if (end == entry->d_name || *end != '\0') continue;
        std::ifstream stat("/proc/" + std::string(entry->d_name) + "/stat");
        std::string line;
        if (!std::getline(stat, line)) continue;
        const std::size_t paren = line.rfind(')');
        if (paren == std::string::npos) continue;
        char state = 0;
        long ppid = 0;
        if (std::sscanf(line.c_str() + paren + 1, " %c %ld", &state, &ppid) != 2) continue;
        if (ppid == self) strays.push_back(static_cast<pid_t>(pid));
      }
      ::closedir(proc);
      if (strays.empty()) return;
      for (pid_t pid : strays) {
        ::kill(pid, SIGKILL);
        int status = 0;
        ::waitpid(pid, &status, 0);
      }
      say("killed " + std::to_string(strays.size()) + " leftover descendant process(es)");
    }
  }

  const LaunchSpec& spec_;
  LauncherOptions options_;
  std::vector<Child> children_;
  std::size_t prefix_width_ = 0;
  int signal_fd_ = -1;
  sigset_t old_mask_{};
  Phase phase_ = Phase::kRunning;
  double others_deadline_ = -1;  ///< monotonic s; >= 0 once a process with others_exit_within exited
  std::string others_after_;     ///< "plant finished 90 s ago", for the failure message
  double start_time_ = 0.0;
  double drain_deadline_ = -1.0;
  bool sigkill_sent_ = false;
  std::string failure_;
  std::string stop_reason_ = "every process exited normally";
};

}  // namespace

int run_launch(const LaunchSpec& spec, const LauncherOptions& options) {
  Supervisor supervisor(spec, options);
  return supervisor.run();
}

}  // namespace skyarm::tools
