#include "common/runtime/shutdown.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include <pthread.h>
#include <unistd.h>

namespace skyarm::runtime {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::mutex g_wakers_mutex;
std::vector<Waker*>& wakers() {
  static std::vector<Waker*> w;
  return w;
}
std::once_flag g_install_once;

void signal_thread(sigset_t set) {
  for (;;) {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) continue;
    if (g_stop.load()) {
      // Second signal while stopping: the user insists.
      const char msg[] = "second signal while stopping: exiting now\n";
      (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
      std::_Exit(1);
    }
    g_signal = sig;
    request_stop();
  }
}
}  // namespace

void install_signal_handling() {
  std::call_once(g_install_once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread(signal_thread, set).detach();
  });
}

bool stop_requested() { return g_stop.load(std::memory_order_relaxed); }

void request_stop() {
  g_stop = true;
  std::lock_guard<std::mutex> lock(g_wakers_mutex);
  for (Waker* w : wakers()) w->notify();
}

int stop_signal() { return g_signal.load(); }

void attach_waker(Waker* waker) {
  std::lock_guard<std::mutex> lock(g_wakers_mutex);
  wakers().push_back(waker);
}

void detach_waker(Waker* waker) {
  std::lock_guard<std::mutex> lock(g_wakers_mutex);
  auto& w = wakers();
  w.erase(std::remove(w.begin(), w.end(), waker), w.end());
}

void arm_teardown_watchdog(int exit_code, std::chrono::milliseconds timeout) {
  static std::atomic<bool> armed{false};
  if (armed.exchange(true)) return;
  std::thread([exit_code, timeout] {
    std::this_thread::sleep_for(timeout);
    std::fprintf(stderr,
                 "[teardown] DDS entities not deleted within %lld ms (Fast DDS 2.9.1 teardown stall); "
                 "exiting with code %d\n",
                 static_cast<long long>(timeout.count()), exit_code);
    std::fflush(stderr);
    std::_Exit(exit_code);
  }).detach();
}

}  // namespace skyarm::runtime
