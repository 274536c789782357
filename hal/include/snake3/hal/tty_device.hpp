#pragma once
// What both TTY backends do before (and instead of) configuring a device: open it for one
// owner, refuse what is not a terminal, and find out what kind of link it is.
//
// One owner: an advisory flock(LOCK_EX | LOCK_NB) on the device (binding for root too, which
// TIOCEXCL is not), then TIOCEXCL on the tty. A second snake3 on a held port gets kBusy, with
// the holder's PID read from /proc/locks (by the device's inode). A pty whose master is held
// by dxl-sim (which also keeps the slave open, unlocked) is opened as usual.
//
// The kind: a pty (devpts, the UNIX98 slave majors 136..143, or a master); a USB serial
// adapter (ttyUSB*, ttyACM*, or a tty whose sysfs device is under a USB bus); a native UART
// (ttyS*, ttySAC*, ttyAMA*, ... or any other tty with a device in sysfs). For a USB adapter
// with a latency timer (FTDI: /sys/bus/usb-serial/devices/<tty>/latency_timer, 16 ms by
// default: the adapter holds a short reply that long), a timer above 1 ms is lowered to 1 ms
// when the file is writable; otherwise the timer is reported as extra latency, with how to
// lower it. Where sysfs and procfs are is injectable, so tests can build a fake tree.
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "snake3/core/result.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::hal::tty {

// Where the kernel's views of devices and locks are.
struct SystemPaths {
  std::string sysfs = "/sys";
  std::string proc = "/proc";
};

// The latency timer asked of a USB adapter (the FTDI minimum).
inline constexpr std::chrono::milliseconds kLatencyTimerTarget{1};

// Opens `path` read-write, non-blocking, close-on-exec, not as a controlling terminal; refuses
// a path that is not a terminal (kNotATerminal), takes the flock (kBusy) and, when
// `set_exclusive`, TIOCEXCL. Returns the descriptor (the lock goes with it). On failure `why`
// is one line naming the path. Never throws.
[[nodiscard]] Result<int, SerialError> open_exclusive(const std::string& path, bool set_exclusive,
                                                      const SystemPaths& sys, std::string& why);

// The kind of the terminal open as `fd` from `path` (symlinks followed).
[[nodiscard]] PortKind classify(const std::string& path, int fd, const SystemPaths& sys);
// The part of classify() that needs no descriptor: a UART or a USB adapter by the device's
// name and its device in sysfs (<sysfs>/class/tty/<name>/device); `real_path` has no symlinks.
[[nodiscard]] PortKind classify_device(const std::string& real_path, const SystemPaths& sys);

// The kind, the extra latency and the note of the terminal open as `fd` from `path`: for a USB
// adapter, its latency timer is read and, above 1 ms, lowered when it can be.
[[nodiscard]] PortInfo describe(const std::string& path, int fd, const SystemPaths& sys);

// The USB adapter part of describe(): the latency timer of tty `name` ("ttyUSB0") in sysfs.
[[nodiscard]] PortInfo usb_adapter_info(std::string_view name, const SystemPaths& sys);

// close(2), retried on EINTR; returns its result.
int close_retry(int fd);

// The output rate the tty open as `fd` holds, as its driver reports it (termios2 c_ospeed): for
// a UART, the rate its divisor was computed for; for a pty, what its other end last set. 0 when
// it cannot be read (qemu-user does not translate termios2).
[[nodiscard]] std::uint32_t line_rate(int fd);

// The PID holding a flock on the file at `path` per /proc/locks (by device and inode), or 0
// when none is listed (or it cannot be read).
[[nodiscard]] int lock_holder(const std::string& path, const SystemPaths& sys);

}  // namespace snake3::hal::tty
