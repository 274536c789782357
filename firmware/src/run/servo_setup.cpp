#include "run/servo_setup.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "cli/exit_codes.hpp"
#include "snake3/dxl/control_table.hpp"
#include "snake3/dxl/units.hpp"

namespace snake3::app {
namespace {

using dxl::BusError;

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Alarm Shutdown: the factory choice, overload (bit 5) + overheating (bit 2): the servo cuts
// its own torque on those, and reports the others only through the error byte.
constexpr std::uint8_t kAlarmShutdownBits = 0x24;
// Servos whose status return level is unknown before configuration answer READ at level >= 1.
constexpr std::uint8_t kStatusReturnLevel = 1;
constexpr std::size_t kMaxChain = 32;

// A write of the same value to the same address: the bus retries it on any lost or garbled reply,
// with its quiet waits, within bus.retries.
dxl::BusResult write_idempotent(dxl::Bus& bus, std::uint8_t id, std::uint8_t address,
                                std::span<const std::uint8_t> data) {
  return bus.write(id, address, data, dxl::Retry::kIdempotent);
}

// A reply that was lost or garbled: the write may well have taken.
bool reply_failed(const dxl::BusResult& r) {
  if (r) return false;
  const BusError e = r.error();
  return e != BusError::kPort && e != BusError::kPin && e != BusError::kRefused;
}

StartupError startup_error(std::string message) {
  return StartupError{kExitStartup, std::move(message)};
}

}  // namespace

std::vector<JointMap> joint_maps(const config::Config& cfg) {
  std::vector<JointMap> v;
  const double half_rad = cfg.limits.joint_range_deg / 2.0 * kDegToRad;
  for (const auto& s : cfg.servos) {
    v.push_back(
        JointMap::with_range(static_cast<std::uint8_t>(s.id), s.offset, s.direction, half_rad));
  }
  return v;
}

StartupStatus open_chain(hal::SerialPort& port, dxl::Bus& bus, const std::vector<JointMap>& joints,
                         const std::string& port_path, std::uint32_t baud) {
  if (!port.is_open()) {
    if (auto st = port.open(port_path, baud); !st) {
      return fail(startup_error(fmt::format("cannot open {} at {} bps: {}", port_path, baud,
                                            hal::to_string(st.error()))));
    }
  } else if (port.baud() != baud) {
    if (auto st = port.set_baud(baud); !st) {
      return fail(
          startup_error(fmt::format("cannot set {} bps: {}", baud, hal::to_string(st.error()))));
    }
  }
  std::vector<std::uint8_t> ids;
  for (const auto& j : joints) ids.push_back(j.id);
  auto hits = bus.scan(ids);
  // A servo the scan missed (a lost reply, or one later than the scan's window on a slow link,
  // which the scan's replies have taught the bus by now) is pinged again with the retry
  // budget before it counts as missing: a one-off lost reply never fails a start-up.
  for (const auto& j : joints) {
    if (std::any_of(hits.begin(), hits.end(), [&](const auto& h) { return h.id == j.id; })) {
      continue;
    }
    if (auto p = bus.ping(j.id); p && p->replied) {
      dxl::ScanHit hit{j.id, 0, 0, port.baud(), p->error};
      std::array<std::uint8_t, 3> table{};  // Model Number (2 bytes) + Firmware Version
      if (auto r = bus.read(j.id, dxl::kModelNumber.address, table); r) {
        hit.model_read = true;
        hit.model = dxl::get_u16(table[0], table[1]);
        hit.firmware = table[2];
      }
      hits.push_back(hit);
    }
  }
  std::vector<int> missing;
  std::vector<std::string> wrong;
  for (const auto& j : joints) {
    auto it = std::find_if(hits.begin(), hits.end(), [&](const auto& h) { return h.id == j.id; });
    if (it == hits.end()) {
      missing.push_back(j.id);
    } else if (!it->model_read) {
      wrong.push_back(fmt::format("ID {} answered PING but not the read of its model", j.id));
    } else if (it->model != dxl::kAx12ModelNumber) {
      wrong.push_back(fmt::format("ID {} is model {}", j.id, it->model));
    }
  }
  if (bus.last_port_error() != hal::SerialError::kNotOpen && !port.is_open()) {
    return fail(startup_error(
        fmt::format("port {} failed: {}", port_path, hal::to_string(bus.last_port_error()))));
  }
  if (!missing.empty()) {
    return fail(startup_error(fmt::format(
        "servo{} {} did not answer on {} at {} bps ({} of {} found)", missing.size() > 1 ? "s" : "",
        fmt::join(missing, ", "), port_path, baud, hits.size(), joints.size())));
  }
  if (!wrong.empty()) {
    return fail(startup_error(
        fmt::format("not an AX-12 (model {}): {}", dxl::kAx12ModelNumber, fmt::join(wrong, "; "))));
  }
  spdlog::info("found all {} servos (IDs {}) on {} at {} bps", joints.size(), fmt::join(ids, ","),
               port_path, baud);
  return {};
}

GoalRateGuard goal_rate_guard(const config::Config& cfg) {
  GoalRateGuard g;
  const double units_per_s =
      cfg.limits.max_joint_speed_dps * std::numbers::pi / 180.0 * dxl::kUnitsPerRad;
  g.units_per_s = static_cast<std::uint32_t>(std::ceil(units_per_s));
  // The loop samples its trajectory at the scheduled time but sends when the tick runs: two
  // goals may go out closer together than a period (a late tick, then an on-time one) though
  // they are a period of motion apart. One period at the limit covers that, and one unit the
  // rounding of both goals to whole units (half a unit each).
  const double period_s = cfg.loop.rate_hz > 0 ? 1.0 / cfg.loop.rate_hz : 1.0;
  g.slack_units = static_cast<std::uint16_t>(
      std::min(1023.0, std::ceil(units_per_s * period_s) + kGoalRateRoundingUnits));
  return g;
}

StartupStatus provision_servos(dxl::Bus& bus, const std::vector<JointMap>& joints,
                               const config::Config& cfg, std::uint64_t& eeprom_writes) {
  const GoalRateGuard rate = goal_rate_guard(cfg);
  const auto rd_units =
      dxl::us_to_return_delay(static_cast<std::uint32_t>(cfg.bus.return_delay_us));
  const auto torque_units = dxl::nm_to_torque_units(cfg.limits.max_torque_nm);
  auto failure = [&](const JointMap& j, const std::string& what, BusError e) {
    return startup_error(fmt::format("servo {}: {}: {}", j.id, what, dxl::to_string(e)));
  };
  for (const auto& j : joints) {
    const std::uint8_t id = j.id;
    // EEPROM 5..18: return delay, angle limits, temperature/voltage limits, max torque, status
    // return level, alarm LED, alarm shutdown (10 is reserved and reads 0).
    std::array<std::uint8_t, 14> ee{};
    auto r = bus.read(id, dxl::kReturnDelayTime.address, ee);
    if (!r) {
      // A servo at status return level 0 answers PING only: tell the master, set level 1.
      bus.set_status_return_level(id, 0);
      const std::array<std::uint8_t, 1> one{kStatusReturnLevel};
      (void)bus.write(id, dxl::kStatusReturnLevel.address, one);
      ++eeprom_writes;
      r = bus.read(id, dxl::kReturnDelayTime.address, ee);
      if (!r) return fail(failure(j, "reading EEPROM", r.error()));
    }
    auto at = [&](const dxl::Register& reg) -> std::size_t {
      return static_cast<std::size_t>(reg.address - dxl::kReturnDelayTime.address);
    };
    bus.set_status_return_level(id, ee[at(dxl::kStatusReturnLevel)]);
    bus.set_return_delay(id, dxl::return_delay_to_us(ee[at(dxl::kReturnDelayTime)]));
    // Torque off first: the e-manual allows EEPROM writes only with torque off.
    const std::array<std::uint8_t, 1> zero{0};
    if (auto w = write_idempotent(bus, id, dxl::kTorqueEnable.address, zero); !w) {
      return fail(failure(j, "torque off", w.error()));
    }
    struct Want {
      const dxl::Register* reg;
      std::uint16_t value;
    };
    // The status return level goes last: until then every write is confirmed by a reply.
    const std::array<Want, 6> wants{{{&dxl::kReturnDelayTime, rd_units},
                                     {&dxl::kCwAngleLimit, j.min_units},
                                     {&dxl::kCcwAngleLimit, j.max_units},
                                     {&dxl::kMaxTorque, torque_units},
                                     {&dxl::kAlarmShutdown, kAlarmShutdownBits},
                                     {&dxl::kStatusReturnLevel, kStatusReturnLevel}}};
    auto current = [&](const Want& w) -> std::uint16_t {
      const std::size_t i = at(*w.reg);
      return w.reg->size == 2 ? dxl::get_u16(ee[i], ee[i + 1]) : ee[i];
    };
    for (const auto& w : wants) {
      if (current(w) == w.value) continue;  // EEPROM wears out: write only what differs
      std::array<std::uint8_t, 2> data{dxl::lo_byte(w.value), dxl::hi_byte(w.value)};
      auto res = bus.write(id, w.reg->address, std::span(data.data(), w.reg->size));
      ++eeprom_writes;
      // A lost or garbled confirmation (a late reply on a loaded host, line noise) is not a
      // failed write: the register is read to see whether it took, and written once more
      // only if not.
      for (int attempt = 0; reply_failed(res) && attempt < cfg.bus.retries; ++attempt) {
        std::array<std::uint8_t, 2> now{};
        if (auto rr = bus.read(id, w.reg->address, std::span(now.data(), w.reg->size));
            rr && (w.reg->size == 2 ? dxl::get_u16(now[0], now[1]) : now[0]) == w.value) {
          res = dxl::Reply{};
          break;
        }
        res = bus.write(id, w.reg->address, std::span(data.data(), w.reg->size));
        ++eeprom_writes;
      }
      if (!res) return fail(failure(j, fmt::format("writing {}", w.reg->name), res.error()));
      // A write confirmed by its read-back (not by its reply) leaves the bus's view of the
      // servo as it was: tell it, or a Status Return Level of 1 taken for 2 makes every later
      // write wait for a reply that never comes.
      if (w.reg == &dxl::kStatusReturnLevel) {
        bus.set_status_return_level(id, static_cast<std::uint8_t>(w.value));
      } else if (w.reg == &dxl::kReturnDelayTime) {
        bus.set_return_delay(id, dxl::return_delay_to_us(static_cast<std::uint8_t>(w.value)));
      }
      if (res->replied && res->error.any()) {
        return fail(startup_error(fmt::format("servo {}: writing {} = {}: error {}", id,
                                              w.reg->name, w.value, res->error.to_string())));
      }
      spdlog::debug("servo {}: {} {} -> {}", id, w.reg->name, current(w), w.value);
    }
    // Read back and verify everything written.
    std::array<std::uint8_t, 14> back{};
    if (auto rb = bus.read(id, dxl::kReturnDelayTime.address, back); !rb) {
      return fail(failure(j, "reading back EEPROM", rb.error()));
    }
    ee = back;
    for (const auto& w : wants) {
      if (current(w) != w.value) {
        return fail(startup_error(fmt::format("servo {}: {} reads back {}, expected {}", id,
                                              w.reg->name, current(w), w.value)));
      }
    }
    // RAM: Torque Limit from the same torque (it is reset to Max Torque at power-on anyway).
    std::array<std::uint8_t, 2> tl{dxl::lo_byte(torque_units), dxl::hi_byte(torque_units)};
    if (auto w = write_idempotent(bus, id, dxl::kTorqueLimit.address, tl); !w) {
      return fail(failure(j, "writing Torque Limit", w.error()));
    }
    bus.set_goal_limits(id, j.min_units, j.max_units);
    bus.set_goal_rate_limit(id, rate.units_per_s, rate.slack_units);
  }
  spdlog::info(
      "servos configured: angle limits {}..{} (joint 1), max torque {} units, return "
      "delay {} us, status return level 1; {} EEPROM register writes",
      joints[0].min_units, joints[0].max_units, torque_units, dxl::return_delay_to_us(rd_units),
      eeprom_writes);
  return {};
}

StartupStatus activate_servos(dxl::Bus& bus, const std::vector<JointMap>& joints,
                              double approach_radps, std::span<double> from_rad,
                              std::span<double> outside_rad, std::span<std::uint16_t> goal_units) {
  const std::uint16_t approach_units = dxl::radps_to_speed(approach_radps);
  std::array<std::array<std::uint8_t, 4>, kMaxChain> data{};
  std::array<dxl::SyncEntry, kMaxChain> entries{};
  const std::size_t n = std::min(joints.size(), kMaxChain);
  for (std::size_t j = 0; j < n; ++j) {
    const auto& jm = joints[j];
    std::array<std::uint8_t, 2> pos{};
    auto r = bus.read(jm.id, dxl::kPresentPosition.address, pos);
    if (!r) {
      return fail(startup_error(
          fmt::format("servo {}: reading present position: {}", jm.id, dxl::to_string(r.error()))));
    }
    const std::uint16_t present = dxl::get_u16(pos[0], pos[1]);
    // A joint outside its range starts from the nearest end of it (the servo then moves there
    // at the approach speed).
    const auto start = std::clamp(present, jm.min_units, jm.max_units);
    from_rad[j] = jm.units_to_rad(start);
    outside_rad[j] = std::fabs(jm.units_to_rad(present) - from_rad[j]);
    goal_units[j] = start;
    data[j] = {dxl::lo_byte(start), dxl::hi_byte(start), dxl::lo_byte(approach_units),
               dxl::hi_byte(approach_units)};
    entries[j] = dxl::SyncEntry{jm.id, std::span<const std::uint8_t>(data[j])};
  }
  // Goal = where each joint is, before torque on: the servo would otherwise jump to whatever
  // its Goal Position register held.
  if (auto w = bus.sync_write(dxl::kGoalPosition.address, 4,
                              std::span<const dxl::SyncEntry>(entries.data(), n));
      !w) {
    return fail(startup_error(fmt::format("initial goals: {}", dxl::to_string(w.error()))));
  }
  std::array<std::array<std::uint8_t, 1>, kMaxChain> on{};
  for (std::size_t j = 0; j < n; ++j) {
    on[j][0] = 1;
    entries[j] = dxl::SyncEntry{joints[j].id, std::span<const std::uint8_t>(on[j])};
  }
  // SYNC_WRITE has no reply: read Torque Enable back and send it again while a servo missed it.
  std::vector<int> off;
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (auto w = bus.sync_write(dxl::kTorqueEnable.address, 1,
                                std::span<const dxl::SyncEntry>(entries.data(), n));
        !w) {
      return fail(startup_error(fmt::format("torque on: {}", dxl::to_string(w.error()))));
    }
    off.clear();
    for (std::size_t j = 0; j < n; ++j) {
      std::array<std::uint8_t, 1> te{};
      auto r = bus.read(joints[j].id, dxl::kTorqueEnable.address, te);
      if (!r) {
        return fail(startup_error(fmt::format("servo {}: reading back Torque Enable: {}",
                                              joints[j].id, dxl::to_string(r.error()))));
      }
      if (te[0] == 0) off.push_back(joints[j].id);
    }
    if (off.empty()) break;
  }
  if (!off.empty()) {
    return fail(startup_error(
        fmt::format("torque on: servo {} still reads torque off", fmt::join(off, ", "))));
  }
  spdlog::info("torque on");
  return {};
}

}  // namespace snake3::app
