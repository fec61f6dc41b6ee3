// `diffctl board-emu`: a motor board on a pseudo-terminal. The board emulator
// (io/board_emulator.h) runs in real time in front of the simulated dynamic
// robot and speaks the board's serial protocol (io/board_protocol.h) on a pty
// whose path it prints first, so that a host opens it as it would the serial
// port of a real board. Faults: lost and corrupted bytes, a frozen encoder, a
// board reset, and the cable pulled out and plugged back in. It also times the
// host: the gaps between the DUTY frames as they arrive (--json). With --truth
// it sends the true pose on UDP every millisecond, for `diffctl camera`
// (apps/camera.h) to see.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/board_emulator.h"

namespace diffctl {

struct BoardEmuOptions {
  std::string config_path;             // robot config; empty: the built-in defaults
  std::string script_path;             // a scenario whose robot, plant and plant events to use
  std::vector<std::string> overrides;  // --set
  std::string link_path;               // a symlink to the pty; empty: none
  double duration_s = 0.0;             // 0: until Ctrl-C / SIGTERM
  double drop_probability = 0.0;       // per outgoing byte
  double corrupt_probability = 0.0;    // per outgoing byte
  std::uint64_t seed = 1;              // of the fault injection
  std::string freeze_encoder;          // "left", "right"; empty: none
  double freeze_at_s = -1.0;           // < 0: not given (from the start with --freeze-encoder)
  double reset_at_s = -1.0;            // < 0: no reset
  double unplug_at_s = -1.0;           // < 0: never unplugged
  double unplug_for_s = -1.0;          // < 0: not given (1 s with --unplug-at)
  std::int64_t clock_start_us = 0;     // 0…2³²−1
  std::string json_path;               // the JSON summary at the end; empty: none
  double expect_period_s = 0.0;        // the host's DUTY period; 0: the config's controller.period
  double rate_hz = 5000.0;             // the board's loop: runtime.physics_rate of the emulated robot
  int priority = 85;                   // SCHED_FIFO priority of the loop; 0: the normal scheduler
  std::string truth;                   // ADDR:PORT to send the true pose to every 1 ms; empty: none
  bool quiet = false;
};

/// Runs the board until --duration, Ctrl-C or SIGTERM. Returns the exit code;
/// throws std::runtime_error naming the option or file on bad input, and
/// when the pty or the link cannot be made.
int RunBoardEmu(const BoardEmuOptions& options);

}  // namespace diffctl
