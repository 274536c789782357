#pragma once
// Rates without a termios B-constant (the AX-12's 400 000, 250 000 and 200 000 bps, or the
// servos' exact 117 647) through Linux's termios2 interface: TCSETS2 with BOTHER hands the
// number itself to the tty driver, which computes its divisor from it (the S3C2440's UBRDIV,
// a USB adapter's prescaler). Shared by LibSerialPort and TermiosPort; private to
// hal/src. A translation unit of its own: <asm/termbits.h> and <termios.h> cannot be included
// together.
#include <cstdint>

namespace snake3::hal::custom_baud {

inline constexpr std::uint32_t kMinBps = 50;
inline constexpr std::uint32_t kMaxBps = 4'000'000;

// True when `bps` may be asked for as a custom rate (the driver may still refuse it).
[[nodiscard]] constexpr bool in_range(std::uint32_t bps) {
  return bps >= kMinBps && bps <= kMaxBps;
}

// Sets both directions of the open tty `fd` to `bps` (BOTHER), keeping every other setting.
// False, with errno set, when the kernel, the driver or an emulator refuses it (qemu-user 7.2
// does not translate TCSETS2).
[[nodiscard]] bool set(int fd, std::uint32_t bps);

// The output rate the tty holds (termios2 c_ospeed): what was set, or 0 when it cannot be read.
[[nodiscard]] std::uint32_t get(int fd);

}  // namespace snake3::hal::custom_baud
