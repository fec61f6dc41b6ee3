#include "io/serial_port.h"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

namespace diffctl {
namespace {

std::string Why(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

bool SpeedOf(int baud, speed_t* out) {
  switch (baud) {
    case 115200:
      *out = B115200;
      return true;
    case 1000000:
      *out = B1000000;
      return true;
    default:
      return false;
  }
}

}  // namespace

SerialPort::~SerialPort() { Close(); }

bool SerialPort::Open(const std::string& path, int baud, std::string* error) {
  speed_t speed{};
  if (!SpeedOf(baud, &speed)) {
    *error = path + ": baud " + std::to_string(baud) + " is not supported (115200, 1000000)";
    return false;
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    *error = Why(path, "cannot open");
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    *error = Why(path, "not a serial device");
    ::close(fd);
    return false;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    *error = Why(path, "cannot set raw mode");
    ::close(fd);
    return false;
  }
  ::ioctl(fd, TIOCEXCL);     // a second diffctl cannot open the same board
  ::tcflush(fd, TCIOFLUSH);  // nothing stale from before
  if (fd_ < 0) {
    fd_ = fd;
  } else {
    ::dup2(fd, fd_);  // the same descriptor, now the device
    ::close(fd);
  }
  attached_ = true;
  path_ = path;
  return true;
}

void SerialPort::Detach() {
  if (fd_ < 0) return;
  const int null_fd = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  if (null_fd >= 0) {
    ::dup2(null_fd, fd_);
    ::close(null_fd);
  }
  attached_ = false;
}

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  attached_ = false;
}

ssize_t SerialPort::Read(std::span<std::uint8_t> out) {
  if (fd_ < 0 || !attached_) return 0;
  const ssize_t n = ::read(fd_, out.data(), out.size());
  if (n > 0) return n;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return 0;
  return -1;  // 0: hang-up (end of file); EIO, ENODEV, ENXIO: the device is gone
}

ssize_t SerialPort::Write(std::span<const std::uint8_t> bytes) const {
  if (fd_ < 0) return -1;
  const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
  if (n >= 0) return n;
  return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
}

}  // namespace diffctl
