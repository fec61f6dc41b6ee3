// The robot's wheels as the control task sees them (docs/architecture.md §2
// steps 1 and 8): read the encoder counts with their time, write the duties. A serial
// motor board implements it on hardware; runtime/sim_robot.h in simulation.
// Both calls are made from the control task: they must not block, lock or
// allocate.
#pragma once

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
};

}  // namespace diffctl
