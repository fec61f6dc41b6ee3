// A serial device in raw mode (UART, USB CDC-ACM, a pty), non-blocking.
//
// The file descriptor number stays the same for the port's whole life, even
// across Reopen() and Detach(): a device that vanishes is replaced by
// /dev/null with dup2(), and a reopened one is dup2()ed into the same slot.
// So a thread that writes to fd() (the control task's DUTY) never writes to
// a closed or reused descriptor while another thread reconnects.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <sys/types.h>

namespace diffctl {

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens `path` raw 8N1, non-blocking, exclusive (TIOCEXCL), at `baud`
  /// (115200 or 1000000; a pty or a CDC-ACM device ignores it). Again on an
  /// open port: the new device takes the same descriptor. false with
  /// `error` naming the device and the cause.
  bool Open(const std::string& path, int baud, std::string* error);
  /// The device is gone: /dev/null takes its descriptor (writes vanish,
  /// reads see nothing) until the next Open.
  void Detach();
  /// Closes the descriptor (no thread may use it any more).
  void Close();

  bool attached() const { return attached_; }
  /// The descriptor (−1 before the first Open, after Close).
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

  /// Non-blocking read: the bytes read, 0 when none is waiting, −1 when the
  /// device failed or hung up (unplugged).
  ssize_t Read(std::span<std::uint8_t> out);
  /// Non-blocking write from any thread: the bytes written (short when the
  /// device's buffer is full), −1 on an error.
  ssize_t Write(std::span<const std::uint8_t> bytes) const;

 private:
  int fd_ = -1;
  bool attached_ = false;
  std::string path_;
};

}  // namespace diffctl
