#include "snake3/conformance/checks.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <utility>

#include "snake3/conformance/vectors.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::conformance {
namespace {

using std::chrono::microseconds;

constexpr std::uint8_t kBroadcast = 0xFE;
constexpr std::uint8_t kPing = 0x01, kRead = 0x02, kWrite = 0x03, kReset = 0x06;
// Not an instruction of Protocol 1.0 (PING..RESET are 1..6, SYNC_WRITE 0x83, BULK_READ 0x92).
constexpr std::uint8_t kUnknownInstruction = 0x09;
constexpr std::uint8_t kErrAngleLimit = 0x02, kErrRange = 0x08, kErrChecksum = 0x10,
                       kErrInstruction = 0x40;
// The rate every AX-12 is at after a RESET (Baud Rate register 1).
constexpr std::uint32_t kFactoryBps = 1'000'000;
constexpr std::uint8_t kTableBytes = 50;  // READ 0..49: the whole AX-12 control table

double us(hal::Nanos n) {
  return static_cast<double>(n.count()) / 1000.0;
}

Bytes packet(std::uint8_t id, std::uint8_t instruction, std::span<const std::uint8_t> params = {}) {
  Bytes p{0xFF, 0xFF, id, static_cast<std::uint8_t>(params.size() + 2), instruction};
  p.insert(p.end(), params.begin(), params.end());
  p.push_back(dxl::checksum(std::span<const std::uint8_t>(p).subspan(2)));
  return p;
}

// A status packet taken apart: whether it is well formed, and why not.
struct Status {
  bool ok = false;
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  Bytes params;
  std::string problem;  // empty when ok
};

Status decode(const Bytes& r) {
  Status s;
  if (r.empty()) {
    s.problem = "no reply";
  } else if (r.size() < 6 || r[0] != 0xFF || r[1] != 0xFF) {
    s.problem = "not a status packet";
  } else if (static_cast<std::size_t>(r[3]) + 4 != r.size()) {
    s.problem = "LEN " + std::to_string(r[3]) + " but " + std::to_string(r.size()) + " bytes";
  } else if (dxl::checksum(std::span<const std::uint8_t>(r).subspan(2, r.size() - 3)) != r.back()) {
    s.problem = "bad checksum";
  } else {
    s.ok = true;
    s.id = r[2];
    s.error = r[4];
    s.params.assign(r.begin() + 5, r.end() - 1);
  }
  return s;
}

// Every well-formed status packet in `r` (bytes between them skipped).
std::vector<Status> split(const Bytes& r) {
  std::vector<Status> out;
  for (std::size_t i = 0; i + 5 < r.size();) {
    if (r[i] != 0xFF || r[i + 1] != 0xFF || r[i + 2] == 0xFF) {
      ++i;
      continue;
    }
    const std::size_t n = static_cast<std::size_t>(r[i + 3]) + 4;
    if (i + n > r.size()) break;
    const Status s = decode(Bytes(r.begin() + static_cast<std::ptrdiff_t>(i),
                                  r.begin() + static_cast<std::ptrdiff_t>(i + n)));
    if (s.ok) {
      out.push_back(s);
      i += n;
    } else {
      ++i;
    }
  }
  return out;
}

// One request and what came back, with times.
struct Exchange {
  Bytes sent;
  Bytes received;  // echo removed
  bool echo_ok = true;
  hal::Nanos sent_at{0};  // write() returned
  // From just before write() to sent_at. A host that stalls here after the bytes left starts
  // the clock late, so the reply looks early by as much.
  hal::Nanos write_took{0};
  hal::Nanos last_at{0};  // the read that completed the reply (or the last byte heard)
  bool complete = false;  // a whole packet (by its LEN) came
};

class Runner {
 public:
  Runner(hal::SerialPort& port, hal::Clock& clock, const Options& o, Report& report)
      : port_(port), clock_(clock), o_(o), report_(report) {}

  void run();

 private:
  // Sends `p`; reads until a whole status packet has come (when `want_reply`) or until
  // `wait` has passed. Port failures stop the run (port_failed()).
  Exchange exchange(const Bytes& p, bool want_reply, hal::Nanos wait);
  Exchange exchange(const Bytes& p) { return exchange(p, true, o_.reply_wait); }
  [[nodiscard]] bool port_failed() const { return !report_.port_error.empty(); }

  void add(CheckResult r) {
    if (o_.on_result) o_.on_result(r);
    report_.checks.push_back(std::move(r));
  }
  CheckResult pass(std::string name, std::string detail = {}) {
    CheckResult r;
    r.name = std::move(name);
    r.detail = std::move(detail);
    return r;
  }
  CheckResult failed(std::string name, std::string detail, const Exchange& x) {
    CheckResult r;
    r.name = std::move(name);
    r.outcome = Outcome::kFail;
    r.detail = std::move(detail);
    r.sent = x.sent;
    r.received = x.received;
    return r;
  }
  CheckResult skipped(std::string name, std::string detail) {
    CheckResult r;
    r.name = std::move(name);
    r.outcome = Outcome::kSkip;
    r.detail = std::move(detail);
    return r;
  }

  // A READ of `count` bytes at `address` of `id`: the parameters, or nullopt (check `why`).
  std::optional<Bytes> read(std::uint8_t id, std::uint8_t address, std::uint8_t count,
                            Exchange* out = nullptr, std::string* why = nullptr);
  // A WRITE; `expect_reply` from the servo's status return level.
  Exchange write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) {
    Bytes params{address};
    params.insert(params.end(), data.begin(), data.end());
    return exchange(packet(id, kWrite, params), level_ >= 2, o_.reply_wait);
  }

  void discover();
  // Listens for Options::reply_wait and forgets what came: after an exchange that may still be
  // answered (a timeout), so that its late reply cannot be taken for the next one's.
  void settle();
  void check_vectors();
  void check_broadcast();
  void check_servo(std::uint8_t id);
  void check_ping(std::uint8_t id);
  bool check_table(std::uint8_t id);
  void check_repeated_reads(std::uint8_t id);
  void check_status_level(std::uint8_t id);
  void check_ram_write(std::uint8_t id);
  void check_range_error(std::uint8_t id);
  void check_bad_checksum(std::uint8_t id);
  void check_unknown_instruction(std::uint8_t id);
  void check_return_delay(std::uint8_t id);
  void check_gaps(std::uint8_t id);
  void check_id_change(std::uint8_t id);
  void check_baud_change(std::uint8_t id);
  void check_angle_limits(std::uint8_t id);
  void check_reset(std::uint8_t id);
  // The EEPROM registers a WRITE can change (ID .. Alarm Shutdown) whose value in `now` differs
  // from `want` (both whole tables), as "register 5 (Return Delay Time) reads 250, was 10".
  static std::vector<std::string> eeprom_differences(const Bytes& now, const Bytes& want,
                                                     const char* was);

  // The minimum and median latency of `n` exchanges of `request` whose well-formed reply has
  // `reply_bytes` bytes: the time from write() to the whole reply, less its wire time.
  struct Latency {
    hal::Nanos min{0}, median{0};
    int samples = 0, bad = 0;
    int stalled = 0;  // samples dropped: the host stalled in write() longer than the early margin
    Exchange example;
  };
  // Samples in rounds of Options::timing_samples (at most five) until the figure can be judged
  // (classify() is not kSkip): the minimum of more samples is more likely to meet a quiet host.
  // `offset` is taken off every sample (the gap check's PING latency).
  Latency latency(const Bytes& request, std::size_t reply_bytes, hal::Nanos offset,
                  hal::Nanos expected, std::optional<hal::Nanos> low, hal::Nanos high);
  [[nodiscard]] Outcome classify(const Latency& l, hal::Nanos expected,
                                 std::optional<hal::Nanos> low, hal::Nanos high) const;
  // Judges a timing figure: lower (none: no lower bound) and upper bound on `l.min`; spread =
  // median - min.
  CheckResult judge_timing(std::string name, const Latency& l, hal::Nanos expected,
                           std::optional<hal::Nanos> low, hal::Nanos high, const std::string& what);

  [[nodiscard]] hal::Nanos wire(std::size_t bytes) const {
    return hal::wire_time(bytes, port_.baud());
  }

  hal::SerialPort& port_;
  hal::Clock& clock_;
  const Options& o_;
  Report& report_;
  Bytes table_;                 // the control table of the servo being checked (50 bytes)
  std::uint8_t level_ = 2;      // its status return level
  hal::Nanos ping_latency_{0};  // its minimum PING latency (for the gap figure)
  bool unsettled_ = false;      // the last exchange may still be answered (see settle())
  bool discovering_ = false;    // discover() settles once, at its end
  // How late this host wakes from a sleep (median of 20): 0 on simulated time.
  hal::Nanos wake_{0};
  static constexpr hal::Nanos kQuietWake = std::chrono::microseconds{100};
  void measure_wake();
};

void Runner::measure_wake() {
  std::vector<hal::Nanos> late;
  for (int i = 0; i < 20; ++i) {
    const hal::Nanos want = clock_.now() + std::chrono::microseconds{200};
    clock_.sleep_until(want);
    late.push_back(clock_.now() - want);
  }
  std::sort(late.begin(), late.end());
  wake_ = late[late.size() / 2];
  report_.host_wake = wake_;
}

void Runner::settle() {
  unsettled_ = false;
  std::array<std::uint8_t, 256> buf{};
  const hal::Nanos deadline = clock_.now() + o_.reply_wait;
  for (;;) {
    const auto n = port_.read(buf, deadline);
    if (!n) {
      report_.port_error = std::string(hal::to_string(n.error()));
      return;
    }
    if (*n == 0) return;
  }
}

Exchange Runner::exchange(const Bytes& p, bool want_reply, hal::Nanos wait) {
  Exchange x;
  x.sent = p;
  if (port_failed()) return x;
  if (unsettled_ && !discovering_) settle();
  if (auto s = port_.flush_input(); !s) {
    report_.port_error = std::string(hal::to_string(s.error()));
    return x;
  }
  const hal::Nanos before = clock_.now();
  const auto w = port_.write(p);
  x.sent_at = clock_.now();
  x.write_took = x.sent_at - before;
  if (!w || *w != p.size()) {
    report_.port_error = w ? "short write" : std::string(hal::to_string(w.error()));
    return x;
  }
  const hal::Nanos deadline = x.sent_at + wire(p.size()) + wait;
  Bytes heard;
  std::array<std::uint8_t, 256> buf{};
  const std::size_t echo = o_.echo ? p.size() : 0;
  for (;;) {
    const auto n = port_.read(buf, deadline);
    if (!n) {
      report_.port_error = std::string(hal::to_string(n.error()));
      break;
    }
    if (*n == 0) break;
    heard.insert(heard.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
    x.last_at = clock_.now();
    if (want_reply && heard.size() >= echo + 4) {
      // The reply starts at the first FF FF after the echo.
      const auto body = std::span<const std::uint8_t>(heard).subspan(echo);
      if (body[0] == 0xFF && body[1] == 0xFF &&
          body.size() >= static_cast<std::size_t>(body[3]) + 4) {
        x.complete = true;
        break;
      }
    }
  }
  // A reply awaited and not (wholly) come may still come: settle before the next exchange.
  unsettled_ = want_reply && !x.complete;
  if (echo > 0) {
    x.echo_ok = heard.size() >= echo && std::equal(p.begin(), p.end(), heard.begin());
    if (x.echo_ok) {
      heard.erase(heard.begin(), heard.begin() + static_cast<std::ptrdiff_t>(echo));
    }
  }
  x.received = std::move(heard);
  return x;
}

std::optional<Bytes> Runner::read(std::uint8_t id, std::uint8_t address, std::uint8_t count,
                                  Exchange* out, std::string* why) {
  const std::array<std::uint8_t, 2> params{address, count};
  Exchange x = exchange(packet(id, kRead, params));
  const Status s = decode(x.received);
  std::optional<Bytes> result;
  std::string problem;
  if (!x.echo_ok) {
    problem = "echo mismatch";
  } else if (!s.ok) {
    problem = s.problem;
  } else if (s.id != id) {
    problem = "reply from ID " + std::to_string(s.id);
  } else if (s.params.size() != count) {
    problem =
        std::to_string(s.params.size()) + " parameters for a READ of " + std::to_string(count);
  } else if ((s.error & 0x80U) != 0) {
    problem = "reserved error bit 7 set";
  } else {
    result = s.params;
  }
  if (why != nullptr) *why = problem;
  if (out != nullptr) *out = std::move(x);
  return result;
}

void Runner::discover() {
  // Two passes. The first waits briefly (an absent ID is the normal case over 1-253); the second
  // goes over the IDs still silent, with the whole reply_wait when they are few (at most 16),
  // a fifth of it when nothing answered at all, so a responder slow now and then (a loaded
  // host's pty, a process just launched) is not taken for absent. A late reply heard in a later
  // ID's window counts for the ID it comes from. Any well-formed status counts as found; the PING
  // check judges the rest.
  const auto listed = [&](std::uint8_t id) {
    return std::find(o_.ids.begin(), o_.ids.end(), id) != o_.ids.end();
  };
  const auto found = [&](std::uint8_t id) {
    return std::find(report_.found.begin(), report_.found.end(), id) != report_.found.end();
  };
  discovering_ = true;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t silent = o_.ids.size() - report_.found.size();
    hal::Nanos wait = o_.discovery_wait;
    if (pass == 1 && silent <= 16) {
      wait = o_.reply_wait;
    } else if (pass == 1 && report_.found.empty()) {
      wait = std::max(wait, o_.reply_wait / 5);  // 20 ms an ID: 5 s over 1-253
    }
    wait += o_.link_latency;
    for (std::uint8_t id : o_.ids) {
      if (port_failed()) return;
      if (found(id)) continue;
      const Exchange x = exchange(packet(id, kPing), true, wait);
      for (const Status& s : split(x.received)) {
        if (listed(s.id) && !found(s.id)) report_.found.push_back(s.id);
      }
    }
  }
  std::sort(report_.found.begin(), report_.found.end());
  discovering_ = false;
  settle();  // a late reply to the last PINGs must not answer the first check
}

void Runner::check_ping(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": PING reply";
  const Exchange x = exchange(packet(id, kPing));
  const Status s = decode(x.received);
  if (!x.echo_ok) return add(failed(name, "the echo is not the bytes sent", x));
  if (!s.ok) return add(failed(name, s.problem, x));
  if (s.id != id) return add(failed(name, "reply from ID " + std::to_string(s.id), x));
  if (!s.params.empty()) return add(failed(name, "parameters in a PING reply", x));
  if ((s.error & (0x80U | kErrChecksum | kErrInstruction | kErrRange)) != 0) {
    return add(failed(name, "error bits of a bad request set for a good PING", x));
  }
  add(pass(name));
}

bool Runner::check_table(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": READ of the whole control table";
  Exchange x;
  std::string why;
  const auto t = read(id, 0, kTableBytes, &x, &why);
  if (!t) {
    add(failed(name, why, x));
    return false;
  }
  table_ = *t;
  level_ = table_[dxl::kStatusReturnLevel.address];
  // Every register within its range (the manual's), and the model an AX-12's.
  std::string bad;
  for (const auto& r : dxl::kAx12Table) {
    std::uint16_t v = table_[r.address];
    if (r.size == 2) v = static_cast<std::uint16_t>(v | (table_[r.address + 1U] << 8U));
    if (v < r.min || v > r.max) {
      bad += (bad.empty() ? "" : ", ") + std::string(r.name) + " = " + std::to_string(v);
    }
  }
  if (table_[dxl::kId.address] != id) {
    bad += (bad.empty() ? "" : ", ") + std::string("ID register = ") +
           std::to_string(table_[dxl::kId.address]);
  }
  if (!bad.empty()) {
    add(failed(name, "outside the manual's range: " + bad, x));
    return true;
  }
  const unsigned model =
      static_cast<unsigned>(table_[0]) | (static_cast<unsigned>(table_[1]) << 8U);
  CheckResult r =
      pass(name, "model " + std::to_string(model) + ", firmware " + std::to_string(table_[2]) +
                     ", status return level " + std::to_string(level_) + ", return delay " +
                     std::to_string(2 * table_[dxl::kReturnDelayTime.address]) + " us");
  add(std::move(r));
  return true;
}

void Runner::check_repeated_reads(std::uint8_t id) {
  const int n = o_.repeated_reads;
  const std::string name = "id " + std::to_string(id) + ": " + std::to_string(n) +
                           " READs (36, 6), every reply well formed";
  int bad = 0;
  Exchange first_bad;
  std::string why_first;
  for (int i = 0; i < n && !port_failed(); ++i) {
    Exchange x;
    std::string why;
    if (!read(id, dxl::kPresentPosition.address, 6, &x, &why)) {
      if (bad++ == 0) {
        first_bad = std::move(x);
        why_first = why;
      }
    }
  }
  if (bad > 0) {
    CheckResult r = failed(name,
                           std::to_string(bad) + " of " + std::to_string(n) +
                               " replies wrong, the first: " + why_first,
                           first_bad);
    r.figures.push_back({"bad replies", static_cast<double>(bad), ""});
    return add(std::move(r));
  }
  add(pass(name));
}

void Runner::check_status_level(std::uint8_t id) {
  const std::string name =
      "id " + std::to_string(id) + ": status return level " + std::to_string(level_) + " honoured";
  if (level_ > 2) return add(skipped(name, "register 16 holds no level the manual defines"));
  // READ replies at levels 1 and 2 (it answered the table's READ, so the level is not 0
  // unless the register lies); a WRITE (LED to its own value: nothing changes) only at 2.
  const std::uint8_t led = table_[dxl::kLed.address];
  const std::array<std::uint8_t, 2> params{dxl::kLed.address, led};
  const Exchange w = exchange(packet(id, kWrite, params), true, o_.reply_wait);
  const bool replied = !w.received.empty();
  if (replied != (level_ >= 2)) {
    return add(failed(name,
                      level_ >= 2 ? "no reply to a WRITE at level 2"
                                  : "a reply to a WRITE at level " + std::to_string(level_),
                      w));
  }
  if (replied) {
    const Status s = decode(w.received);
    if (!s.ok || s.id != id || !s.params.empty()) {
      return add(failed(name, s.ok ? "a WRITE's reply is not an empty status" : s.problem, w));
    }
  }
  add(pass(name, level_ >= 2 ? "READ and WRITE answered" : "READ answered, WRITE silent"));
}

void Runner::check_ram_write(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": RAM WRITE (LED) read back, restored";
  const std::uint8_t led = table_[dxl::kLed.address];
  const std::uint8_t other = led == 0 ? 1 : 0;
  const std::array<std::uint8_t, 1> v{other};
  const Exchange w = write(id, dxl::kLed.address, v);
  if (level_ >= 2) {
    const Status s = decode(w.received);
    if (!s.ok || s.id != id || s.error != 0) {
      return add(failed(name, s.ok ? "the WRITE's status has error bits set" : s.problem, w));
    }
  }
  Exchange x;
  std::string why;
  const auto got = read(id, dxl::kLed.address, 1, &x, &why);
  const std::array<std::uint8_t, 1> back{led};
  (void)write(id, dxl::kLed.address, back);
  const auto restored = read(id, dxl::kLed.address, 1);
  if (!got) return add(failed(name, why, x));
  if ((*got)[0] != other) {
    return add(failed(
        name, "LED reads " + std::to_string((*got)[0]) + " after writing " + std::to_string(other),
        x));
  }
  if (!restored || (*restored)[0] != led) {
    return add(failed(name, "LED not restored to " + std::to_string(led), x));
  }
  add(pass(name));
}

void Runner::check_range_error(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": WRITE out of range refused";
  // LED is 0..1: 2 must be refused (Range error, bit 3) and change nothing.
  const std::array<std::uint8_t, 1> v{2};
  const Exchange w = write(id, dxl::kLed.address, v);
  const auto after = read(id, dxl::kLed.address, 1);
  if (level_ >= 2) {
    const Status s = decode(w.received);
    if (!s.ok) return add(failed(name, s.problem, w));
    if ((s.error & kErrRange) == 0) return add(failed(name, "no Range error bit (0x08)", w));
  }
  if (!after || (*after)[0] != table_[dxl::kLed.address]) {
    const std::array<std::uint8_t, 1> back{table_[dxl::kLed.address]};
    (void)write(id, dxl::kLed.address, back);
    return add(failed(name, "the value was taken", w));
  }
  add(pass(name, level_ >= 2 ? "Range error" : "not taken (no reply at this level)"));
}

void Runner::check_bad_checksum(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": packet with a bad checksum not executed";
  const std::uint8_t led = table_[dxl::kLed.address];
  const std::array<std::uint8_t, 2> params{dxl::kLed.address, static_cast<std::uint8_t>(led ^ 1U)};
  Bytes p = packet(id, kWrite, params);
  p.back() = static_cast<std::uint8_t>(p.back() ^ 0x5AU);
  const Exchange x = exchange(p, true, o_.reply_wait);
  const auto after = read(id, dxl::kLed.address, 1);
  if (!after || (*after)[0] != led) {
    const std::array<std::uint8_t, 1> back{led};
    (void)write(id, dxl::kLed.address, back);
    return add(failed(name, "the WRITE was executed", x));
  }
  // Silence, or a status with the Checksum error bit (bit 4): both refuse the packet.
  if (x.received.empty()) return add(pass(name, "no reply"));
  const Status s = decode(x.received);
  if (!s.ok) return add(failed(name, "reply: " + s.problem, x));
  if ((s.error & kErrChecksum) == 0)
    return add(failed(name, "a reply without the Checksum error bit (0x10)", x));
  add(pass(name, "Checksum error"));
}

void Runner::check_unknown_instruction(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": unknown instruction 0x09 refused";
  const Exchange x = exchange(packet(id, kUnknownInstruction), true, o_.reply_wait);
  if (level_ < 2) {
    // Only PING (and READ at level 1) is answered below level 2.
    if (!x.received.empty())
      return add(failed(name, "a reply at status return level " + std::to_string(level_), x));
    return add(pass(name, "no reply (status return level " + std::to_string(level_) + ")"));
  }
  const Status s = decode(x.received);
  if (!s.ok) return add(failed(name, s.problem, x));
  if (s.id != id) return add(failed(name, "reply from ID " + std::to_string(s.id), x));
  if ((s.error & kErrInstruction) == 0)
    return add(failed(name, "no Instruction error bit (0x40)", x));
  add(pass(name, "Instruction error"));
}

void Runner::check_broadcast() {
  const std::array<std::uint8_t, 2> params{dxl::kPresentTemperature.address, 1};
  const std::pair<const char*, Bytes> requests[] = {
      {"broadcast READ: no reply", packet(kBroadcast, kRead, params)},
      {"broadcast PING: no reply", packet(kBroadcast, kPing)},
  };
  for (const auto& [name, p] : requests) {
    const Exchange x = exchange(p, false, o_.reply_wait);
    if (port_failed()) return;
    if (!x.echo_ok) {
      add(failed(name, "the echo is not the bytes sent", x));
    } else if (!x.received.empty()) {
      add(failed(name, "the manual: every servo executes a broadcast and none replies", x));
    } else {
      add(pass(name, "silent for " + std::to_string(o_.reply_wait.count() / 1'000'000) + " ms"));
    }
  }
}

Runner::Latency Runner::latency(const Bytes& request, std::size_t reply_bytes, hal::Nanos offset,
                                hal::Nanos expected, std::optional<hal::Nanos> low,
                                hal::Nanos high) {
  Latency l;
  std::vector<hal::Nanos> v;
  for (int round = 0; round < 5 && !port_failed(); ++round) {
    for (int i = 0; i < o_.timing_samples && !port_failed(); ++i) {
      Exchange x = exchange(request);
      if (!x.complete || !x.echo_ok || x.received.size() != reply_bytes || !decode(x.received).ok) {
        ++l.bad;  // byte-level faults are the byte-level checks' business
        continue;
      }
      // A check with an early bound cannot tell a servo that ignores its return delay from a
      // clock started late: a sample whose write() took longer than that bound's margin is
      // dropped (counted, and said in the report when no sample is left).
      if (low && x.write_took > expected - *low) {
        ++l.stalled;
        continue;
      }
      v.push_back(x.last_at - x.sent_at - wire(reply_bytes) - offset);
      if (l.samples++ == 0) l.example = std::move(x);
    }
    if (!v.empty()) {
      std::sort(v.begin(), v.end());
      l.min = v.front();
      l.median = v[v.size() / 2];
    }
    if (classify(l, expected, low, high) != Outcome::kSkip) break;
  }
  return l;
}

Outcome Runner::classify(const Latency& l, hal::Nanos expected, std::optional<hal::Nanos> low,
                         hal::Nanos high) const {
  if (l.samples == 0) return l.stalled > 0 ? Outcome::kSkip : Outcome::kFail;
  if (low && l.min < *low) return Outcome::kFail;  // a host never makes a reply early
  // Samples spread wider than the tolerance: the host's noise hides what the servo does.
  const bool noisy = l.median - l.min > high - expected;
  // Late on a host that wakes late, spreads its samples, or stalled in most writes (an emulated
  // one): the host's figure, not the servo's.
  if (l.min > high) {
    return noisy || wake_ > kQuietWake || l.stalled > l.samples ? Outcome::kSkip : Outcome::kFail;
  }
  return noisy ? Outcome::kSkip : Outcome::kPass;
}

CheckResult Runner::judge_timing(std::string name, const Latency& l, hal::Nanos expected,
                                 std::optional<hal::Nanos> low, hal::Nanos high,
                                 const std::string& what) {
  CheckResult r;
  r.name = std::move(name);
  r.timing = true;
  if (l.samples == 0 && l.stalled > 0) {
    r.outcome = Outcome::kSkip;
    r.detail = "host too slow to judge: in each of " + std::to_string(l.stalled) +
               " exchanges the host stalled in write() longer than the " +
               std::to_string(static_cast<long long>(us(low ? expected - *low : expected))) +
               " us a reply may come early";
    return r;
  }
  if (l.samples == 0) {
    r.outcome = Outcome::kFail;
    r.detail = "no well-formed reply in " + std::to_string(o_.timing_samples) + " exchanges";
    return r;
  }
  r.sent = l.example.sent;
  r.received = l.example.received;
  r.figures = {{"min", us(l.min), "us"},
               {"median", us(l.median), "us"},
               {"expected", us(expected), "us"},
               {"allowed up to", us(high), "us"},
               {"host wake-up", us(wake_), "us"},
               {"samples", static_cast<double>(l.samples), ""},
               {"dropped: write() stalled", static_cast<double>(l.stalled), ""}};
  if (low) r.figures.insert(r.figures.begin() + 3, Figure{"allowed from", us(*low), "us"});
  char buf[240];
  r.outcome = classify(l, expected, low, high);
  const hal::Nanos spread = l.median - l.min;
  if (r.outcome == Outcome::kFail && low && l.min < *low) {
    std::snprintf(buf, sizeof buf, "%s %.0f us, earlier than the %.0f us allowed", what.c_str(),
                  us(l.min), us(*low));
  } else if (r.outcome == Outcome::kFail) {
    std::snprintf(buf, sizeof buf, "%s %.0f us, later than the %.0f us allowed", what.c_str(),
                  us(l.min), us(high));
  } else if (r.outcome == Outcome::kSkip) {
    std::snprintf(buf, sizeof buf,
                  "host too slow to judge: %s %.0f us (allowed up to %.0f us), but this host "
                  "wakes %.0f us late and %d samples spread by %.0f us",
                  what.c_str(), us(l.min), us(high), us(wake_), l.samples, us(spread));
  } else if (low) {
    std::snprintf(buf, sizeof buf, "%s %.0f us (%.0f..%.0f us allowed)", what.c_str(), us(l.min),
                  us(*low), us(high));
  } else {
    std::snprintf(buf, sizeof buf, "%s %.0f us (at most %.0f us allowed)", what.c_str(), us(l.min),
                  us(high));
  }
  r.detail = buf;
  return r;
}

void Runner::check_return_delay(std::uint8_t id) {
  const std::uint8_t reg = table_[dxl::kReturnDelayTime.address];
  const hal::Nanos expected = microseconds{2 * reg};
  // Early: 5 % + 20 us of the servo's own clock and the measurement's resolution. Late: the OS
  // and the link (the request's wire time counts: the clock starts when write() returns).
  const hal::Nanos low = expected - expected / 20 - microseconds{20};
  const hal::Nanos high =
      expected + expected / 20 + microseconds{20} + wire(6) + o_.os_latency + o_.link_latency;
  const Latency l = latency(packet(id, kPing), 6, hal::Nanos{0}, expected, low, high);
  ping_latency_ = l.min;
  add(judge_timing(
      "id " + std::to_string(id) + ": return delay kept (register " + std::to_string(reg) + ")", l,
      expected, low, high, "reply latency"));
}

void Runner::check_gaps(std::uint8_t id) {
  // A READ of the whole table: a 56-byte reply. Its latency beyond the wire time and the
  // PING's latency is the sum of the gaps between its bytes (the servo is as slow to start
  // either reply).
  const std::array<std::uint8_t, 2> params{0, kTableBytes};
  const std::string name = "id " + std::to_string(id) + ": reply bytes back to back";
  // Allowed: 5 byte times in all over 55 gaps, + 20 us; and the OS's spread.
  const hal::Nanos high = wire(5) + microseconds{20} + o_.os_latency / 2;
  // The gaps: each sample less the PING's minimum latency.
  const Latency l = latency(packet(id, kRead, params), kTableBytes + 6U, ping_latency_,
                            hal::Nanos{0}, std::nullopt, high);
  add(judge_timing(name, l, hal::Nanos{0}, std::nullopt, high, "gaps in all"));
}

void Runner::check_id_change(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": EEPROM WRITE of the ID, restored";
  // A free ID: the highest that nothing answers.
  std::uint8_t spare = 0;
  for (int c = 253; c > 0; --c) {
    const auto cand = static_cast<std::uint8_t>(c);
    if (std::find(report_.found.begin(), report_.found.end(), cand) != report_.found.end())
      continue;
    if (exchange(packet(cand, kPing)).received.empty()) {
      spare = cand;
      break;
    }
  }
  if (spare == 0) return add(skipped(name, "no free ID on the chain"));
  const std::array<std::uint8_t, 1> to_spare{spare};
  const Exchange w = write(id, dxl::kId.address, to_spare);
  const Exchange at_new = exchange(packet(spare, kPing));
  const Exchange at_old = exchange(packet(id, kPing));
  const auto reg = read(spare, dxl::kId.address, 1);
  // Back, whatever happened, then read back.
  const std::array<std::uint8_t, 1> to_old{id};
  (void)write(spare, dxl::kId.address, to_old);
  const auto back = read(id, dxl::kId.address, 1);
  const bool restored = back && (*back)[0] == id && exchange(packet(spare, kPing)).received.empty();
  std::string problem;
  const Exchange* shown = &w;
  if (!decode(at_new.received).ok) {
    problem = "no reply at the new ID " + std::to_string(spare);
    shown = &at_new;
  } else if (!at_old.received.empty()) {
    problem = "still answers at the old ID";
    shown = &at_old;
  } else if (!reg || (*reg)[0] != spare) {
    problem = "the ID register does not read back " + std::to_string(spare);
  }
  if (!restored) {
    problem += std::string(problem.empty() ? "" : "; ") + "NOT RESTORED: the servo may now be ID " +
               std::to_string(spare) + " (write register 3 back to " + std::to_string(id) + ")";
  }
  if (!problem.empty()) return add(failed(name, problem, *shown));
  add(pass(name, "to " + std::to_string(spare) + " and back, read back"));
}

void Runner::check_baud_change(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": EEPROM WRITE of the baud, restored";
  const std::uint32_t bps0 = port_.baud();
  const std::uint8_t reg0 = table_[dxl::kBaudRate.address];
  std::vector<std::uint32_t> candidates = o_.bauds;
  if (candidates.empty()) candidates = {500'000, 1'000'000, 115'200, 57'600};
  std::uint32_t bps1 = 0;
  std::uint8_t reg1 = 0;
  for (auto c : candidates) {
    const auto r = dxl::ax12_baud(c);
    if (!r || r->value == reg0) continue;
    if (!port_.set_baud(c)) continue;  // the port cannot do this rate
    (void)port_.set_baud(bps0);
    bps1 = c;
    reg1 = r->value;
    break;
  }
  if (bps1 == 0) return add(skipped(name, "the port sets no other AX-12 rate"));
  const std::array<std::uint8_t, 1> to1{reg1};
  Exchange w = write(id, dxl::kBaudRate.address, to1);  // its reply may come at either rate
  (void)port_.set_baud(bps1);
  const Exchange at1 = exchange(packet(id, kPing));
  const auto reg = read(id, dxl::kBaudRate.address, 1);
  const std::array<std::uint8_t, 1> to0{reg0};
  (void)write(id, dxl::kBaudRate.address, to0);
  (void)port_.set_baud(bps0);
  auto back = read(id, dxl::kBaudRate.address, 1);
  if (!back) {
    // The write back may have been lost: once more from the new rate.
    (void)port_.set_baud(bps1);
    (void)write(id, dxl::kBaudRate.address, to0);
    (void)port_.set_baud(bps0);
    back = read(id, dxl::kBaudRate.address, 1);
  }
  std::string problem;
  const Exchange* shown = &w;
  if (!decode(at1.received).ok) {
    problem = "no PING reply at " + std::to_string(bps1) +
              " bps after writing register 4 = " + std::to_string(reg1);
    shown = &at1;
  } else if (!reg || (*reg)[0] != reg1) {
    problem = "register 4 does not read back " + std::to_string(reg1);
  }
  if (!back || (*back)[0] != reg0) {
    problem += std::string(problem.empty() ? "" : "; ") + "NOT RESTORED: no reply at " +
               std::to_string(bps0) + " bps (the servo may be at " + std::to_string(bps1) +
               " bps, register 4 = " + std::to_string(reg1) + ")";
  }
  if (!problem.empty()) return add(failed(name, problem, *shown));
  add(pass(name,
           std::to_string(bps1) + " bps and back to " + std::to_string(bps0) + ", read back"));
}

namespace {

std::uint16_t u16_at(const Bytes& t, std::uint8_t a) {
  return static_cast<std::uint16_t>(t[a] | (t[a + 1U] << 8U));
}

std::array<std::uint8_t, 2> le16(std::uint16_t v) {
  return {dxl::lo_byte(v), dxl::hi_byte(v)};
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

std::vector<std::string> Runner::eeprom_differences(const Bytes& now, const Bytes& want,
                                                    const char* was) {
  std::vector<std::string> out;
  for (const auto& r : dxl::kAx12Table) {
    if (r.area != dxl::Area::kEeprom || !r.writable()) continue;
    const std::uint16_t a = r.size == 2 ? u16_at(now, r.address) : now[r.address];
    const std::uint16_t b = r.size == 2 ? u16_at(want, r.address) : want[r.address];
    if (a != b) {
      out.push_back("register " + std::to_string(r.address) + " (" + std::string(r.name) +
                    ") reads " + std::to_string(a) + ", " + was + " " + std::to_string(b));
    }
  }
  return out;
}

void Runner::check_angle_limits(std::uint8_t id) {
  const std::string name =
      "id " + std::to_string(id) + ": EEPROM WRITE of the angle limits, restored";
  // The table as it is now (the ID and baud checks have been and gone).
  std::string why;
  const auto t0 = read(id, 0, kTableBytes, nullptr, &why);
  if (!t0) return add(skipped(name, "the control table could not be read: " + why));
  const std::uint16_t cw0 = u16_at(*t0, dxl::kCwAngleLimit.address);
  const std::uint16_t ccw0 = u16_at(*t0, dxl::kCcwAngleLimit.address);
  const std::uint16_t goal0 = u16_at(*t0, dxl::kGoalPosition.address);
  const std::uint16_t pos =
      std::min<std::uint16_t>(u16_at(*t0, dxl::kPresentPosition.address), 1023);
  if ((*t0)[dxl::kTorqueEnable.address] != 0) {
    return add(skipped(name, "torque is on: a goal outside the limits could move the servo"));
  }
  // A pair 8 units wide around where the servo stands (so that nothing moves more than a few
  // units even if a goal write turned torque on), other than the pair it has.
  std::uint16_t cw1 = pos >= 4 ? static_cast<std::uint16_t>(pos - 4) : 0;
  if (cw1 > 1015) cw1 = 1015;
  std::uint16_t ccw1 = static_cast<std::uint16_t>(cw1 + 8);
  if (cw1 == cw0 && ccw1 == ccw0) ccw1 = static_cast<std::uint16_t>(ccw1 - 1);
  // A goal 4 units outside them.
  const std::uint16_t outside =
      cw1 >= 4 ? static_cast<std::uint16_t>(cw1 - 4) : static_cast<std::uint16_t>(ccw1 + 4);
  const auto limits1 = le16(cw1), limits1b = le16(ccw1);
  const std::array<std::uint8_t, 4> new_limits{limits1[0], limits1[1], limits1b[0], limits1b[1]};
  const std::array<std::uint8_t, 4> old_limits{(*t0)[6], (*t0)[7], (*t0)[8], (*t0)[9]};

  std::string problem;
  const Exchange w = write(id, dxl::kCwAngleLimit.address, new_limits);
  const Exchange* shown = &w;
  const auto rb = read(id, dxl::kCwAngleLimit.address, 4);
  Exchange wg;
  Exchange st;  // the status that carries the Angle Limit bit
  std::string outcome;
  if (level_ >= 2 && (decode(w.received).error & kErrRange) != 0) {
    problem = "the angle limits WRITE was refused (Range error)";
  } else if (!rb || !std::equal(new_limits.begin(), new_limits.end(), rb->begin())) {
    problem =
        "the angle limits do not read back " + std::to_string(cw1) + ".." + std::to_string(ccw1);
  } else {
    const auto g = le16(outside);
    wg = write(id, dxl::kGoalPosition.address, g);
    shown = &wg;
    // The Angle Limit bit: in the WRITE's status, or (no status at this level) a PING's.
    st = level_ >= 2 ? wg : exchange(packet(id, kPing));
    shown = &st;
    const Status s = decode(st.received);
    const auto goal = read(id, dxl::kGoalPosition.address, 2);
    if (!s.ok) {
      problem = "goal " + std::to_string(outside) + " outside " + std::to_string(cw1) + ".." +
                std::to_string(ccw1) + ": " + s.problem;
    } else if ((s.error & kErrAngleLimit) == 0) {
      problem = "goal " + std::to_string(outside) + " outside " + std::to_string(cw1) + ".." +
                std::to_string(ccw1) + " without the Angle Limit error (bit 1)";
    } else if (!goal) {
      problem = "Goal Position could not be read after the goal outside the limits";
    } else if (u16_at(Bytes{(*goal)[0], (*goal)[1]}, 0) == outside) {
      outcome = "Angle Limit error, the goal kept (the servo stops at the limit)";
    } else if (u16_at(Bytes{(*goal)[0], (*goal)[1]}, 0) == goal0) {
      outcome = "Angle Limit error, the goal refused";
    } else {
      problem = "Goal Position reads " + std::to_string(u16_at(Bytes{(*goal)[0], (*goal)[1]}, 0)) +
                ", neither the goal written (" + std::to_string(outside) +
                ") nor the one before (" + std::to_string(goal0) + ")";
    }
  }
  // Back: the goal, torque off (a goal write turns it on in some firmware; it was off), the
  // limits; then read back.
  const auto g0 = le16(goal0);
  (void)write(id, dxl::kGoalPosition.address, g0);
  const std::array<std::uint8_t, 1> off{0};
  (void)write(id, dxl::kTorqueEnable.address, off);
  (void)write(id, dxl::kCwAngleLimit.address, old_limits);
  const auto t1 = read(id, 0, kTableBytes);
  std::vector<std::string> left;
  if (!t1) {
    left.push_back("the control table could not be read back");
  } else {
    left = eeprom_differences(*t1, *t0, "was");
    if (u16_at(*t1, dxl::kGoalPosition.address) != goal0) {
      left.push_back("Goal Position reads " +
                     std::to_string(u16_at(*t1, dxl::kGoalPosition.address)) + ", was " +
                     std::to_string(goal0));
    }
    if ((*t1)[dxl::kTorqueEnable.address] != 0) left.push_back("torque is on, was off");
  }
  if (!left.empty()) {
    problem += std::string(problem.empty() ? "" : "; ") + "NOT RESTORED: " + joined(left);
  }
  if (!problem.empty()) return add(failed(name, problem, *shown));
  add(pass(name, "limits " + std::to_string(cw1) + ".." + std::to_string(ccw1) +
                     " read back, goal " + std::to_string(outside) + ": " + outcome + "; limits " +
                     std::to_string(cw0) + ".." + std::to_string(ccw0) + " and goal " +
                     std::to_string(goal0) + " restored, read back"));
}

void Runner::check_reset(std::uint8_t id) {
  const std::string name = "id " + std::to_string(id) + ": RESET to factory settings, restored";
  const bool one_taken =
      id != 1 && std::find(report_.found.begin(), report_.found.end(), 1) != report_.found.end();
  if (one_taken) {
    return add(skipped(name, "ID 1 answers already: a servo reset to ID 1 would collide with it"));
  }
  const std::uint32_t bps0 = port_.baud();
  if (bps0 != kFactoryBps) {
    if (!port_.set_baud(kFactoryBps)) {
      return add(skipped(name, "the port cannot set 1000000 bps, the rate a reset servo is at"));
    }
    const Exchange other = exchange(packet(1, kPing));
    (void)port_.set_baud(bps0);
    if (!other.received.empty()) {
      return add(skipped(name,
                         "something answers ID 1 at 1000000 bps: a servo reset to ID 1 "
                         "there would collide with it"));
    }
  }
  std::string why;
  const auto t0 = read(id, 0, kTableBytes, nullptr, &why);
  if (!t0) return add(skipped(name, "the control table could not be read: " + why));
  const std::uint8_t level0 = (*t0)[dxl::kStatusReturnLevel.address];
  const std::uint8_t baud0 = (*t0)[dxl::kBaudRate.address];

  // The reset: its status (level 2) comes from the old ID at the old rate.
  const Exchange r = exchange(packet(id, kReset), level_ >= 2, o_.reply_wait);
  if (bps0 != kFactoryBps) (void)port_.set_baud(kFactoryBps);
  level_ = 2;
  const Exchange at1 = exchange(packet(1, kPing));
  std::string problem;
  const Exchange* shown = &r;
  std::vector<std::string> not_factory;
  const auto t1 = decode(at1.received).ok ? read(1, 0, kTableBytes) : std::nullopt;
  if (!decode(at1.received).ok) {
    problem = "no PING reply at ID 1, 1000000 bps after RESET";
    shown = &at1;
  } else if (!t1) {
    problem = "the control table of ID 1 could not be read after RESET";
    shown = &at1;
  } else {
    for (const auto& reg : dxl::kAx12Table) {
      if (reg.area != dxl::Area::kEeprom || !reg.writable() || !reg.has_default) continue;
      const std::uint16_t v = reg.size == 2 ? u16_at(*t1, reg.address) : (*t1)[reg.address];
      if (v != reg.default_value) {
        not_factory.push_back("register " + std::to_string(reg.address) + " (" +
                              std::string(reg.name) + ") reads " + std::to_string(v) +
                              ", factory " + std::to_string(reg.default_value));
      }
    }
    if (!not_factory.empty()) problem = "not factory after RESET: " + joined(not_factory);
  }
  // Back, from wherever it is (ID 1 at 1 Mbps, the others' values factory): what differs, then
  // the ID, the status return level, the baud last; then the whole table read back at the old
  // ID and rate.
  const auto restore_block = [&](std::uint8_t from, std::uint8_t to) {
    if (t1 && std::equal(t0->begin() + from, t0->begin() + to + 1, t1->begin() + from)) return;
    (void)write(
        1, from,
        std::span<const std::uint8_t>(t0->data() + from, static_cast<std::size_t>(to - from + 1)));
  };
  restore_block(dxl::kReturnDelayTime.address, dxl::kReturnDelayTime.address);
  restore_block(dxl::kCwAngleLimit.address, dxl::kCcwAngleLimit.last_address());
  restore_block(dxl::kHighestLimitTemperature.address, dxl::kMaxTorque.last_address());
  restore_block(dxl::kAlarmLed.address, dxl::kAlarmShutdown.address);
  if (id != 1) {
    const std::array<std::uint8_t, 1> to_id{id};
    (void)write(1, dxl::kId.address, to_id);
  }
  if (level0 != 2) {
    const std::array<std::uint8_t, 1> to_level{level0};
    (void)write(id, dxl::kStatusReturnLevel.address, to_level);
    level_ = level0;
  }
  if (baud0 != 1) {
    const std::array<std::uint8_t, 1> to_baud{baud0};
    (void)write(id, dxl::kBaudRate.address, to_baud);
  }
  (void)port_.set_baud(bps0);
  auto back = read(id, 0, kTableBytes);
  if (!back && baud0 != 1) {
    // The baud write may have been lost: once more from 1 Mbps.
    (void)port_.set_baud(kFactoryBps);
    const std::array<std::uint8_t, 1> to_baud{baud0};
    (void)write(id, dxl::kBaudRate.address, to_baud);
    (void)port_.set_baud(bps0);
    back = read(id, 0, kTableBytes);
  }
  std::vector<std::string> left;
  if (!back) {
    left.push_back("no reply at ID " + std::to_string(id) + ", " + std::to_string(bps0) +
                   " bps (the servo may be at ID 1, 1000000 bps, with factory settings)");
  } else {
    left = eeprom_differences(*back, *t0, "was");
  }
  if (!left.empty()) {
    problem += std::string(problem.empty() ? "" : "; ") + "NOT RESTORED: " + joined(left);
  }
  if (!problem.empty()) return add(failed(name, problem, *shown));
  add(pass(name, "found at ID 1, 1000000 bps with factory settings; ID " + std::to_string(id) +
                     ", " + std::to_string(bps0) +
                     " bps and every EEPROM value restored, read back"));
}

void Runner::check_vectors() {
  // The reference's vectors that change nothing, to the ID they address (ID 1), compared in
  // shape (a real servo's temperature is not the manual's).
  const bool have1 =
      std::find(report_.found.begin(), report_.found.end(), 1) != report_.found.end();
  RunOptions ro;
  ro.exact_values = false;
  ro.echo = o_.echo;
  ro.baud = port_.baud();
  ro.reply_margin = o_.reply_wait;
  std::vector<std::string_view> names;
  for (const auto& v : vectors()) {
    if (v.effect == Effect::kNone && v.check != ReplyCheck::kParseOnly) names.push_back(v.name);
  }
  if (!have1) {
    for (auto n : names)
      add(skipped("vector: " + std::string(n), "ID 1 (the ID the vectors address) was not found"));
    return;
  }
  const RunReport rr = run_on_port(port_, clock_, ro);
  for (auto n : rr.ran) {
    CheckResult r = pass("vector: " + std::string(n));
    for (const auto& f : rr.failures) {
      if (f.rfind(std::string(n) + ":", 0) == 0) {
        r.outcome = Outcome::kFail;
        r.detail = f.substr(n.size() + 2);
      }
    }
    add(std::move(r));
  }
  for (const auto& f : rr.failures) {
    if (rr.ran.empty()) add(failed("vectors", f, Exchange{}));
  }
}

void Runner::check_servo(std::uint8_t id) {
  check_ping(id);
  check_repeated_reads(id);  // needs nothing of the table: runs whatever the table read gives
  if (port_failed()) return;
  if (!check_table(id)) {
    const std::string why = "the control table could not be read";
    for (const char* n :
         {"status return level honoured", "RAM WRITE (LED) read back, restored",
          "WRITE out of range refused", "packet with a bad checksum not executed",
          "unknown instruction 0x09 refused", "return delay kept", "reply bytes back to back"}) {
      add(skipped("id " + std::to_string(id) + ": " + n, why));
    }
    return;
  }
  check_status_level(id);
  check_ram_write(id);
  check_range_error(id);
  check_bad_checksum(id);
  check_unknown_instruction(id);
  check_return_delay(id);
  check_gaps(id);
  if (o_.destructive) {
    check_id_change(id);
    check_baud_change(id);
    check_angle_limits(id);
    check_reset(id);
  }
}

void Runner::run() {
  report_.baud = port_.baud();
  measure_wake();
  discover();
  if (report_.found.empty() || port_failed()) return;
  check_vectors();
  check_broadcast();
  for (std::uint8_t id : report_.found) {
    if (port_failed()) break;
    check_servo(id);
  }
  if (!o_.destructive && !port_failed()) {
    add(skipped("EEPROM: ID and baud changed and restored",
                "needs --destructive (so do the angle limits and RESET)"));
  }
}

}  // namespace

Report run_checks(hal::SerialPort& port, hal::Clock& clock, const Options& options) {
  Report report;
  Runner(port, clock, options, report).run();
  return report;
}

}  // namespace snake3::conformance
