#pragma once
// One virtual AX-12: control table (EEPROM + RAM, access rights, ranges), instruction semantics,
// error replies, alarms with Alarm Shutdown, and kinematic motion. Time is an input: step(t).
//
// Modelling choices where the reference is silent (each is a documented guess, not a fact):
// - A packet with a bad checksum is not executed; the addressed servo answers it with the
//   Checksum bit (status return level permitting, judged on the received instruction byte).
// - A WRITE / REG_WRITE is all-or-nothing: any byte that is reserved, read-only, out of range,
//   or EEPROM while locked makes the whole write a Range error and nothing changes.
// - A READ past address 49 (or of 0 bytes) is a Range error with no data.
// - A wrong parameter count (READ with 3 parameters, WRITE with none) is an Instruction error.
// - Angle Limit: a goal outside CW..CCW is stored; the servo moves only as far as the limit and
//   the Angle Limit bit stays set while the stored goal is outside (in joint mode).
// - Alarm Shutdown follows both manuals: torque off AND Torque Limit forced to 0. An overload
//   that caused a shutdown stays latched until Torque Limit is written non-zero.
// - Replies to a write of ID / Baud / Return Delay / a RESET go out with the settings the servo
//   had when the packet arrived (old ID, old baud, old delay).
// - Response latency = max(2 µs · Return Delay Time, 20 µs): with 0 a servo answers in ~20 µs,
//   and the wire budget of the reference (6.1 ms for 8 reads at 500 µs) adds nothing on top.
#include <array>
#include <cstdint>
#include <optional>

#include "snake3/hal/clock.hpp"
#include "snake3/sim/control_table.hpp"
#include "snake3/sim/packet.hpp"

namespace snake3::sim {

enum class AlarmKind : std::uint8_t { kOverload, kOverheat, kVoltage };

struct ServoOptions {
  double top_speed_rpm = 114.0;  // no-load, Moving Speed 0 (reference "Units")
  // e-manual: EEPROM writable only with torque off. Off by default: the old manual and the
  // AX-12s in the lab accept it; turn on to catch masters that rely on it.
  bool eeprom_requires_torque_off = false;
  // Some AX-12 firmware turns torque on when Goal Position is written. Off by default (not in
  // the reference).
  bool goal_write_enables_torque = false;
  // The horn is moved by the outside world whatever the torque (a physics backend):
  // step() moves the position by the imposed velocity (LoadModel::back_drive) and only the
  // internal reference still approaches the goal at the moving speed, for the backend's servo
  // law to track.
  bool external_motion = false;
};

struct Reply {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::array<std::uint8_t, kTableBytes> params{};
  std::size_t param_count = 0;
  hal::Nanos latency{0};  // from the end of the instruction to the first reply byte
};

class Ax12Servo {
 public:
  explicit Ax12Servo(std::uint8_t id, ServoOptions opts = {});

  [[nodiscard]] std::uint8_t id() const { return mem_[reg::kId]; }

  // Runs an instruction addressed to this servo (its ID or broadcast; SYNC_WRITE entries are
  // found here) that arrived completely at time t. Returns the status packet to send, if the
  // instruction, the broadcast rule and the status return level call for one.
  [[nodiscard]] std::optional<Reply> execute(const Instruction& pkt, hal::Nanos t);

  // Kinematics to time t (t only grows): position toward the goal at the moving speed.
  // `imposed_velocity` (units/s) moves a servo whose torque is off (LoadModel::back_drive).
  void step(hal::Nanos t, double imposed_velocity = 0.0);
  // The load the chain's LoadModel computed after the last step; updates Present Load, the
  // overload cause and alarms.
  void set_load(double load_nm);

  // Registers. reg() reads a whole register (1 or 2 bytes) by its start address.
  [[nodiscard]] std::uint16_t reg(std::uint8_t address) const;
  // Sets a register bypassing access rights and lock (configuration and tests: "this servo was
  // left at ID 3, 57600 baud"). Range-checked; false if the address or value is invalid.
  bool poke(std::uint8_t address, std::uint16_t value);

  [[nodiscard]] double position_units() const { return pos_; }
  [[nodiscard]] double reference_units() const { return ref_; }
  [[nodiscard]] double velocity_units_per_s() const { return vel_; }
  [[nodiscard]] bool torque_on() const { return mem_[reg::kTorqueEnable] != 0; }
  [[nodiscard]] bool wheel_mode() const;
  [[nodiscard]] double load_nm() const { return load_nm_; }
  [[nodiscard]] std::uint32_t bps() const { return baud_reg_to_bps(mem_[reg::kBaudRate]); }
  [[nodiscard]] hal::Nanos response_latency() const;
  // Error bits that persist while their cause holds (voltage, angle limit, overheating,
  // overload); the per-instruction bits (range, checksum, instruction) are only in replies.
  [[nodiscard]] std::uint8_t persistent_errors() const;
  // Alarm LED (17): lit while an error in its mask holds (persistent, or the last reply's).
  [[nodiscard]] bool alarm_led_on() const;
  // Times Alarm Shutdown has cut the torque.
  [[nodiscard]] unsigned shutdowns() const { return shutdowns_; }

  // Power off and on: EEPROM kept, RAM back to its power-on values (torque off, lock cleared,
  // nothing registered, goal = present position). Faults (stuck, silent, forced alarms) stay.
  void power_cycle();

  // Faults. A forced alarm holds its cause (voltage reads 4.5 V below Lowest Limit Voltage,
  // temperature reads above Highest Limit Temperature, or the load is taken as above the torque
  // limit) until cleared. A stuck servo stops moving (its reference runs on, so the load model
  // sees it fall behind). A silent one neither hears nor answers.
  void force_alarm(AlarmKind kind, bool on);
  void set_stuck(bool on) { stuck_ = on; }
  [[nodiscard]] bool stuck() const { return stuck_; }
  void set_silent(bool on) { silent_ = on; }
  [[nodiscard]] bool silent() const { return silent_; }
  // Protocol violations (FaultConfig): no return delay kept; replies to broadcast packets.
  void set_ignores_return_delay(bool on) { ignores_return_delay_ = on; }
  void set_answers_broadcast(bool on) { answers_broadcast_ = on; }
  // An EEPROM cell (address < 24) that WRITE, REG_WRITE + ACTION and SYNC_WRITE no longer change
  // (FaultConfig::worn_eeprom); RESET still writes its factory value. False for a RAM address.
  bool set_worn_eeprom(std::uint8_t address);
  // Torque Enable written 0 from outside the master (another program, a technician): the same
  // effect as the instruction WRITE_DATA(24, 0) - the horn goes limp where it is.
  void torque_off();

 private:
  void factory_reset();
  void power_on_ram();
  [[nodiscard]] std::uint8_t write_block(std::uint8_t addr, std::span<const std::uint8_t> data,
                                         bool check_only);
  void apply_block(std::uint8_t addr, std::span<const std::uint8_t> data);
  [[nodiscard]] double target_units() const;
  [[nodiscard]] double speed_units_per_s() const;
  void set16(std::uint8_t addr, std::uint16_t v);
  void update_present();
  void evaluate_alarms(std::uint8_t transient);

  ServoOptions opts_;
  std::array<std::uint8_t, kTableBytes> mem_{};
  // The registered write (REG_WRITE) waiting for ACTION.
  std::array<std::uint8_t, kMaxParams> pending_{};
  std::size_t pending_size_ = 0;
  std::uint8_t pending_addr_ = 0;

  double pos_ = 512.0;  // units
  double ref_ = 512.0;
  double vel_ = 0.0;  // units/s
  double load_nm_ = 0.0;
  hal::Nanos t_{0};
  bool time_set_ = false;

  bool overload_cause_ = false;
  bool overload_latched_ = false;
  bool forced_[3] = {false, false, false};
  std::uint8_t last_transient_ = 0;
  unsigned shutdowns_ = 0;
  bool stuck_ = false;
  bool silent_ = false;
  bool ignores_return_delay_ = false;
  bool answers_broadcast_ = false;
  std::uint32_t worn_eeprom_ = 0;  // bit a: EEPROM address a is worn
};

}  // namespace snake3::sim
