// The serial link's plumbing: an owned file descriptor, the UART (460800 8N1 raw), a
// pseudo-terminal pair that stands in for it (emulator, tests), a newline line reader with
// poll() timeouts and full writes. Errors throw std::runtime_error naming the device and errno.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace autodig::deploy {

// Owns one file descriptor; closes it on destruction. Move-only.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { Reset(); }
  Fd(Fd&& o) noexcept : fd_(o.Release()) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) Reset(o.Release());
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int Release() {
    const int f = fd_;
    fd_ = -1;
    return f;
  }
  void Reset(int fd = -1);

 private:
  int fd_ = -1;
};

// The STM32 link's line rate (STM32-LINK.md "Physical layer").
inline constexpr int kLinkBaud = 460800;

// Puts a tty in raw mode: 8N1, no echo, no line discipline, no flow control, VMIN 1 / VTIME 0
// (with a non-blocking fd: reads return what is there, EAGAIN if nothing; the reader polls). `baud`
// 0 leaves the line rate unchanged (pseudo-terminals have none).
void ConfigureRaw(int fd, int baud, const std::string& name);

// Opens a serial device (or a pty slave) read-write, non-blocking, as the controlling process's
// link: raw 8N1 at `baud`, stale input flushed. Throws naming the path if it cannot be opened or
// is not a terminal.
Fd OpenSerial(const std::string& path, int baud = kLinkBaud);

// A pseudo-terminal pair: the emulator holds `master`; `slave_path` is what a client opens like
// a serial port. `slave` is kept open so that the master never sees a hang-up between clients.
struct PtyPair {
  Fd master;
  Fd slave;
  std::string slave_path;
};
PtyPair OpenPty();

// Splits a byte stream into lines. Handles partial reads; strips '\n' and a trailing '\r'.
// A line longer than max_line is discarded up to its newline and reported as kOverflow.
class LineReader {
 public:
  enum class Result { kLine, kTimeout, kOverflow, kClosed, kError };
  explicit LineReader(int fd, std::size_t max_line = 4096) : fd_(fd), max_line_(max_line) {}

  // Next complete line, waiting at most timeout_s (0: only what is already there). kClosed at
  // end of file / hang-up, kError with error() on a read error.
  Result ReadLine(std::string* line, double timeout_s);
  const std::string& error() const { return error_; }
  // Bytes buffered that do not form a complete line yet.
  std::size_t pending() const { return buf_.size() - start_; }

 private:
  bool TakeLine(std::string* line, Result* result);
  int fd_;
  std::size_t max_line_;
  std::string buf_;
  std::size_t start_ = 0;
  bool discarding_ = false;
  std::string error_;
};

// Writes all of `data`, waiting (poll) up to timeout_s for room. False with *error on a write
// error or timeout (what was written stays written).
bool WriteAll(int fd, std::string_view data, double timeout_s, std::string* error);

}  // namespace autodig::deploy
