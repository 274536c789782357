#include "snake3/hal/libserial_port.hpp"

#include <fcntl.h>
#include <libserial/SerialPort.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <ctime>
#include <string>
#include <utility>

#include "custom_baud.hpp"
#include "fd_io.hpp"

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

int close_retry(int fd) {
  int r = 0;
  do {
    r = ::close(fd);
  } while (r < 0 && errno == EINTR);
  return r;
}

// Closes a libserial port that failed half-way through its configuration. Its destructor
// would call Close() again (noexcept: a throw there terminates), so a port that cannot be
// closed is let go.
void discard(std::unique_ptr<LibSerial::SerialPort> port) {
  try {
    if (port->IsOpen()) port->Close();
  } catch (...) {  // nothing more to do
  }
  if (port->IsOpen()) (void)port.release();
}

}  // namespace

LibSerialPort::LibSerialPort(tty::SystemPaths sys) : sys_(std::move(sys)) {}

LibSerialPort::~LibSerialPort() {
  close();
}

bool LibSerialPort::supported_baud(std::uint32_t baud) {
  return find_baud(baud) != nullptr || custom_baud::in_range(baud);
}

SerialStatus LibSerialPort::open_impl(std::string_view path, std::uint32_t baud) {
  const BaudEntry* b = find_baud(baud);
  const std::string p(path);
  if (b == nullptr && !custom_baud::in_range(baud)) {
    set_open_error(p + ": " + std::to_string(baud) + " bps is not a rate a UART can be set to");
    return fail(SerialError::kBadBaud);
  }
  // The owner's lock and the checks libserial does not make (it throws on what is not a tty,
  // and its destructor then terminates): on a descriptor of our own, kept while open.
  std::string why;
  auto lock = tty::open_exclusive(p, false, sys_, why);
  if (!lock) {
    set_open_error(std::move(why));
    return fail(lock.error());
  }
  const auto release_lock = [&] { close_retry(*lock); };
  auto port = std::make_unique<LibSerial::SerialPort>();
  try {
    port->Open(p);
  } catch (...) {  // OpenFailed, AlreadyOpen, std::runtime_error from TIOCEXCL/tcgetattr
    discard(std::move(port));
    release_lock();
    set_open_error("cannot open " + p + " through libserial");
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
    discard(std::move(port));
    release_lock();
    set_open_error(p + ": the device refuses " + std::to_string(baud) + " bps");
    return fail(SerialError::kBadBaud);
  }
  int fd = -1;
  try {
    fd = port->GetFileDescriptor();
  } catch (...) {  // not open after all
    fd = -1;
  }
  if (fd < 0 || (b == nullptr && !custom_baud::set(fd, baud))) {
    discard(std::move(port));
    release_lock();
    set_open_error(p + ": the device refuses " + std::to_string(baud) + " bps");
    return fail(SerialError::kBadBaud);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    discard(std::move(port));
    release_lock();
    set_open_error(p + ": cannot make it non-blocking");
    return fail(SerialError::kOpenFailed);
  }
  set_info(tty::describe(p, fd, sys_));
  port_ = std::move(port);
  lock_fd_ = *lock;
  fd_ = fd;
  baud_ = baud;
  return {};
}

void LibSerialPort::close_impl() {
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
  port_.reset();
  // libserial sets TIOCEXCL and leaves it; clear it (the tty outlives us when, as with
  // dxl-sim, another program keeps it open), then give up the lock.
  (void)::ioctl(lock_fd_, TIOCNXCL);
  close_retry(lock_fd_);
  lock_fd_ = -1;
  fd_ = -1;
}

SerialStatus LibSerialPort::set_baud_impl(std::uint32_t baud) {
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

SerialCount LibSerialPort::write_impl(std::span<const std::uint8_t> bytes) {
  bool gone = false;
  auto r = fdio::write_all(fd_, bytes, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialCount LibSerialPort::read_impl(std::span<std::uint8_t> buf, Nanos deadline) {
  bool gone = false;
  auto r = fdio::read_some(fd_, buf, deadline, gone);
  if (gone) mark_disconnected();
  return r;
}

SerialStatus LibSerialPort::flush_input_impl() {
  try {
    port_->FlushInputBuffer();
  } catch (...) {
    return fail(SerialError::kIo);
  }
  return {};
}

SerialStatus LibSerialPort::drain_output_impl() {
  try {
    port_->DrainWriteBuffer();
  } catch (...) {
    return fail(SerialError::kIo);
  }
  return {};
}

}  // namespace snake3::hal
