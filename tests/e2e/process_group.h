#pragma once
/// @file
/// Test helper: starts component processes (no shell), each with its output in a file, and
/// kills whatever is still running when the group goes out of scope, so a failing test leaves
/// no process behind. Also a temporary directory removed at scope exit.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace skyarm::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "skyarm_e2e_XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class ProcessGroup {
 public:
  struct Process {
    std::string name;
    pid_t pid = -1;
    std::string log;
    int status = -1;  // exit code once reaped; 128 + signal if killed
    bool done = false;
  };

  ~ProcessGroup() { kill_all(); }

  /// Starts `argv` (argv[0] an absolute path); stdout and stderr go to `log`.
  void start(const std::string& name, const std::vector<std::string>& argv, const std::string& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::to_string(rc));
    processes_.push_back({name, pid, log});
  }

  /// Waits for every process to exit, up to `timeout`. Returns false on timeout (the rest are
  /// then killed by the destructor or kill_all()).
  bool wait_all(std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      bool all = true;
      for (auto& p : processes_) {
        if (p.done) continue;
        int status = 0;
        const pid_t r = waitpid(p.pid, &status, WNOHANG);
        if (r == p.pid) {
          p.done = true;
          p.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        } else {
          all = false;
        }
      }
      if (all) return true;
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  void kill_all() {
    for (auto& p : processes_) {
      if (!p.done && p.pid > 0) kill(p.pid, SIGTERM);
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    for (auto& p : processes_) {
      while (!p.done) {
        int status = 0;
        if (waitpid(p.pid, &status, WNOHANG) == p.pid) {
          p.done = true;
          p.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
          break;
        }
        if (std::chrono::steady_clock::now() > until) {
          kill(p.pid, SIGKILL);
          waitpid(p.pid, &status, 0);
          p.done = true;
          p.status = 128 + SIGKILL;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  }

  const std::vector<Process>& processes() const { return processes_; }

  /// Every process's name, exit status and log, for failure messages.
  std::string report() const {
    std::ostringstream os;
    for (const auto& p : processes_) {
      os << "---- " << p.name << " (exit " << p.status << ") ----\n";
      std::ifstream in(p.log);
      std::string line;
      std::vector<std::string> lines;
      while (std::getline(in, line)) lines.push_back(line);
      const std::size_t from = lines.size() > 25 ? lines.size() - 25 : 0;
      for (std::size_t i = from; i < lines.size(); ++i) os << lines[i] << "\n";
    }
    return os.str();
  }

 private:
  std::vector<Process> processes_;
};

}  // namespace skyarm::testing
