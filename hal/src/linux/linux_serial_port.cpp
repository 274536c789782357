#include "snake3/hal/linux_serial_port.hpp"

#include <fcntl.h>
#include <libserial/SerialPort.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <ctime>
#include <utility>

#include "../posix/custom_baud.hpp"
#include "../posix/fd_io.hpp"
#include "snake3/hal/linux_clock.hpp"

namespace snake3::hal {

namespace {

using LibSerial::BaudRate;

struct BaudEntry {
  std::uint32_t bps;
  BaudRate rate;
};

// Every libserial rate (= every termios B-constant on Linux) we accept.
constexpr std::array<BaudEntry, 29> kBauds{{
    {50, BaudRate::BAUD_50},           {75, BaudRate::BAUD_75},
    {110, BaudRate::BAUD_110},         {134, BaudRate::BAUD_134},
    {150, BaudRate::BAUD_150},         {200, BaudRate::BAUD_200},
    {300, BaudRate::BAUD_300},         {600, BaudRate::BAUD_600},
    {1200, BaudRate::BAUD_1200},       {1800, BaudRate::BAUD_1800},
    {2400, BaudRate::BAUD_2400},       {4800, BaudRate::BAUD_4800},
    {9600, BaudRate::BAUD_9600},       {19200, BaudRate::BAUD_19200},
    {38400, BaudRate::BAUD_38400},     {57600, BaudRate::BAUD_57600},
    {115200, BaudRate::BAUD_115200},   {230400, BaudRate::BAUD_230400},
    {460800, BaudRate::BAUD_460800},   {500000, BaudRate::BAUD_500000},
    {576000, BaudRate::BAUD_576000},   {921600, BaudRate::BAUD_921600},
    {1000000, BaudRate::BAUD_1000000}, {1152000, BaudRate::BAUD_1152000},
    {1500000, BaudRate::BAUD_1500000}, {2000000, BaudRate::BAUD_2000000},
    {2500000, BaudRate::BAUD_2500000}, {3000000, BaudRate::BAUD_3000000},
    {3500000, BaudRate::BAUD_3500000},
}};

const BaudEntry* find_baud(std::uint32_t bps) {
  for (const auto& b : kBauds) {
    if (b.bps == bps) return &b;
  }
  return nullptr;
}

}  // namespace

LinuxSerialPort::LinuxSerialPort() = default;

LinuxSerialPort::~LinuxSerialPort() {
  close();
}

bool LinuxSerialPort::supported_baud(std::uint32_t baud) {
  return find_baud(baud) != nullptr || custom_baud::in_range(baud);
}

SerialStatus LinuxSerialPort::open(std::string_view path, std::uint32_t baud) {
  close();
  const BaudEntry* b = find_baud(baud);
  if (b == nullptr && !custom_baud::in_range(baud)) return fail(SerialError::kBadBaud);
  auto port = std::make_unique<LibSerial::SerialPort>();
  try {
    port->Open(std::string(path));
  } catch (...) {  // OpenFailed, AlreadyOpen, std::runtime_error from TIOCEXCL/tcgetattr
    return fail(SerialError::kOpenFailed);
  }
  try {
    // A custom rate: libserial configures at 38 400, termios2 sets the rate below.
    port->SetBaudRate(b != nullptr ? b->rate : BaudRate::BAUD_38400);
    port->SetCharacterSize(LibSerial::CharacterSize::CHAR_SIZE_8);
    port->SetParity(LibSerial::Parity::PARITY_NONE);
    port->SetStopBits(LibSerial::StopBits::STOP_BITS_1);
    port->SetFlowControl(LibSerial::FlowControl::FLOW_CONTROL_NONE);
    port->SetVMin(0);
    port->SetVTime(0);
  } catch (...) {
    try {
      port->Close();
    } catch (...) {  // closing a half-configured port: nothing more to do
    }
    return fail(SerialError::kBadBaud);
  }
  const int fd = port->GetFileDescriptor();
  if (b == nullptr && !custom_baud::set(fd, baud)) {
    try {
      port->Close();
    } catch (...) {  // see above
    }
    return fail(SerialError::kBadBaud);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    try {
      port->Close();
    } catch (...) {  // see above
    }
    return fail(SerialError::kOpenFailed);
  }
  port_ = std::move(port);
  fd_ = fd;
  baud_ = baud;
  disconnected_ = false;
  return {};
}

void LinuxSerialPort::close() {
  if (port_) {
    try {
      port_->Close();
    } catch (...) {
      // libserial's Close() restores the saved termios first; on a hung-up device (USB
      // unplugged, pty master closed) that fails with EIO, Close() throws and keeps the
      // descriptor, and its noexcept destructor would then call Close() again and terminate.
      // So put a live tty (a fresh pty master) under the dead descriptor's number and close
      // again: the restore succeeds on the stand-in and the descriptor is released.
      const int stand_in = ::posix_openpt(O_RDWR | O_NOCTTY);
      if (stand_in >= 0) {
        ::dup2(stand_in, fd_);
        ::close(stand_in);
      }
      try {
        port_->Close();
      } catch (...) {  // nothing more can be done; the destructor below would terminate
        (void)port_.release();
      }
    }
  }
  port_.reset();
  fd_ = -1;
  disconnected_ = false;
}

bool LinuxSerialPort::is_open() const {
  return fd_ >= 0;
}

SerialStatus LinuxSerialPort::set_baud(std::uint32_t baud) {
  if (!is_open()) return fail(SerialError::kNotOpen);
  if (disconnected_) return fail(SerialError::kDisconnected);
  const BaudEntry* b = find_baud(baud);
  if (b == nullptr) {
    if (!custom_baud::in_range(baud) || !custom_baud::set(fd_, baud)) {
      return fail(SerialError::kBadBaud);
    }
    baud_ = baud;
    return {};
  }
  try {
    port_->SetBaudRate(b->rate);
  } catch (...) {
    return fail(SerialError::kBadBaud);
  }
  baud_ = baud;
  return {};
}

SerialCount LinuxSerialPort::write(std::span<const std::uint8_t> bytes) {
  if (!is_open()) return fail(SerialError::kNotOpen);
  if (disconnected_) return fail(SerialError::kDisconnected);
  return fdio::write_all(fd_, bytes, disconnected_);
}

SerialCount LinuxSerialPort::read(std::span<std::uint8_t> buf, Nanos deadline) {
  if (!is_open()) return fail(SerialError::kNotOpen);
  if (disconnected_) return fail(SerialError::kDisconnected);
  return fdio::read_some(fd_, buf, deadline, disconnected_);
}

SerialStatus LinuxSerialPort::flush_input() {
  if (!is_open()) return fail(SerialError::kNotOpen);
  if (disconnected_) return fail(SerialError::kDisconnected);
  try {
    port_->FlushInputBuffer();
  } catch (...) {
    return fail(SerialError::kIo);
  }
  return {};
}

SerialStatus LinuxSerialPort::drain_output() {
  if (!is_open()) return fail(SerialError::kNotOpen);
  if (disconnected_) return fail(SerialError::kDisconnected);
  try {
    port_->DrainWriteBuffer();
  } catch (...) {
    return fail(SerialError::kIo);
  }
  return {};
}

}  // namespace snake3::hal
