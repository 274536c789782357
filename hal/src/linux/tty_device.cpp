#include "snake3/hal/tty_device.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "custom_baud.hpp"

namespace snake3::hal::tty {

int close_retry(int fd) {
  int r = 0;
  do {
    r = ::close(fd);
  } while (r < 0 && errno == EINTR);
  return r;
}

namespace {

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// `path` with every symlink followed (dxl-sim --link, /dev/serial/by-id/...), or as given.
std::string resolved(const std::string& path) {
  std::array<char, PATH_MAX> buf{};
  if (::realpath(path.c_str(), buf.data()) == nullptr) return path;
  return std::string(buf.data());
}

std::string basename_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// What a path that opened but is no terminal is, for the message.
std::string what_it_is(const struct stat& st) {
  if (S_ISREG(st.st_mode)) return "a regular file";
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISCHR(st.st_mode)) return "a character device that is not a tty";
  if (S_ISFIFO(st.st_mode)) return "a pipe";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  if (S_ISBLK(st.st_mode)) return "a block device";
  return "not a device";
}

std::string not_a_terminal(const std::string& path, const std::string& what) {
  return path + " is not a terminal (" + what + ")";
}

std::string busy(const std::string& path, const SystemPaths& sys) {
  const int pid = lock_holder(path, sys);
  if (pid > 0) return path + ": port busy (held by PID " + std::to_string(pid) + ")";
  return path + ": port busy (held by another program)";
}

// The UNIX98 pty slaves (/dev/pts/N) are majors 136..143; masters 128..135; the legacy BSD
// slaves major 3. A master answers TIOCGPTN.
bool is_pty(const std::string& real, int fd) {
  if (starts_with(real, "/dev/pts/")) return true;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISCHR(st.st_mode)) {
    const unsigned maj = major(st.st_rdev);
    if ((maj >= 128 && maj <= 143) || maj == 3) return true;
  }
  unsigned n = 0;
  return ::ioctl(fd, TIOCGPTN, &n) == 0;
}

// The sysfs device of tty `name`, resolved ("" when it has none: a virtual console).
std::string sysfs_device(const std::string& name, const SystemPaths& sys) {
  const std::string link = sys.sysfs + "/class/tty/" + name + "/device";
  struct stat st {};
  if (::lstat(link.c_str(), &st) != 0) return {};
  return resolved(link);
}

// The first integer in the file at `path`.
bool read_int(const std::string& path, long& value) {
  std::ifstream in(path);
  if (!in) return false;
  in >> value;
  return !in.fail();
}

bool write_int(const std::string& path, long value) {
  std::ofstream out(path);
  if (!out) return false;
  out << value << '\n';
  out.flush();
  return !out.fail();
}

}  // namespace

Result<int, SerialError> open_exclusive(const std::string& path, bool set_exclusive,
                                        const SystemPaths& sys, std::string& why) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    const int e = errno;
    if (e == EISDIR) {
      why = not_a_terminal(path, "a directory");
      return fail(SerialError::kNotATerminal);
    }
    if (e == EBUSY) {  // TIOCEXCL set by the holder (root is not stopped by it)
      why = busy(path, sys);
      return fail(SerialError::kBusy);
    }
    why = "cannot open " + path + ": " + std::strerror(e);
    if (e == EACCES) why += " (is the user in the port's group, e.g. dialout?)";
    return fail(SerialError::kOpenFailed);
  }
  if (::isatty(fd) == 0) {
    struct stat st {};
    const std::string what = ::fstat(fd, &st) == 0 ? what_it_is(st) : "not a tty";
    close_retry(fd);
    why = not_a_terminal(path, what);
    return fail(SerialError::kNotATerminal);
  }
  int r = 0;
  do {
    r = ::flock(fd, LOCK_EX | LOCK_NB);
  } while (r != 0 && errno == EINTR);
  if (r != 0) {
    const int e = errno;
    close_retry(fd);
    if (e == EWOULDBLOCK) {
      why = busy(path, sys);
      return fail(SerialError::kBusy);
    }
    why = "cannot lock " + path + ": " + std::strerror(e);
    return fail(SerialError::kOpenFailed);
  }
  if (set_exclusive && ::ioctl(fd, TIOCEXCL) != 0) {
    const int e = errno;
    close_retry(fd);
    why = "cannot take " + path + " exclusively (TIOCEXCL): " + std::strerror(e);
    return fail(SerialError::kOpenFailed);
  }
  return fd;
}

PortKind classify(const std::string& path, int fd, const SystemPaths& sys) {
  const std::string real = resolved(path);
  if (is_pty(real, fd)) return PortKind::kPseudoTerminal;
  return classify_device(real, sys);
}

PortKind classify_device(const std::string& real_path, const SystemPaths& sys) {
  const std::string name = basename_of(real_path);
  if (starts_with(name, "ttyUSB") || starts_with(name, "ttyACM")) return PortKind::kUsbSerial;
  const std::string device = sysfs_device(name, sys);
  if (device.find("/usb") != std::string::npos) return PortKind::kUsbSerial;
  for (std::string_view uart : {"ttySAC", "ttyS", "ttyAMA", "ttymxc", "ttyO", "ttyHS", "ttyTHS",
                                "ttyPS", "ttyMSM", "ttyLP"}) {
    if (starts_with(name, uart)) return PortKind::kNativeUart;
  }
  return device.empty() ? PortKind::kOtherTerminal : PortKind::kNativeUart;
}

PortInfo usb_adapter_info(std::string_view name, const SystemPaths& sys) {
  PortInfo info;
  info.kind = PortKind::kUsbSerial;
  const std::string file =
      sys.sysfs + "/bus/usb-serial/devices/" + std::string(name) + "/latency_timer";
  long ms = 0;
  if (!read_int(file, ms)) {
    info.note = starts_with(name, "ttyACM") ? "a CDC-ACM device: no latency timer to set"
                                            : "no latency timer in sysfs (not an FTDI chip)";
    return info;
  }
  const long target = kLatencyTimerTarget.count();
  if (ms <= target) {
    info.extra_latency = std::chrono::milliseconds{ms};
    info.note = "latency timer " + std::to_string(ms) + " ms (" + file + ")";
    return info;
  }
  long now = ms;
  if (write_int(file, target) && read_int(file, now) && now <= target) {
    info.extra_latency = std::chrono::milliseconds{now};
    info.note = "latency timer lowered from " + std::to_string(ms) + " ms to " +
                std::to_string(now) + " ms (" + file + ")";
    return info;
  }
  info.extra_latency = std::chrono::milliseconds{now};
  info.note = "latency timer " + std::to_string(now) +
              " ms and not writable: every reply may wait that long, added to the reply "
              "deadline; lower it as root with `echo 1 > " +
              file + "` or install firmware/deploy/99-snake3-serial.rules";
  return info;
}

PortInfo describe(const std::string& path, int fd, const SystemPaths& sys) {
  const PortKind kind = classify(path, fd, sys);
  PortInfo info;
  info.kind = kind;
  switch (kind) {
    case PortKind::kUsbSerial:
      info = usb_adapter_info(basename_of(resolved(path)), sys);
      break;
    case PortKind::kPseudoTerminal:
      info.note = "another program on this host answers, its replies paced by the host's scheduler";
      break;
    case PortKind::kNativeUart:
      info.note = "no adapter between the UART and the bus";
      break;
    case PortKind::kOtherTerminal:
    case PortKind::kSimulated:
      info.note = "neither a UART, a USB adapter nor a pty";
      break;
  }
  info.driver_baud = line_rate(fd);
  return info;
}

std::uint32_t line_rate(int fd) {
  return custom_baud::get(fd);
}

int lock_holder(const std::string& path, const SystemPaths& sys) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  std::ostringstream key;
  key << std::hex;
  key.width(2);
  key.fill('0');
  key << major(st.st_dev) << ':';
  key.width(2);
  key << minor(st.st_dev) << ':' << std::dec << st.st_ino;
  std::ifstream locks(sys.proc + "/locks");
  std::string line;
  // "1: FLOCK  ADVISORY  WRITE 812 00:19:3 0 EOF" (device numbers in hex, inode in decimal).
  while (std::getline(locks, line)) {
    std::istringstream in(line);
    std::vector<std::string> t;
    for (std::string w; in >> w;) t.push_back(w);
    if (t.size() < 6 || t[1] != "FLOCK" || t[5] != key.str()) continue;
    return std::atoi(t[4].c_str());
  }
  return 0;
}

}  // namespace snake3::hal::tty
