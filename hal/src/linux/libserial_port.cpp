#include "snake3/hal/libserial_port.hpp"

#include <fcntl.h>
#include <libserial/SerialPort.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <string>
#include <utility>

namespace snake3::hal {

namespace {

using LibSerial::BaudRate;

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

LibSerialPort::LibSerialPort(tty::SystemPaths sys) : TtyPortBase(std::move(sys)) {}

LibSerialPort::~LibSerialPort() {
  close();
}

SerialStatus LibSerialPort::open_impl(std::string_view path, std::uint32_t baud) {
  const std::string p(path);
  // The owner's lock and the checks libserial does not make (it throws on what is not a tty,
  // and its destructor then terminates): on a descriptor of our own, kept while open.
  auto lock = claim(p, baud, false);
  if (!lock) return fail(lock.error());
  auto port = std::make_unique<LibSerial::SerialPort>();
  // What failed half-way leaves nothing open: libserial's port, then our lock.
  const auto refuse = [&](std::string why, SerialError e) {
    discard(std::move(port));
    tty::close_retry(*lock);
    set_open_error(std::move(why));
    return fail(e);
  };
  try {
    port->Open(p);
  } catch (...) {  // OpenFailed, AlreadyOpen, std::runtime_error from TIOCEXCL/tcgetattr
    return refuse("cannot open " + p + " through libserial", SerialError::kOpenFailed);
  }
  const auto speed = constant_rate(baud);
  const std::string refused = p + ": the device refuses " + std::to_string(baud) + " bps";
  try {
    // libserial's BaudRate values are the termios B-constants; a custom rate: libserial
    // configures at 38 400, termios2 sets the rate below.
    port->SetBaudRate(static_cast<BaudRate>(speed.value_or(B38400)));
    port->SetCharacterSize(LibSerial::CharacterSize::CHAR_SIZE_8);
    port->SetParity(LibSerial::Parity::PARITY_NONE);
    port->SetStopBits(LibSerial::StopBits::STOP_BITS_1);
    port->SetFlowControl(LibSerial::FlowControl::FLOW_CONTROL_NONE);
    port->SetVMin(0);
    port->SetVTime(0);
  } catch (...) {
    return refuse(refused, SerialError::kBadBaud);
  }
  int fd = -1;
  try {
    fd = port->GetFileDescriptor();
  } catch (...) {  // not open after all
    fd = -1;
  }
  if (fd < 0 || (!speed && !set_custom_rate(fd, baud))) {
    return refuse(refused, SerialError::kBadBaud);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    return refuse(p + ": cannot make it non-blocking", SerialError::kOpenFailed);
  }
  port_ = std::move(port);
  lock_fd_ = *lock;
  opened(p, fd, baud);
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
      ::dup2(stand_in, fd());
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
  tty::close_retry(lock_fd_);
  lock_fd_ = -1;
  closed();
}

SerialStatus LibSerialPort::set_constant_rate(speed_t speed) {
  try {
    port_->SetBaudRate(static_cast<BaudRate>(speed));
  } catch (...) {
    return fail(SerialError::kBadBaud);
  }
  return {};
}

}  // namespace snake3::hal
