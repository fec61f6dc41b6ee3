// The robot's wheels as the control task sees them (docs/architecture.md §2
// steps 1 and 8): read the encoder counts with their time, write the duties. A serial
// motor board implements it on hardware; runtime/sim_robot.h in simulation.
// Both calls are made from the control task: they must not block, lock or
// allocate.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "core/odometry.h"
#include "core/types.h"

namespace diffctl {

/// The health of a drive's hardware link (a motor board's, docs/board.md),
/// as the control task passes it on to `status`, the page and the log.
struct LinkHealth {
  std::array<char, 12> state{};    // "streaming", "connecting", "silent", "closed"
  std::array<char, 9> firmware{};  // the board's name, NUL-terminated
  std::uint8_t protocol_version = 0;
  bool lost = false;        // Drive::Lost: the robot is being halted
  double state_age_s = NAN; // since the newest STATE arrived
  std::int64_t states = 0, opens = 0, reinits = 0;
  std::int64_t bad_frames_host = 0;   // frames this side dropped
  std::int64_t bad_frames_board = 0;  // the board's rx_errors, unwrapped
  std::int64_t duty_sent = 0, duty_dropped = 0;  // written; refused by a full device buffer
  std::int64_t duty_not_applied = 0;  // sequence numbers the board skipped (last_seq)
  std::uint8_t status = 0, status_seen = 0;  // the newest STATE's bits; every bit seen
  std::uint16_t battery_mv = 0;
  double clock_offset_us = 0.0;  // our clock − the board's
};

class Drive {
 public:
  virtual ~Drive() = default;
  /// Accumulated counts of both wheels and the time they were read [s].
  virtual EncoderReading Read() = 0;
  /// Duty cycles [%], [-100, 100]; held until the next Write.
  virtual void Write(const WheelPair<double>& duty_pct) = 0;
  /// True while the wheels cannot be trusted at `now_s` (seconds since the
  /// control task's start): a motor board's link is silent. The node halts
  /// the robot every cycle it is, with HaltReason::kLinkLost.
  virtual bool Lost(double /*now_s*/) { return false; }
  /// The link's health at `now_s` (control task; lock- and allocation-free);
  /// false for a drive without one (the simulated robot).
  virtual bool ReadLink(double /*now_s*/, LinkHealth* /*out*/) { return false; }
  /// Before the control task's first Read, off the control task (may block,
  /// allocate or throw): connect, configure. `t0_ns` (CLOCK_MONOTONIC) is when
  /// the control task starts.
  virtual void Activate(std::int64_t /*t0_ns*/) {}
  /// After the control task's last Write, on every way out of the run: stop
  /// the motors (a board's STOP), release the hardware.
  virtual void Deactivate() {}
};

}  // namespace diffctl
