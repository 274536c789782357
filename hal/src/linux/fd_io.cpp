#include "fd_io.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>

#include "snake3/hal/linux_clock.hpp"

namespace snake3::hal::fdio {

timespec to_timespec(Nanos d) {
  if (d.count() < 0) d = Nanos{0};
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(d.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(d.count() % 1'000'000'000);
  return ts;
}

bool is_disconnect_errno(int e) {
  return e == EIO || e == ENXIO || e == ENODEV || e == EPIPE;
}

SerialCount write_all(int fd, std::span<const std::uint8_t> bytes, bool& disconnected) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // The output queue is full: wait for room, bounded (no flow control, so the queue
      // always drains at the baud; a second without progress is a dead port).
      pollfd p{fd, POLLOUT, 0};
      const timespec ts{1, 0};
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return fail(SerialError::kIo);
      if ((p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
        disconnected = true;
        return fail(SerialError::kDisconnected);
      }
      continue;
    }
    if (n < 0 && is_disconnect_errno(errno)) {
      disconnected = true;
      return fail(SerialError::kDisconnected);
    }
    return fail(SerialError::kIo);
  }
  return done;
}

SerialCount read_some(int fd, std::span<std::uint8_t> buf, Nanos deadline, bool& disconnected) {
  if (buf.empty()) return std::size_t{0};
  for (;;) {
    // One look even when the deadline has passed: bytes that already arrived are returned.
    const timespec ts = to_timespec(deadline - monotonic_now());
    pollfd p{fd, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return fail(SerialError::kIo);
    }
    if (r == 0) return std::size_t{0};  // deadline
    if ((p.revents & POLLNVAL) != 0) {
      disconnected = true;
      return fail(SerialError::kDisconnected);
    }
    // POLLIN first: data that arrived before a hang-up is still delivered.
    if ((p.revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const ssize_t n = ::read(fd, buf.data(), buf.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n == 0 || (n < 0 && is_disconnect_errno(errno)) ||
          (p.revents & (POLLHUP | POLLERR)) != 0) {
        disconnected = true;
        return fail(SerialError::kDisconnected);
      }
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) {
        if (monotonic_now() >= deadline) return std::size_t{0};
        continue;
      }
      return fail(SerialError::kIo);
    }
  }
}

}  // namespace snake3::hal::fdio
