#include "run/telemetry.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>

#include "snake3/hal/tty_device.hpp"

namespace snake3::app {
namespace {

constexpr int kStopIndex = -1;  // pushed to the writer to end it

// Appends `v` in %g style with 7 significant digits (rad and N·m to well below a servo unit).
char* put_double(char* p, char* end, double v, int precision = 7) {
  auto r = std::to_chars(p, end, v, std::chars_format::general, precision);
  return r.ec == std::errc{} ? r.ptr : p;
}

char* put_fixed(char* p, char* end, double v, int decimals) {
  auto r = std::to_chars(p, end, v, std::chars_format::fixed, decimals);
  return r.ec == std::errc{} ? r.ptr : p;
}

char* put_uint(char* p, char* end, unsigned v) {
  auto r = std::to_chars(p, end, v);
  return r.ec == std::errc{} ? r.ptr : p;
}

}  // namespace

void TelemetryWriter::IndexRing::push(int v) {
  const unsigned h = head.load(std::memory_order_relaxed);
  slots[h % slots.size()] = v;
  head.store(h + 1, std::memory_order_release);
}

int TelemetryWriter::IndexRing::pop() {
  const unsigned t = tail.load(std::memory_order_relaxed);
  while (head.load(std::memory_order_acquire) == t) {
  }  // not reached: a semaphore count guarantees an element
  const int v = slots[t % slots.size()];
  tail.store(t + 1, std::memory_order_release);
  return v;
}

std::string TelemetryWriter::header(int joints, const std::vector<std::string>& extra_columns) {
  std::string h = "t";
  for (const char* name : {"goal", "pos", "speed", "load", "err"}) {
    for (int j = 1; j <= joints; ++j) h += "," + std::string(name) + std::to_string(j);
  }
  h += ",tick_us,late_us";
  for (const auto& c : extra_columns) h += "," + c;
  return h;
}

std::unique_ptr<TelemetryWriter> TelemetryWriter::open(
    const std::string& path, int joints, bool lossless, std::string& error,
    const std::vector<std::string>& extra_columns, const std::vector<TelemetryInput>& inputs) {
  if (joints < 1 || joints > kMaxJoints) {
    error =
        "telemetry: " + std::to_string(joints) + " joints, at most " + std::to_string(kMaxJoints);
    return nullptr;
  }
  if (extra_columns.size() > static_cast<std::size_t>(kMaxExtraColumns)) {
    error = "telemetry: " + std::to_string(extra_columns.size()) + " extra columns, at most " +
            std::to_string(kMaxExtraColumns);
    return nullptr;
  }
  for (const auto& c : extra_columns) {
    if (c.empty() || c.find_first_of(",\n\r\"") != std::string::npos) {
      error = "telemetry: bad extra column name '" + c + "'";
      return nullptr;
    }
  }
  int fd = STDOUT_FILENO;
  const bool to_stdout = path == "-";
  if (!to_stdout) {
    // O_NONBLOCK: a FIFO without a reader must not hang the start-up (it is refused below).
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK, 0644);
    if (fd < 0) {
      error = "telemetry: cannot open " + path + ": " +
              (errno == ELOOP ? std::string("a symbolic link (refused)") : std::strerror(errno));
      return nullptr;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      error = "telemetry: " + path + " is not a regular file (refused; '-' is stdout)";
      ::close(fd);
      return nullptr;
    }
    // Nothing is written (no truncation) before these two checks.
    for (const TelemetryInput& in : inputs) {
      struct stat is {};
      if (in.path.empty() || ::stat(in.path.c_str(), &is) != 0) continue;
      if (is.st_dev == st.st_dev && is.st_ino == st.st_ino) {
        error = "telemetry: " + path + " is " + in.what + " " + in.path +
                " (the same file): refused, the run never writes over its input";
        ::close(fd);
        return nullptr;
      }
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      if (e == EWOULDBLOCK) {
        const int pid = hal::tty::lock_holder(path, hal::tty::SystemPaths{});
        error = "telemetry: " + path + " is being written by another run" +
                (pid > 0 ? " (PID " + std::to_string(pid) + ")" : std::string()) +
                ": refused; give each run its own file";
      } else {
        error = "telemetry: cannot lock " + path + ": " + std::strerror(e);
      }
      ::close(fd);
      return nullptr;
    }
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) != 0 || ::ftruncate(fd, 0) != 0) {
      error = "telemetry: cannot truncate " + path + ": " + std::strerror(errno);
      ::close(fd);
      return nullptr;
    }
  }
  auto w = std::unique_ptr<TelemetryWriter>(new TelemetryWriter(
      fd, !to_stdout, path, joints, static_cast<int>(extra_columns.size()), lossless));
  const std::string h = header(joints, extra_columns) + "\n";
  w->file_bytes_ = w->write_all(h.data(), h.size());
  if (w->file_bytes_ != h.size()) {
    error = "telemetry: cannot write " + path + ": " + std::strerror(w->write_errno());
    return nullptr;
  }
  return w;
}

TelemetryWriter::TelemetryWriter(int fd, bool owns_fd, std::string path, int joints, int extra,
                                 bool lossless)
    : fd_(fd),
      owns_fd_(owns_fd),
      path_(std::move(path)),
      joints_(joints),
      extra_(extra),
      lossless_(lossless),
      chunks_(kChunks) {
  for (int i = 1; i < kChunks; ++i) {
    free_ring_.push(i);
    free_sem_.release();
  }
  current_ = 0;
  writer_ = std::thread([this] { writer_main(); });
}

std::size_t TelemetryWriter::write_all(const char* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      write_errno_.store(n < 0 ? errno : ENOSPC, std::memory_order_relaxed);
      write_failed_.store(true, std::memory_order_relaxed);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  return done;
}

TelemetryWriter::~TelemetryWriter() {
  (void)close();
}

bool TelemetryWriter::take_free_chunk(bool may_wait) {
  if (may_wait) {
    free_sem_.acquire();
  } else if (!free_sem_.try_acquire()) {
    return false;
  }
  current_ = free_ring_.pop();
  chunks_[static_cast<std::size_t>(current_)].used = 0;
  chunks_[static_cast<std::size_t>(current_)].rows = 0;
  return true;
}

void TelemetryWriter::hand_over_current() {
  if (current_ < 0) return;
  if (chunks_[static_cast<std::size_t>(current_)].used == 0) return;
  filled_ring_.push(current_);
  filled_sem_.release();
  current_ = -1;
}

void TelemetryWriter::append(const TelemetryRow& row) {
  if (closed_) return;
  if (current_ >= 0 &&
      kChunkBytes - chunks_[static_cast<std::size_t>(current_)].used < kMaxRowBytes) {
    hand_over_current();
  }
  if (current_ < 0 && !take_free_chunk(lossless_)) {
    ++dropped_;
    return;
  }
  Chunk& c = chunks_[static_cast<std::size_t>(current_)];
  char* const begin = c.bytes.data() + c.used;
  char* const end = begin + kMaxRowBytes;
  char* p = put_fixed(begin, end, row.t_s, 4);
  const auto n = static_cast<std::size_t>(joints_);
  for (std::size_t j = 0; j < n; ++j) {
    *p++ = ',';
    p = put_double(p, end, row.goal_rad[j]);
  }
  const std::array<const std::array<double, kMaxJoints>*, 3> feedback = {
      &row.pos_rad, &row.speed_radps, &row.load_nm};
  for (const auto* field : feedback) {
    for (std::size_t j = 0; j < n; ++j) {
      *p++ = ',';
      if (row.have_feedback[j]) p = put_double(p, end, (*field)[j]);
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    *p++ = ',';
    if (row.have_feedback[j]) p = put_uint(p, end, row.err[j]);
  }
  *p++ = ',';
  p = put_fixed(p, end, row.tick_us, 1);
  *p++ = ',';
  p = put_fixed(p, end, row.late_us, 1);
  for (std::size_t e = 0; e < static_cast<std::size_t>(extra_); ++e) {
    *p++ = ',';
    p = put_double(p, end, row.extra[e]);
  }
  *p++ = '\n';
  c.used += static_cast<std::size_t>(p - begin);
  ++c.rows;
  ++rows_;
}

void TelemetryWriter::flush_batch() {
  if (closed_) return;
  hand_over_current();
}

void TelemetryWriter::writer_main() {
  for (;;) {
    filled_sem_.acquire();
    const int idx = filled_ring_.pop();
    if (idx == kStopIndex) break;
    Chunk& c = chunks_[static_cast<std::size_t>(idx)];
    // After a failure nothing more is written: the file ends at the last whole row it holds.
    if (!failed()) {
      const std::size_t n = write_all(c.bytes.data(), c.used);
      if (n == c.used) {
        rows_written_.fetch_add(static_cast<std::uint32_t>(c.rows), std::memory_order_relaxed);
        file_bytes_ += n;
      } else {
        // A short write (a full disk, a size limit) may end inside a row: cut the file back to
        // the last whole one.
        const char* const begin = c.bytes.data();
        std::size_t keep = n;
        while (keep > 0 && begin[keep - 1] != '\n') --keep;
        if (keep < n && owns_fd_) (void)::ftruncate(fd_, static_cast<off_t>(file_bytes_ + keep));
        rows_written_.fetch_add(static_cast<std::uint32_t>(std::count(begin, begin + keep, '\n')),
                                std::memory_order_relaxed);
        file_bytes_ += keep;
      }
    }
    c.used = 0;
    c.rows = 0;
    free_ring_.push(idx);
    free_sem_.release();
  }
}

bool TelemetryWriter::close() {
  if (closed_) return !failed();
  closed_ = true;
  hand_over_current();
  filled_ring_.push(kStopIndex);
  filled_sem_.release();
  if (writer_.joinable()) writer_.join();
  if (owns_fd_ && fd_ >= 0) {
    if (::close(fd_) != 0 && !failed()) {
      write_errno_.store(errno, std::memory_order_relaxed);
      write_failed_.store(true, std::memory_order_relaxed);
    }
  }
  fd_ = -1;
  return !failed();
}

}  // namespace snake3::app
