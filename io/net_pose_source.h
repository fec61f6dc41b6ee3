// Absolute poses from the network (docs/pose-sources.md): SSL-Vision
// detection packets (io/ssl_vision.h) or plain JSON pose datagrams
// (io/udp_pose.h) on a UDP socket, as a PoseSource (runtime/pose_source.h).
//
// A receiver thread owns the socket. For each datagram it takes its arrival
// time (CLOCK_MONOTONIC), decodes it, keeps our robot's detection, drops what
// is malformed, oversized, another robot's, not confident enough, outside the
// field or over pose_source.max_rate (a flood), and counts each reason. The
// sender's clock is mapped to ours by the smallest (arrival − t_sent) of a
// sliding window (runtime/clock_offset.h): the network's delay spikes cannot
// bend it, only make it wait for the next quick datagram. A fix's capture
// time in our clock is t_capture + that offset; the fix goes to the control
// task through a lock-free ring, and the health through a triple buffer.
//
// The control task's calls (Poll, ReadHealth) never block, lock or allocate.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <thread>

#include "config/endpoint.h"
#include "core/params.h"
#include "io/ssl_vision.h"
#include "runtime/clock_offset.h"
#include "runtime/pose_source.h"
#include "runtime/spsc_ring.h"
#include "runtime/triple_buffer.h"

namespace diffctl {

struct NetPoseSourceOptions {
  PoseSourceParams source;  // type ssl_vision or udp
  FieldParams field;        // fixes outside it are dropped
  int priority = 0;         // the receiver's SCHED_FIFO priority; 0: unchanged
};

/// The outcome of one datagram, for the counts (and the tests).
enum class DatagramOutcome : std::uint8_t { kFix, kGeometry, kRejected, kFlood, kOutOfField, kQueueFull };

class NetPoseSource : public PoseSource {
 public:
  /// Checks the options (throws std::invalid_argument naming the key).
  explicit NetPoseSource(const NetPoseSourceOptions& options);
  ~NetPoseSource() override;
  NetPoseSource(const NetPoseSource&) = delete;
  NetPoseSource& operator=(const NetPoseSource&) = delete;

  /// Opens and binds the socket (joins a multicast group when the address is
  /// one) and starts the receiver; throws std::runtime_error saying what failed.
  void Activate(std::int64_t t0_ns) override;
  void Deactivate() override;
  bool Poll(double now_s, PoseFix* out) override;
  bool ReadHealth(PoseSourceHealth* out) override;

  /// "ssl_vision on 224.5.23.2:10006", for messages.
  std::string Describe() const;
  /// The endpoint it listens on (the port the system chose for port 0 once active).
  const Endpoint& endpoint() const { return endpoint_; }

  /// One datagram that arrived at `arrival_ns`: what the receiver thread does
  /// with each (public for deterministic tests without a socket; not
  /// thread-safe against a running receiver).
  DatagramOutcome Handle(std::span<const std::uint8_t> datagram, bool truncated,
                         std::int64_t arrival_ns);
  /// The health as the receiver last computed it at `now_ns` (tests).
  void PublishHealth(std::int64_t now_ns);

 private:
  void ReceiveLoop();
  bool TakeToken(std::int64_t now_ns);
  void CountReject(PoseReject reason);

  NetPoseSourceOptions options_;
  Endpoint endpoint_;
  SslSelect select_;
  std::int64_t t0_ns_ = 0;
  int fd_ = -1;
  std::thread receiver_;
  std::atomic<bool> stop_{false};

  // Receiver thread's.
  ClockOffset offset_;
  PoseSourceHealth health_{};
  double tokens_ = 0.0;
  std::int64_t tokens_at_ns_ = 0;
  std::array<double, 256> latencies_ms_{};
  std::size_t latency_count_ = 0;
  struct Snapshot {
    std::int64_t t_ns = 0, fixes = 0;
  };
  std::array<Snapshot, 11> snapshots_{};  // one a publish (0.1 s): the rate over the last second
  std::size_t snapshot_head_ = 0, snapshot_count_ = 0;
  std::int64_t last_fix_ns_ = 0;
  std::int64_t last_publish_ns_ = 0;

  SpscRing<PoseFix, 256> fixes_;
  TripleBuffer<PoseSourceHealth> published_;
};

}  // namespace diffctl
