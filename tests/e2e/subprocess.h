#pragma once
/// @file
/// Test helper: run a command (normally `skyarm launch ...`) as a child with its stdout and
/// stderr captured, wait for output or exit with a timeout, signal it, and always clean up.
///
/// The child runs in its own process group; the destructor SIGKILLs that group and reaps the
/// child if the test did not, so a failing assertion never leaves processes behind. Every wait
/// has a timeout: a hung system fails the test, it does not hang it.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace skyarm::test {

class Subprocess {
 public:
  explicit Subprocess(const std::vector<std::string>& argv) {
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("pipe2");
    std::vector<std::string> store = argv;
    std::vector<char*> args;
    for (auto& a : store) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork");
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::dup2(out[1], 1);
      ::dup2(err[1], 2);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);
    ::close(out[1]);
    ::close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
    ::fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    ::fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }

  ~Subprocess() {
    if (!status_) {
      ::kill(-pid_, SIGKILL);
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    if (err_fd_ >= 0) ::close(err_fd_);
  }
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }

  /// Reads output until `needle` appears in stdout+stderr or `timeout_s` passes.
  bool wait_for_output(const std::string& needle, double timeout_s) {
    const auto end = clock::now() + seconds(timeout_s);
    while (true) {
      if (out_.find(needle) != std::string::npos || err_.find(needle) != std::string::npos) return true;
      if (clock::now() >= end || (status_ && out_fd_ < 0 && err_fd_ < 0)) return false;
      pump(50);
    }
  }

  /// Waits for the exit; returns the wait status, or nullopt on timeout (the child is then
  /// SIGKILLed by the destructor).
  std::optional<int> wait(double timeout_s) {
    const auto end = clock::now() + seconds(timeout_s);
    while (clock::now() < end) {
      pump(50);
      if (status_ && out_fd_ < 0 && err_fd_ < 0) return status_;
    }
    return status_;
  }

  const std::string& out() const { return out_; }
  const std::string& err() const { return err_; }
  std::string all() const { return "--- stdout:\n" + out_ + "--- stderr:\n" + err_; }

 private:
  using clock = std::chrono::steady_clock;
  static clock::duration seconds(double s) {
    return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(s));
  }

  void pump(int timeout_ms) {
    pollfd fds[2];
    int n = 0;
    if (out_fd_ >= 0) fds[n++] = {out_fd_, POLLIN, 0};
    if (err_fd_ >= 0) fds[n++] = {err_fd_, POLLIN, 0};
    if (n > 0) ::poll(fds, n, timeout_ms);
    drain(&out_fd_, &out_);
    drain(&err_fd_, &err_);
    if (!status_) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = st;
    }
    if (n == 0 && !status_) ::usleep(static_cast<useconds_t>(timeout_ms) * 1000);
  }

  static void drain(int* fd, std::string* into) {
    if (*fd < 0) return;
    char buf[8192];
    while (true) {
      const ssize_t r = ::read(*fd, buf, sizeof buf);
      if (r > 0) {
        into->append(buf, static_cast<std::size_t>(r));
        continue;
      }
      if (r < 0 && (errno == EAGAIN || errno == EINTR)) return;
      ::close(*fd);
      *fd = -1;
      return;
    }
  }

  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  std::string out_;
  std::string err_;
  std::optional<int> status_;
};

/// Pids of live (non-zombie) processes whose command line contains `marker`.
inline std::vector<pid_t> processes_with_marker(const std::string& marker) {
  std::vector<pid_t> found;
  DIR* proc = ::opendir("/proc");
  if (proc == nullptr) return found;
  while (dirent* e = ::readdir(proc)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || pid == ::getpid()) continue;
    std::ifstream cmdline("/proc/" + std::string(e->d_name) + "/cmdline");
    std::string text((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
    if (text.find(marker) == std::string::npos) continue;
    std::ifstream stat("/proc/" + std::string(e->d_name) + "/stat");
    std::string line;
    std::getline(stat, line);
    const auto paren = line.rfind(')');
    if (paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] == 'Z') continue;
    found.push_back(static_cast<pid_t>(pid));
  }
  ::closedir(proc);
  return found;
}

/// The executable names (/proc/PID/comm) of the live processes whose command line carries
/// `marker`, sorted. A forked shell that has not exec'd yet still reads "sh" and carries the
/// shell's command line; once it exec'd `sleep` it reads "sleep".
inline std::vector<std::string> names_with_marker(const std::string& marker) {
  std::vector<std::string> names;
  for (pid_t pid : processes_with_marker(marker)) {
    std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
    std::string name;
    if (std::getline(comm, name)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// Waits up to `timeout_s` for no process with `marker` to remain; returns what is left.
inline std::vector<pid_t> wait_until_gone(const std::string& marker, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(timeout_s));
  auto left = processes_with_marker(marker);
  while (!left.empty() && std::chrono::steady_clock::now() < end) {
    ::usleep(50 * 1000);
    left = processes_with_marker(marker);
  }
  return left;
}

/// Kills every process with `marker` (cleanup after a failed no-orphans check).
inline void kill_marked(const std::string& marker) {
  for (pid_t pid : processes_with_marker(marker)) ::kill(pid, SIGKILL);
}

/// A fresh temporary directory, removed (recursively) at scope exit.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/skyarm-e2e-XXXXXX";
    const char* made = ::mkdtemp(tmpl);
    if (made == nullptr) throw std::runtime_error("mkdtemp");
    path_ = made;
  }
  ~TempDir() {
    const std::string cmd = "rm -rf '" + path_ + "'";
    if (std::system(cmd.c_str()) != 0) {
      // nothing more to do in a destructor
    }
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p) << content;
    return p;
  }

 private:
  std::string path_;
};

inline std::string skyarm_binary() { return std::string(SKYARM_BINARY_DIR) + "/bin/skyarm"; }

}  // namespace skyarm::test
