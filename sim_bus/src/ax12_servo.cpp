#include "snake3/sim/ax12_servo.hpp"

#include <algorithm>
#include <cmath>

#include "snake3/sim/load_model.hpp"

namespace snake3::sim {
namespace {

// rpm -> position units per second: 6 °/s per rpm, 1023 units per 300°.
constexpr double kUnitsPerSecPerRpm = 6.0 * 1023.0 / 300.0;
constexpr double kRpmPerSpeedUnit = 0.111;
constexpr hal::Nanos kMinLatency = std::chrono::microseconds(20);
constexpr double kNsPerS = 1e9;

}  // namespace

Ax12Servo::Ax12Servo(std::uint8_t id, ServoOptions opts) : opts_(opts) {
  factory_reset();
  mem_[reg::kId] = id;
}

void Ax12Servo::factory_reset() {
  for (const auto& r : kTable) {
    mem_[r.address] = static_cast<std::uint8_t>(r.factory & 0xFFU);
    if (r.size == 2) mem_[r.address + 1U] = static_cast<std::uint8_t>(r.factory >> 8U);
  }
  pending_size_ = 0;
  power_on_ram();
}

void Ax12Servo::power_cycle() {
  for (const auto& r : kTable) {
    if (r.area != RegArea::kRam) continue;
    mem_[r.address] = static_cast<std::uint8_t>(r.factory & 0xFFU);
    if (r.size == 2) mem_[r.address + 1U] = static_cast<std::uint8_t>(r.factory >> 8U);
  }
  pending_size_ = 0;
  last_transient_ = 0;
  overload_cause_ = false;
  load_nm_ = 0.0;
  // Present voltage / temperature keep what a forced alarm holds.
  force_alarm(AlarmKind::kVoltage, forced_[2]);
  force_alarm(AlarmKind::kOverheat, forced_[1]);
  power_on_ram();
}

void Ax12Servo::torque_off() {
  const std::uint8_t zero = 0;
  apply_block(reg::kTorqueEnable, std::span<const std::uint8_t>(&zero, 1));
}

void Ax12Servo::power_on_ram() {
  // At power-on the servo holds where it is: goal = present position, torque off,
  // Torque Limit = Max Torque.
  const auto p = static_cast<std::uint16_t>(std::lround(std::clamp(pos_, 0.0, 1023.0)));
  set16(reg::kGoalPosition, p);
  set16(reg::kTorqueLimit, reg(reg::kMaxTorque));
  ref_ = pos_;
  vel_ = 0.0;
  overload_latched_ = false;
  update_present();
}

std::uint16_t Ax12Servo::reg(std::uint8_t address) const {
  const RegSpec* r = find_reg(address);
  if (r == nullptr || r->size == 1) return mem_[address];
  return static_cast<std::uint16_t>(mem_[address] | (mem_[address + 1U] << 8U));
}

void Ax12Servo::set16(std::uint8_t addr, std::uint16_t v) {
  mem_[addr] = static_cast<std::uint8_t>(v & 0xFFU);
  mem_[addr + 1U] = static_cast<std::uint8_t>(v >> 8U);
}

bool Ax12Servo::poke(std::uint8_t address, std::uint16_t value) {
  const RegSpec* r = find_reg(address);
  if (r == nullptr || value < r->min || value > r->max) return false;
  if (r->size == 1) {
    mem_[address] = static_cast<std::uint8_t>(value);
  } else {
    set16(address, value);
  }
  if (address == reg::kPresentPosition) {
    pos_ = ref_ = value;
    set16(reg::kGoalPosition, value);
  }
  if (address == reg::kMaxTorque) set16(reg::kTorqueLimit, value);  // power-on copy
  update_present();
  return true;
}

bool Ax12Servo::wheel_mode() const {
  return reg(reg::kCwAngleLimit) == 0 && reg(reg::kCcwAngleLimit) == 0;
}

hal::Nanos Ax12Servo::response_latency() const {
  if (ignores_return_delay_) return kMinLatency;
  const hal::Nanos d = std::chrono::microseconds(2 * static_cast<int>(mem_[reg::kReturnDelayTime]));
  return std::max(d, kMinLatency);
}

std::uint8_t Ax12Servo::persistent_errors() const {
  std::uint8_t b = 0;
  const auto volt = mem_[reg::kPresentVoltage];
  if (forced_[2] || volt < mem_[reg::kLowestLimitVoltage] ||
      volt > mem_[reg::kHighestLimitVoltage]) {
    b |= err::kInputVoltage;
  }
  if (!wheel_mode()) {
    const auto g = reg(reg::kGoalPosition);
    if (g < reg(reg::kCwAngleLimit) || g > reg(reg::kCcwAngleLimit)) b |= err::kAngleLimit;
  }
  if (forced_[1] || mem_[reg::kPresentTemperature] > mem_[reg::kHighestLimitTemperature]) {
    b |= err::kOverheating;
  }
  if (overload_cause_ || overload_latched_ || forced_[0]) b |= err::kOverload;
  return b;
}

bool Ax12Servo::alarm_led_on() const {
  return ((persistent_errors() | last_transient_) & mem_[reg::kAlarmLed]) != 0;
}

void Ax12Servo::force_alarm(AlarmKind kind, bool on) {
  forced_[static_cast<int>(kind)] = on;
  if (kind == AlarmKind::kVoltage && on) {
    const int low = mem_[reg::kLowestLimitVoltage];
    mem_[reg::kPresentVoltage] = static_cast<std::uint8_t>(std::max(0, low - 15));
  }
  if (kind == AlarmKind::kVoltage && !on) mem_[reg::kPresentVoltage] = 120;
  if (kind == AlarmKind::kOverheat && on) {
    const int high = mem_[reg::kHighestLimitTemperature];
    mem_[reg::kPresentTemperature] = static_cast<std::uint8_t>(std::min(255, high + 5));
  }
  if (kind == AlarmKind::kOverheat && !on) mem_[reg::kPresentTemperature] = 32;
  evaluate_alarms(0);
}

void Ax12Servo::evaluate_alarms(std::uint8_t transient) {
  const std::uint8_t bits = persistent_errors() | transient;
  if ((bits & mem_[reg::kAlarmShutdown]) != 0 && (torque_on() || reg(reg::kTorqueLimit) != 0)) {
    // Alarm Shutdown: torque off and Torque Limit forced to 0 (e-manual); either manual's
    // recovery (write Torque Limit, write Torque Enable) is needed to move again.
    mem_[reg::kTorqueEnable] = 0;
    set16(reg::kTorqueLimit, 0);
    if ((bits & mem_[reg::kAlarmShutdown] & err::kOverload) != 0) overload_latched_ = true;
    ++shutdowns_;
    ref_ = pos_;
    vel_ = 0.0;
    update_present();
  }
}

double Ax12Servo::target_units() const {
  const double g = reg(reg::kGoalPosition);
  const double cw = reg(reg::kCwAngleLimit);
  const double ccw = std::max(cw, static_cast<double>(reg(reg::kCcwAngleLimit)));
  return std::clamp(g, cw, ccw);  // the servo does not go beyond its limits
}

double Ax12Servo::speed_units_per_s() const {
  const auto ms = static_cast<unsigned>(reg(reg::kMovingSpeed) & 0x3FFU);
  const double top = opts_.top_speed_rpm;
  const double rpm = (ms == 0 && !wheel_mode()) ? top : std::min(top, ms * kRpmPerSpeedUnit);
  return rpm * kUnitsPerSecPerRpm;
}

void Ax12Servo::step(hal::Nanos t, double imposed_velocity) {
  if (!time_set_) {
    t_ = t;
    time_set_ = true;
  }
  if (t <= t_) return;
  const double dt = static_cast<double>((t - t_).count()) / kNsPerS;
  t_ = t;
  const bool driven = torque_on() && reg(reg::kTorqueLimit) != 0;
  const bool stalled = stuck_ || (overload_cause_ && !overload_latched_);
  if (opts_.external_motion) {
    if (driven && !wheel_mode()) {
      const double d = target_units() - ref_;
      const double move = std::min(std::abs(d), speed_units_per_s() * dt);
      ref_ += d >= 0 ? move : -move;
    }
    vel_ = stuck_ ? 0.0 : imposed_velocity;
    pos_ = std::clamp(pos_ + vel_ * dt, 0.0, 1023.0);
    if (!driven || wheel_mode()) ref_ = pos_;
    update_present();
    return;
  }
  if (!driven) {
    vel_ = stuck_ ? 0.0 : imposed_velocity;
    pos_ = std::clamp(pos_ + vel_ * dt, 0.0, 1023.0);
    ref_ = pos_;
  } else if (wheel_mode()) {
    const auto ms = reg(reg::kMovingSpeed);
    const double v = speed_units_per_s() * ((ms & 0x400U) != 0 ? -1.0 : 1.0);  // bit 10 = CW
    ref_ = std::fmod(ref_ + v * dt + 1024.0 * 64.0, 1024.0);
    if (stalled) {
      vel_ = 0.0;
    } else {
      vel_ = v;
      pos_ = ref_;
    }
  } else {
    // Constant-speed approach: exact for any dt, so the step size does not matter.
    const double target = target_units();
    const double v = speed_units_per_s();
    const double d = target - ref_;
    const double move = std::min(std::abs(d), v * dt);
    ref_ += d >= 0 ? move : -move;
    if (stalled) {
      vel_ = 0.0;
    } else {
      vel_ = move > 0 ? (d >= 0 ? v : -v) : 0.0;
      if (move < v * dt && dt > 0) vel_ = (d >= 0 ? move : -move) / dt;
      pos_ = ref_;
    }
  }
  update_present();
}

void Ax12Servo::set_load(double load_nm) {
  load_nm_ = torque_on() ? load_nm : 0.0;
  const double capacity = kStallTorqueNm * reg(reg::kTorqueLimit) / 1023.0;
  overload_cause_ = forced_[0] || (torque_on() && std::abs(load_nm_) > capacity);
  update_present();
  evaluate_alarms(0);
}

void Ax12Servo::update_present() {
  set16(reg::kPresentPosition,
        static_cast<std::uint16_t>(std::lround(std::clamp(pos_, 0.0, 1023.0))));
  const double rpm = std::abs(vel_) / kUnitsPerSecPerRpm;
  auto sp = static_cast<std::uint16_t>(std::min(1023L, std::lround(rpm / kRpmPerSpeedUnit)));
  if (vel_ < 0 && sp != 0) sp = static_cast<std::uint16_t>(sp | 0x400U);  // bit 10 = CW
  set16(reg::kPresentSpeed, sp);
  auto ld = static_cast<std::uint16_t>(
      std::min(1023L, std::lround(std::abs(load_nm_) / kStallTorqueNm * 1023.0)));
  if (load_nm_ < 0 && ld != 0) ld = static_cast<std::uint16_t>(ld | 0x400U);
  set16(reg::kPresentLoad, ld);
  const bool moving = torque_on() && (std::abs(ref_ - pos_) > 0.5 || vel_ != 0.0 ||
                                      (!wheel_mode() && std::abs(target_units() - pos_) > 0.5));
  mem_[reg::kMoving] = moving ? 1 : 0;
  mem_[reg::kRegistered] = pending_size_ > 0 ? 1 : 0;
}

// Validates (and, unless check_only, applies) a write of `data` at `addr`. Returns the error
// bits: Range for anything not writable, 0 when the write is accepted.
std::uint8_t Ax12Servo::write_block(std::uint8_t addr, std::span<const std::uint8_t> data,
                                    bool check_only) {
  if (data.empty()) return 0;
  if (static_cast<std::size_t>(addr) + data.size() > kTableBytes) return err::kRange;
  std::array<std::uint8_t, kTableBytes> img = mem_;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const auto a = static_cast<std::uint8_t>(addr + i);
    const RegSpec* r = reg_covering(a);
    if (r == nullptr || r->access == RegAccess::kRead) return err::kRange;
    if (r->area == RegArea::kEeprom) {
      if (mem_[reg::kLock] != 0) return err::kRange;
      if (opts_.eeprom_requires_torque_off && torque_on()) return err::kRange;
    }
    img[a] = data[i];
  }
  const bool wheel = img[reg::kCwAngleLimit] == 0 && img[reg::kCwAngleLimit + 1] == 0 &&
                     img[reg::kCcwAngleLimit] == 0 && img[reg::kCcwAngleLimit + 1] == 0;
  for (const auto& r : kTable) {
    if (r.address + r.size <= addr || r.address >= addr + data.size()) continue;
    const std::uint16_t v =
        r.size == 1 ? img[r.address]
                    : static_cast<std::uint16_t>(img[r.address] | (img[r.address + 1U] << 8U));
    std::uint16_t max = r.max;
    if (r.address == reg::kMovingSpeed && wheel) max = 2047;
    if (v < r.min || v > max) return err::kRange;
    if (r.address == reg::kLock && v == 0 && mem_[reg::kLock] != 0) return err::kRange;
  }
  if (!check_only) apply_block(addr, data);
  return 0;
}

bool Ax12Servo::set_worn_eeprom(std::uint8_t address) {
  const RegSpec* r = reg_covering(address);
  if (r == nullptr || r->area != RegArea::kEeprom) return false;
  worn_eeprom_ |= 1U << address;
  return true;
}

void Ax12Servo::apply_block(std::uint8_t addr, std::span<const std::uint8_t> data) {
  const auto end = static_cast<std::size_t>(addr) + data.size();
  for (std::size_t i = 0; i < data.size(); ++i) {
    const std::size_t a = addr + i;
    if (a < 32 && (worn_eeprom_ >> a & 1U) != 0) continue;  // a worn cell keeps its value
    mem_[a] = data[i];
  }
  const auto touches = [&](std::uint8_t a) { return a >= addr && a < end; };
  if ((touches(reg::kTorqueLimit) || touches(reg::kTorqueLimit + 1)) &&
      reg(reg::kTorqueLimit) != 0) {
    overload_latched_ = false;  // e-manual recovery after Alarm Shutdown
  }
  if ((touches(reg::kGoalPosition) || touches(reg::kGoalPosition + 1)) &&
      opts_.goal_write_enables_torque) {
    mem_[reg::kTorqueEnable] = 1;
  }
  if (touches(reg::kTorqueEnable) && !torque_on()) {
    ref_ = pos_;
    vel_ = 0.0;
  }
  update_present();
}

std::optional<Reply> Ax12Servo::execute(const Instruction& pkt, hal::Nanos t) {
  step(t);
  Reply rep;
  rep.id = id();  // before the instruction: a reply to an ID write comes from the old ID
  rep.latency = response_latency();
  const bool broadcast = pkt.id == kBroadcast;
  const std::uint8_t level = mem_[reg::kStatusReturnLevel];
  const auto p = pkt.param_span();
  std::uint8_t e = 0;
  bool do_reset = false;

  if (!pkt.checksum_ok) {
    e = err::kChecksum;
  } else {
    switch (pkt.instruction) {
      case inst::kPing:
        break;
      case inst::kRead: {
        if (p.size() != 2) {
          e = err::kInstruction;
          break;
        }
        const std::size_t a = p[0], n = p[1];
        if (n == 0 || a + n > kTableBytes) {
          e = err::kRange;
          break;
        }
        for (std::size_t i = 0; i < n; ++i) rep.params[i] = mem_[a + i];
        rep.param_count = n;
        break;
      }
      case inst::kWrite:
        if (p.empty()) {
          e = err::kInstruction;
          break;
        }
        e = write_block(p[0], p.subspan(1), false);
        break;
      case inst::kRegWrite:
        if (p.empty()) {
          e = err::kInstruction;
          break;
        }
        e = write_block(p[0], p.subspan(1), true);
        if (e == 0) {
          pending_addr_ = p[0];
          pending_size_ = p.size() - 1;
          std::copy(p.begin() + 1, p.end(), pending_.begin());
          update_present();
        }
        break;
      case inst::kAction:
        if (pending_size_ == 0) {
          e = err::kInstruction;
          break;
        }
        // Re-checked: the lock may have been set since REG_WRITE.
        e = write_block(pending_addr_,
                        std::span<const std::uint8_t>(pending_.data(), pending_size_), false);
        pending_size_ = 0;
        update_present();
        break;
      case inst::kReset:
        do_reset = true;
        break;
      case inst::kSyncWrite: {
        if (!broadcast || p.size() < 2) {
          e = err::kInstruction;
          break;
        }
        const std::size_t l = p[1];
        if ((p.size() - 2) % (l + 1) != 0) {
          e = err::kInstruction;
          break;
        }
        for (std::size_t off = 2; off + l + 1 <= p.size(); off += l + 1) {
          if (p[off] == id()) {
            e = write_block(p[0], p.subspan(off + 1, l), false);
            break;
          }
        }
        break;
      }
      default:
        e = err::kInstruction;
        break;
    }
  }
  last_transient_ = e;
  rep.error = static_cast<std::uint8_t>(e | persistent_errors());
  evaluate_alarms(e);
  if (do_reset) {
    factory_reset();  // ID back to 1, 1 Mbps, delay 250, level 2, lock cleared
  }
  // Executes, never replies, whatever the level (unless faulty: FaultConfig::answer_broadcast).
  if (broadcast && !answers_broadcast_) return std::nullopt;
  const bool replies = pkt.instruction == inst::kPing ||
                       (pkt.instruction == inst::kRead && level >= 1) || level >= 2;
  if (!replies) return std::nullopt;
  return rep;
}

}  // namespace snake3::sim
