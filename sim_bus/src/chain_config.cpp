#include "snake3/sim/chain_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "snake3/core/input_file.hpp"

namespace snake3::sim {

ChainConfig ChainConfig::with_ids(const std::vector<int>& ids) {
  ChainConfig c;
  for (int id : ids) c.servos.push_back(ServoConfig{static_cast<std::uint8_t>(id), {}});
  return c;
}

std::optional<std::vector<int>> parse_ids(std::string_view s) {
  std::set<int> out;
  const auto num = [](std::string_view t) -> std::optional<int> {
    int v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || v < 0 || v > 253) return std::nullopt;
    return v;
  };
  while (!s.empty()) {
    const auto comma = s.find(',');
    const std::string_view item = s.substr(0, comma);
    s = comma == std::string_view::npos ? std::string_view{} : s.substr(comma + 1);
    const auto dash = item.find('-');
    if (dash == std::string_view::npos) {
      auto v = num(item);
      if (!v) return std::nullopt;
      out.insert(*v);
    } else {
      auto a = num(item.substr(0, dash));
      auto b = num(item.substr(dash + 1));
      if (!a || !b || *a > *b) return std::nullopt;
      for (int i = *a; i <= *b; ++i) out.insert(i);
    }
  }
  if (out.empty()) return std::nullopt;
  return std::vector<int>(out.begin(), out.end());
}

std::optional<AlarmKind> parse_alarm_kind(std::string_view s) {
  if (s == "overload") return AlarmKind::kOverload;
  if (s == "overheat" || s == "overheating") return AlarmKind::kOverheat;
  if (s == "voltage" || s == "input_voltage") return AlarmKind::kVoltage;
  return std::nullopt;
}

namespace {

struct ConfigFail {
  std::string message;
};

[[noreturn]] void fail_at(const std::string& origin, const YAML::Node& n, const std::string& key,
                          const std::string& what) {
  std::ostringstream os;
  os << origin << ":" << (n.Mark().line + 1) << ": " << key << ": " << what;
  throw ConfigFail{os.str()};
}

template <class T>
T as(const std::string& origin, const YAML::Node& n, const std::string& key) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail_at(origin, n, key, "wrong type");
  }
}

hal::Nanos seconds(const std::string& origin, const YAML::Node& n, const std::string& key) {
  const double s = as<double>(origin, n, key);
  if (!(s >= 0.0) || !std::isfinite(s)) fail_at(origin, n, key, "must be a time >= 0 s");
  return hal::Nanos{static_cast<std::int64_t>(std::llround(s * 1e9))};
}

double probability(const std::string& origin, const YAML::Node& n, const std::string& key) {
  const double p = as<double>(origin, n, key);
  if (!(p >= 0.0 && p <= 1.0)) fail_at(origin, n, key, "must be a probability in 0..1");
  return p;
}

std::uint8_t servo_id(const std::string& origin, const YAML::Node& n, const std::string& key) {
  const int id = as<int>(origin, n, key);
  if (id < 0 || id > 253) fail_at(origin, n, key, "ID must be 0..253");
  return static_cast<std::uint8_t>(id);
}

void check_keys(const std::string& origin, const YAML::Node& map, const std::string& where,
                std::initializer_list<std::string_view> allowed) {
  if (!map.IsMap()) fail_at(origin, map, where, "must be a mapping");
  for (const auto& kv : map) {
    const auto k = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      fail_at(origin, kv.first, where.empty() ? k : where + "." + k, "unknown key");
    }
  }
}

std::vector<std::pair<std::uint8_t, std::uint16_t>> registers(const std::string& origin,
                                                              const YAML::Node& map,
                                                              const std::string& where) {
  if (!map.IsMap()) fail_at(origin, map, where, "must be a mapping of register: value");
  std::vector<std::pair<std::uint8_t, std::uint16_t>> out;
  for (const auto& kv : map) {
    const auto name = kv.first.as<std::string>();
    const RegSpec* r = find_reg(name);
    if (r == nullptr) {
      int addr = -1;
      auto [p, ec] = std::from_chars(name.data(), name.data() + name.size(), addr);
      if (ec == std::errc() && p == name.data() + name.size() && addr >= 0 && addr < 256) {
        r = find_reg(static_cast<std::uint8_t>(addr));
      }
    }
    if (r == nullptr) fail_at(origin, kv.first, where + "." + name, "no such register");
    const int v = as<int>(origin, kv.second, where + "." + name);
    if (v < r->min || v > r->max || r->address == reg::kModelNumber) {
      fail_at(origin, kv.second, where + "." + name, "value out of the register's range");
    }
    out.emplace_back(r->address, static_cast<std::uint16_t>(v));
  }
  return out;
}

ChainConfig parse(const YAML::Node& root, const std::string& origin) {
  ChainConfig c;
  if (!root.IsDefined() || root.IsNull()) fail_at(origin, root, "(root)", "empty file");
  check_keys(origin, root, "",
             {"seed", "bus_baud", "echo", "wire_timing", "ids", "defaults", "servos", "faults"});
  if (root["seed"]) c.seed = as<std::uint64_t>(origin, root["seed"], "seed");
  if (root["bus_baud"]) {
    c.bus_baud = as<std::uint32_t>(origin, root["bus_baud"], "bus_baud");
    if (c.bus_baud == 0) fail_at(origin, root["bus_baud"], "bus_baud", "must be > 0");
  }
  if (root["echo"]) c.echo = as<bool>(origin, root["echo"], "echo");
  if (root["wire_timing"]) c.wire_timing = as<bool>(origin, root["wire_timing"], "wire_timing");
  std::vector<std::pair<std::uint8_t, std::uint16_t>> defaults;
  if (root["defaults"]) defaults = registers(origin, root["defaults"], "defaults");
  std::vector<int> ids;
  if (root["ids"]) {
    const auto text = as<std::string>(origin, root["ids"], "ids");
    auto parsed = parse_ids(text);
    if (!parsed) fail_at(origin, root["ids"], "ids", "expected a list like 1-8 or 1,3,5-7");
    ids = *parsed;
  }
  for (int id : ids) c.servos.push_back(ServoConfig{static_cast<std::uint8_t>(id), defaults});
  if (const auto servos = root["servos"]) {
    if (!servos.IsSequence()) fail_at(origin, servos, "servos", "must be a list");
    for (std::size_t i = 0; i < servos.size(); ++i) {
      const auto n = servos[i];
      const std::string where = "servos[" + std::to_string(i) + "]";
      check_keys(origin, n, where, {"id", "registers"});
      if (!n["id"]) fail_at(origin, n, where + ".id", "missing");
      ServoConfig sc{servo_id(origin, n["id"], where + ".id"), defaults};
      if (n["registers"]) {
        auto regs = registers(origin, n["registers"], where + ".registers");
        sc.registers.insert(sc.registers.end(), regs.begin(), regs.end());
      }
      auto same = std::find_if(c.servos.begin(), c.servos.end(),
                               [&](const ServoConfig& s) { return s.id == sc.id; });
      if (same != c.servos.end()) {
        *same = sc;  // a servos entry refines one from `ids`
      } else {
        c.servos.push_back(sc);
      }
    }
  }
  if (c.servos.empty()) fail_at(origin, root, "ids/servos", "the chain has no servo");
  if (const auto f = root["faults"]) {
    check_keys(origin, f, "faults",
               {"drop", "corrupt", "corrupt_replies", "delay_us", "silent", "stuck", "alarm",
                "torque_off", "brownout", "vanish_at", "ignore_return_delay", "answer_broadcast",
                "bad_checksum", "worn_eeprom"});
    if (f["drop"]) c.faults.drop_probability = probability(origin, f["drop"], "faults.drop");
    if (f["corrupt"]) {
      c.faults.corrupt_probability = probability(origin, f["corrupt"], "faults.corrupt");
    }
    if (f["corrupt_replies"]) {
      c.faults.corrupt_reply_probability =
          probability(origin, f["corrupt_replies"], "faults.corrupt_replies");
    }
    if (f["delay_us"]) {
      const auto us = as<std::int64_t>(origin, f["delay_us"], "faults.delay_us");
      if (us < 0) fail_at(origin, f["delay_us"], "faults.delay_us", "must be >= 0");
      c.faults.reply_delay = std::chrono::microseconds(us);
    }
    const auto timed = [&](const char* key, std::vector<TimedFault>& out) {
      if (!f[key]) return;
      const auto list = f[key];
      if (!list.IsSequence()) fail_at(origin, list, std::string("faults.") + key, "must be a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string where = std::string("faults.") + key + "[" + std::to_string(i) + "]";
        check_keys(origin, list[i], where, {"id", "at"});
        if (!list[i]["id"] || !list[i]["at"]) fail_at(origin, list[i], where, "needs id and at");
        out.push_back({servo_id(origin, list[i]["id"], where + ".id"),
                       seconds(origin, list[i]["at"], where + ".at")});
      }
    };
    timed("silent", c.faults.silent);
    timed("stuck", c.faults.stuck);
    timed("torque_off", c.faults.torque_off);
    timed("brownout", c.faults.brownout);
    if (const auto list = f["alarm"]) {
      if (!list.IsSequence()) fail_at(origin, list, "faults.alarm", "must be a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string where = "faults.alarm[" + std::to_string(i) + "]";
        check_keys(origin, list[i], where, {"id", "kind", "at"});
        if (!list[i]["id"] || !list[i]["kind"] || !list[i]["at"]) {
          fail_at(origin, list[i], where, "needs id, kind and at");
        }
        auto kind = parse_alarm_kind(as<std::string>(origin, list[i]["kind"], where + ".kind"));
        if (!kind) fail_at(origin, list[i]["kind"], where + ".kind", "overload|overheat|voltage");
        c.faults.alarms.push_back({servo_id(origin, list[i]["id"], where + ".id"), *kind,
                                   seconds(origin, list[i]["at"], where + ".at")});
      }
    }
    if (f["vanish_at"]) c.faults.vanish_at = seconds(origin, f["vanish_at"], "faults.vanish_at");
    const auto id_list = [&](const char* key, std::vector<std::uint8_t>& out) {
      if (!f[key]) return;
      const auto list = f[key];
      const std::string where = std::string("faults.") + key;
      if (!list.IsSequence()) fail_at(origin, list, where, "must be a list of servo IDs");
      for (std::size_t i = 0; i < list.size(); ++i) {
        out.push_back(servo_id(origin, list[i], where + "[" + std::to_string(i) + "]"));
      }
    };
    id_list("ignore_return_delay", c.faults.ignore_return_delay);
    id_list("answer_broadcast", c.faults.answer_broadcast);
    if (const auto list = f["bad_checksum"]) {
      if (!list.IsSequence()) fail_at(origin, list, "faults.bad_checksum", "must be a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string where = "faults.bad_checksum[" + std::to_string(i) + "]";
        check_keys(origin, list[i], where, {"id", "probability"});
        if (!list[i]["id"] || !list[i]["probability"]) {
          fail_at(origin, list[i], where, "needs id and probability");
        }
        c.faults.bad_checksum.push_back(
            {servo_id(origin, list[i]["id"], where + ".id"),
             probability(origin, list[i]["probability"], where + ".probability")});
      }
    }
    if (const auto list = f["worn_eeprom"]) {
      if (!list.IsSequence()) fail_at(origin, list, "faults.worn_eeprom", "must be a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string where = "faults.worn_eeprom[" + std::to_string(i) + "]";
        check_keys(origin, list[i], where, {"id", "address"});
        if (!list[i]["id"] || !list[i]["address"])
          fail_at(origin, list[i], where, "needs id and address");
        const auto a = as<int>(origin, list[i]["address"], where + ".address");
        const RegSpec* r = a >= 0 && a < 256 ? reg_covering(static_cast<std::uint8_t>(a)) : nullptr;
        if (r == nullptr || r->area != RegArea::kEeprom) {
          fail_at(origin, list[i]["address"], where + ".address",
                  "must be the address of an EEPROM register (0..23)");
        }
        c.faults.worn_eeprom.push_back(
            {servo_id(origin, list[i]["id"], where + ".id"), static_cast<std::uint8_t>(a)});
      }
    }
  }
  return c;
}

}  // namespace

Result<ChainConfig, std::string> parse_chain_config(const std::string& yaml_text,
                                                    const std::string& origin) {
  try {
    return parse(YAML::Load(yaml_text), origin);
  } catch (const ConfigFail& e) {
    return fail(e.message);
  } catch (const YAML::Exception& e) {
    return fail(origin + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

Result<ChainConfig, std::string> load_chain_config(const std::string& path) {
  // A regular file of at most 1 MiB, decided before it is read.
  auto text = read_input_file(path);
  if (!text) return fail(path + ": " + text.error());
  return parse_chain_config(*text, path);
}

}  // namespace snake3::sim
