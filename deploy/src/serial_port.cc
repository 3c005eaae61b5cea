#include "autodig/deploy/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace autodig::deploy {
namespace {

[[noreturn]] void Throw(const std::string& what, const std::string& name) {
  throw std::runtime_error(what + " " + name + ": " + std::strerror(errno));
}

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      throw std::invalid_argument("serial: unsupported baud rate " + std::to_string(baud) +
                                  " (expected one of 9600 ... 921600; the link uses 460800)");
  }
}

double Now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

int PollMs(double seconds) {
  if (seconds <= 0) return 0;
  const double ms = std::ceil(seconds * 1e3);
  return ms > 1e9 ? 1000000000 : static_cast<int>(ms);
}

}  // namespace

void Fd::Reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

void ConfigureRaw(int fd, int baud, const std::string& name) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) Throw("serial: not a terminal:", name);
  cfmakeraw(&t);
  t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS | CSIZE);
  t.c_cflag |= CS8 | CREAD | CLOCAL;
  t.c_iflag &= ~(IXON | IXOFF | IXANY);
  // VMIN 1 with O_NONBLOCK: an empty read is EAGAIN and 0 means hang-up (with VMIN 0 a tty
  // read returns 0 when there is simply nothing to read).
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (baud > 0) {
    const speed_t s = BaudConstant(baud);
    if (cfsetispeed(&t, s) != 0 || cfsetospeed(&t, s) != 0)
      Throw("serial: cannot set baud on", name);
  }
  if (tcsetattr(fd, TCSANOW, &t) != 0) Throw("serial: cannot configure", name);
}

Fd OpenSerial(const std::string& path, int baud) {
  Fd fd(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!fd.valid()) Throw("serial: cannot open", path);
  if (!isatty(fd.get())) {
    errno = ENOTTY;
    Throw("serial: not a serial port:", path);
  }
  ConfigureRaw(fd.get(), baud, path);
  tcflush(fd.get(), TCIFLUSH);  // rows buffered before we opened are stale
  return fd;
}

PtyPair OpenPty() {
  PtyPair p;
  p.master = Fd(posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC));
  if (!p.master.valid()) Throw("pty: posix_openpt failed", "");
  if (grantpt(p.master.get()) != 0 || unlockpt(p.master.get()) != 0)
    Throw("pty: grantpt/unlockpt failed", "");
  char name[128];
  if (ptsname_r(p.master.get(), name, sizeof name) != 0) Throw("pty: ptsname failed", "");
  p.slave_path = name;
  p.slave = Fd(::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!p.slave.valid()) Throw("pty: cannot open", p.slave_path);
  ConfigureRaw(p.slave.get(), 0, p.slave_path);
  ConfigureRaw(p.master.get(), 0, "pty master");
  const int fl = fcntl(p.master.get(), F_GETFL);
  if (fl < 0 || fcntl(p.master.get(), F_SETFL, fl | O_NONBLOCK) != 0)
    Throw("pty: cannot make the master non-blocking", "");
  return p;
}

bool LineReader::TakeLine(std::string* line, Result* result) {
  for (;;) {
    const std::size_t nl = buf_.find('\n', start_);
    if (nl == std::string::npos) {
      if (buf_.size() - start_ > max_line_) {  // too long: drop it up to its newline
        discarding_ = true;
        buf_.clear();
        start_ = 0;
      }
      if (start_ > 0) {  // compact
        buf_.erase(0, start_);
        start_ = 0;
      }
      return false;
    }
    std::size_t end = nl;
    const bool too_long = discarding_ || nl - start_ > max_line_;
    if (end > start_ && buf_[end - 1] == '\r') --end;
    if (!too_long) line->assign(buf_, start_, end - start_);
    start_ = nl + 1;
    discarding_ = false;
    *result = too_long ? Result::kOverflow : Result::kLine;
    return true;
  }
}

LineReader::Result LineReader::ReadLine(std::string* line, double timeout_s) {
  Result r;
  if (TakeLine(line, &r)) return r;
  const double deadline = Now() + std::max(0.0, timeout_s);
  char chunk[1024];
  bool poll_error = false;  // POLLERR once: the next read says what it is (EIO: hang-up)
  for (;;) {
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n > 0) {
      buf_.append(chunk, static_cast<std::size_t>(n));
      if (TakeLine(line, &r)) return r;
      continue;
    }
    if (n == 0) return Result::kClosed;
    if (errno == EINTR) continue;
    if (errno == EIO) return Result::kClosed;  // pty hang-up
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      error_ = std::string("read: ") + std::strerror(errno);
      return Result::kError;
    }
    const double left = deadline - Now();
    if (left <= 0) return Result::kTimeout;
    pollfd pfd{fd_, POLLIN, 0};
    const int pr = ::poll(&pfd, 1, PollMs(left));
    if (pr < 0 && errno != EINTR) {
      error_ = std::string("poll: ") + std::strerror(errno);
      return Result::kError;
    }
    if (pr == 0) return Result::kTimeout;
    if (pr > 0 && (pfd.revents & POLLNVAL)) {
      error_ = "poll: the link's file descriptor is not open";
      return Result::kError;
    }
    if (pr > 0 && (pfd.revents & POLLERR)) {
      if (poll_error) {
        error_ = "poll: error on the link (POLLERR, and the read reports none)";
        return Result::kError;
      }
      poll_error = true;
    }
    // POLLIN or POLLHUP: the next read tells which.
  }
}

bool WriteAll(int fd, std::string_view data, double timeout_s, std::string* error) {
  const double deadline = Now() + std::max(0.0, timeout_s);
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      if (error) *error = std::string("write: ") + std::strerror(errno);
      return false;
    }
    const double left = deadline - Now();
    if (left <= 0) {
      if (error)
        *error = "write: timed out with " + std::to_string(data.size() - done) + " bytes unsent";
      return false;
    }
    pollfd pfd{fd, POLLOUT, 0};
    if (::poll(&pfd, 1, PollMs(left)) < 0 && errno != EINTR) {
      if (error) *error = std::string("poll: ") + std::strerror(errno);
      return false;
    }
  }
  return true;
}

}  // namespace autodig::deploy
