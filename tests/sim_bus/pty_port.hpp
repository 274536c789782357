#pragma once
// Plain termios/poll access to a dxl-sim pty for the tests: a hal::SerialPort and a
// CLOCK_MONOTONIC hal::Clock written here (not the hal Linux backend), and a helper that starts
// the daemon as a subprocess and reads the slave path from its first line.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::sim::test {

class MonoClock final : public hal::Clock {
 public:
  [[nodiscard]] hal::Nanos now() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return hal::Nanos{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
  }
  void sleep_until(hal::Nanos t) override {
    const auto d = t - now();
    if (d <= hal::Nanos{0}) return;
    timespec ts{static_cast<time_t>(d.count() / 1'000'000'000),
                static_cast<long>(d.count() % 1'000'000'000)};
    nanosleep(&ts, nullptr);
  }
};

class PtyPort final : public hal::SerialPort {
 public:
  PtyPort(const hal::Clock& clock) : clock_(clock) {}
  ~PtyPort() override { close(); }
  hal::SerialStatus open_impl(std::string_view path, std::uint32_t baud) override {
    fd_ = ::open(std::string(path).c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) return fail(hal::SerialError::kOpenFailed);
    termios tio{};
    tcgetattr(fd_, &tio);
    cfmakeraw(&tio);
    tcsetattr(fd_, TCSANOW, &tio);
    baud_ = baud;
    return {};
  }
  void close_impl() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  [[nodiscard]] bool is_open() const override { return fd_ >= 0; }
  hal::SerialStatus set_baud_impl(std::uint32_t baud) override {
    baud_ = baud;
    return {};
  }
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }
  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    if (fd_ < 0) return fail(hal::SerialError::kNotOpen);
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0 && errno == EAGAIN) {
        pollfd p{fd_, POLLOUT, 0};
        poll(&p, 1, 10);
        continue;
      }
      if (w < 0)
        return fail(errno == EIO ? hal::SerialError::kDisconnected : hal::SerialError::kIo);
      done += static_cast<std::size_t>(w);
    }
    return done;
  }
  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    if (fd_ < 0) return fail(hal::SerialError::kNotOpen);
    for (;;) {
      const ssize_t r = ::read(fd_, buf.data(), buf.size());
      if (r > 0) return static_cast<std::size_t>(r);
      if (r == 0) return fail(hal::SerialError::kDisconnected);
      if (errno == EIO) return fail(hal::SerialError::kDisconnected);
      if (errno != EAGAIN && errno != EINTR) return fail(hal::SerialError::kIo);
      const auto left = deadline - clock_.now();
      if (left <= hal::Nanos{0}) return std::size_t{0};
      timespec ts{static_cast<time_t>(left.count() / 1'000'000'000),
                  static_cast<long>(left.count() % 1'000'000'000)};
      pollfd p{fd_, POLLIN, 0};
      const int pr = ppoll(&p, 1, &ts, nullptr);
      if (pr > 0 && (p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & POLLIN) == 0) {
        return fail(hal::SerialError::kDisconnected);
      }
    }
  }
  hal::SerialStatus flush_input_impl() override {
    if (fd_ < 0) return fail(hal::SerialError::kNotOpen);
    tcflush(fd_, TCIFLUSH);
    return {};
  }
  hal::SerialStatus drain_output_impl() override {
    if (fd_ < 0) return fail(hal::SerialError::kNotOpen);
    return {};
  }

 private:
  const hal::Clock& clock_;
  int fd_ = -1;
  std::uint32_t baud_ = 1'000'000;
};

// A dxl-sim subprocess. stop() sends SIGTERM and returns the exit status (-1 if killed).
class DxlSim {
 public:
  explicit DxlSim(std::vector<std::string> args) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> argv;
      std::string exe = DXL_SIM_PATH;
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    ::close(out[1]);
    out_ = out[0];
    // The first line is the slave path.
    char c = 0;
    pollfd p{out_, POLLIN, 0};
    while (poll(&p, 1, 5000) > 0 && ::read(out_, &c, 1) == 1 && c != '\n') path_ += c;
  }
  ~DxlSim() {
    if (pid_ > 0 && !stopped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) ::close(out_);
  }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  int stop() {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 500; ++i) {  // up to 5 s
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        stopped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      usleep(10'000);
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string path_;
  bool stopped_ = false;
};

}  // namespace snake3::sim::test
