// BoardDrive on a real pseudo-terminal with the emulated board behind it: its
// control-task calls (Read, Write, Lost, ReadLink) allocate nothing, the
// handshake configures the board, the counts follow the duty, and a board
// that is not there is refused with the port named.
#include "io/board_drive.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "tests/core/alloc_guard.h"
#include "tests/io/pty_board.h"

namespace diffctl {
namespace {

TEST(BoardDriveTest, ControlTaskCallsDoNotAllocateAndTheWheelsFollowTheDuty) {
  test::PtyBoard board;
  BoardDriveOptions o;
  o.board.port = board.path();
  o.control_period_s = 0.002;
  BoardDrive drive(o);
  const std::int64_t t0 = test::MonotonicNs();
  drive.Activate(t0);
  EncoderReading first = drive.Read();
  std::int64_t allocations = 0;
  bool lost = false;
  LinkHealth link;
  EncoderReading last{};
  for (int k = 0; k < 500; ++k) {  // 1 s at 2 ms
    {
      test::AllocationGuard guard;
      const double now_s = static_cast<double>(test::MonotonicNs() - t0) * 1e-9;
      last = drive.Read();
      drive.Write({30.0, 30.0});
      lost = drive.Lost(now_s) || lost;
      drive.ReadLink(now_s, &link);
      allocations += guard.count_this_thread();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // pacing, not ordering
  }
  drive.Deactivate();
  EXPECT_EQ(allocations, 0);
  EXPECT_FALSE(lost);
  EXPECT_STREQ(link.firmware.data(), "emu");
  EXPECT_STREQ(link.state.data(), "streaming");
  EXPECT_EQ(link.duty_sent, 500);
  // 30 % forward on both wheels for 1 s: both counts rose, and time moved on.
  EXPECT_GT(last.counts.left - first.counts.left, 100);
  EXPECT_GT(last.counts.right - first.counts.right, 100);
  EXPECT_GT(last.t_s, first.t_s + 0.5);
}

TEST(BoardDriveTest, AMissingPortIsRefusedWithItsName) {
  BoardDriveOptions o;
  o.board.port = "/dev/does-not-exist-diffctl";
  BoardDrive drive(o);
  try {
    drive.Activate(test::MonotonicNs());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/does-not-exist-diffctl"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace diffctl
