// The robot's wheels as the control task sees them (docs/architecture.md §2
// steps 1 and 8): read the encoder counts with their time, write the duties. A serial
// motor board implements it on hardware; runtime/sim_robot.h in simulation.
// Both calls are made from the control task: they must not block, lock or
// allocate.
#pragma once

#include <cstdint>

#include "core/odometry.h"
#include "core/types.h"

namespace diffctl {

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
  /// Before the control task's first Read, off the control task (may block,
  /// allocate or throw): connect, configure. `t0_ns` (CLOCK_MONOTONIC) is when
  /// the control task starts.
  virtual void Activate(std::int64_t /*t0_ns*/) {}
  /// After the control task's last Write, on every way out of the run: stop
  /// the motors (a board's STOP), release the hardware.
  virtual void Deactivate() {}
};

}  // namespace diffctl
