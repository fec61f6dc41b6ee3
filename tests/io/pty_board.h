// A motor board on a pseudo-terminal for tests and benchmarks: the
// emulator (io/board_emulator.h) on the master side, in its own thread, the
// slave's path for io/board_drive.h to open, as `diffctl board-emu` does.
#pragma once

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "config/scenario.h"
#include "io/board_emulator.h"

namespace diffctl::test {

inline std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The emulated board on the master side of a pty, in its own thread.
class PtyBoard {
 public:
  PtyBoard() : emu_(Scenario{}) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
      throw std::runtime_error("no pseudo-terminal");
    }
    path_ = ptsname(master_);
    // Raw on the slave side; kept open so that the master never sees a hang-up.
    slave_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY);
    termios tio{};
    tcgetattr(slave_, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave_, TCSANOW, &tio);
    fcntl(master_, F_SETFL, O_NONBLOCK);
    thread_ = std::thread([this] { Loop(); });
  }
  ~PtyBoard() {
    stop_ = true;
    thread_.join();
    ::close(slave_);
    ::close(master_);
  }
  const std::string& path() const { return path_; }

 private:
  void Loop() {
    std::uint8_t in[512], out[512];
    std::int64_t last = MonotonicNs();
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      ::poll(&p, 1, 1);
      const ssize_t n = ::read(master_, in, sizeof in);
      if (n > 0) emu_.Receive({in, static_cast<std::size_t>(n)});
      const std::int64_t now = MonotonicNs();
      emu_.Advance(static_cast<double>(now - last) * 1e-9);
      last = now;
      const std::size_t m = emu_.Transmit(out);
      if (m > 0) (void)!::write(master_, out, m);
    }
  }

  BoardEmulator emu_;
  int master_ = -1, slave_ = -1;
  std::string path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace diffctl::test
