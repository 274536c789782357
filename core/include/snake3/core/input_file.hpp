#pragma once
// Reading an input file of the robot (a configuration, a simulated chain): only a regular file,
// and only up to a fixed size, decided before a byte is read. `--config /dev/zero` would
// otherwise read until memory runs out (the board has 64 MB), a FIFO would block the start-up,
// and a 15 MB file would be parsed into hundreds of megabytes of YAML nodes.
//
// POSIX only (open, fstat, read); header only, as the rest of core.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>

#include "snake3/core/result.hpp"

namespace snake3 {

// The largest input file read (1 MiB; the shipped configuration is about 3 KiB).
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{1} << 20;

// The whole file at `path`, or a message saying what is wrong with it ("not a regular file (a
// character device): refused"; without the path: the caller names it). Refused at once: not a
// regular file (a device, a FIFO, a directory), larger than max_bytes (by its size, and again while
// reading, should it grow). O_NONBLOCK on open: a FIFO without a writer is refused, never waited
// for.
[[nodiscard]] inline Result<std::string, std::string> read_input_file(
    const std::string& path, std::size_t max_bytes = kMaxInputFileBytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return fail(std::string("cannot open: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail(std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    return fail(std::string("not a regular file (") +
                (S_ISCHR(st.st_mode)    ? "a character device"
                 : S_ISBLK(st.st_mode)  ? "a block device"
                 : S_ISDIR(st.st_mode)  ? "a directory"
                 : S_ISFIFO(st.st_mode) ? "a FIFO"
                 : S_ISSOCK(st.st_mode) ? "a socket"
                                        : "not a file") +
                "): refused");
  }
  const auto too_big = [&](std::size_t bytes) {
    return fail(std::to_string(bytes) + " bytes or more, larger than the " +
                std::to_string(max_bytes) + " an input file may be: refused");
  };
  if (st.st_size < 0 || static_cast<std::size_t>(st.st_size) > max_bytes) {
    return too_big(static_cast<std::size_t>(st.st_size));
  }
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size) + 1);
  std::size_t got = 0;
  while (true) {
    if (got == text.size()) {
      if (got > max_bytes) return too_big(got);
      text.resize(std::min(max_bytes + 1, text.size() * 2 + 1));
    }
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(std::string("cannot read: ") + std::strerror(errno));
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got > max_bytes) return too_big(got);
  text.resize(got);
  return text;
}

}  // namespace snake3
