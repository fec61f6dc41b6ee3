// For the server tests: the real-time node on the simulated robot with a
// CommandServer attached to its port, for the lifetime of the object.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "config/scenario.h"
#include "io/command_server.h"
#include "runtime/realtime_node.h"

namespace diffctl::test {

class ServedNode {
 public:
  /// Starts the server (options as given), then the node; returns once the
  /// node runs and the server drives it.
  ServedNode(const Scenario& scenario, const ServerOptions& options) : scenario_(scenario) {
    server_ = std::make_unique<CommandServer>(options, scenario_.params);
    server_->Start();
    std::atomic<bool> ready{false};
    node_ = std::thread([this, &ready] {
      NodeHooks hooks;
      hooks.on_started = [&](NodePort& port) {
        server_->SetPort(&port);
        ready.store(true);
      };
      hooks.on_stopping = [&] { server_->SetPort(nullptr); };
      summary_ = RunRealtimeNode(scenario_, 0.0, nullptr, stop_, {}, &hooks);
    });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!ready.load() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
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
};

}  // namespace diffctl::test
