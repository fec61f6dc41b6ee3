// For the server tests: the real-time node on the simulated robot with a
// CommandServer attached to its port, for the lifetime of the object; and
// WaitFor, the tests' one way to wait: on the condition itself, with a deadline.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "config/scenario.h"
#include "io/command_server.h"
#include "runtime/realtime_node.h"

namespace diffctl::test {

/// Polls `pred` until it holds or `timeout_s` pass; returns its last value.
/// The pause between polls only spares the CPU: nothing is ordered by it.
inline bool WaitFor(const std::function<bool()>& pred, double timeout_s,
                    std::chrono::milliseconds poll = std::chrono::milliseconds(2)) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (pred()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return pred();
    std::this_thread::sleep_for(poll);
  }
}

class ServedNode {
 public:
  /// Starts the server (options as given), then the node; returns once the
  /// node runs and the server drives it. Throws std::runtime_error when the
  /// node fails or is not running within 30 s (a loaded machine, TSan).
  ServedNode(const Scenario& scenario, const ServerOptions& options) : scenario_(scenario) {
    server_ = std::make_unique<CommandServer>(options, scenario_.params);
    server_->Start();
    node_ = std::thread([this] {
      NodeHooks hooks;
      hooks.on_started = [&](NodePort& port) {
        server_->SetPort(&port);  // returns once the server's thread uses it
        std::lock_guard lock(mutex_);
        ready_ = true;
        cv_.notify_all();
      };
      hooks.on_stopping = [&] { server_->SetPort(nullptr); };
      std::exception_ptr failure;
      try {
        summary_ = RunRealtimeNode(scenario_, 0.0, nullptr, stop_, {}, &hooks);
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard lock(mutex_);
      failure_ = failure;
      finished_ = true;
      cv_.notify_all();
    });
    std::unique_lock lock(mutex_);
    const bool woke = cv_.wait_for(lock, std::chrono::seconds(30), [this] { return ready_ || finished_; });
    if (ready_) return;
    const std::exception_ptr failure = failure_;
    lock.unlock();
    Stop();
    if (failure) std::rethrow_exception(failure);
    throw std::runtime_error(woke ? "the node stopped before it ran"
                                  : "the node was not running within 30 s");
  }
  ~ServedNode() { Stop(); }
  ServedNode(const ServedNode&) = delete;
  ServedNode& operator=(const ServedNode&) = delete;

  /// Stops the node, then the server; the node's summary.
  const NodeSummary& Stop() {
    if (node_.joinable()) {
      stop_.store(true);
      node_.join();
      server_->Stop();
    }
    return summary_;
  }
  CommandServer& server() { return *server_; }
  const CommandServer& server() const { return *server_; }

 private:
  Scenario scenario_;
  std::unique_ptr<CommandServer> server_;
  std::atomic<bool> stop_{false};
  std::thread node_;
  NodeSummary summary_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool ready_ = false, finished_ = false;
  std::exception_ptr failure_;
};

}  // namespace diffctl::test
