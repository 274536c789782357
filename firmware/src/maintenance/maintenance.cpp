#include "maintenance/maintenance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <map>
#include <optional>
#include <regex>

#include "cli/exit_codes.hpp"
#include "snake3/dxl/control_table.hpp"

namespace snake3::app {
namespace {

constexpr int kWriteRounds = 3;  // writes of one register before it counts as not taken
// PINGs that check a servo moved (each with the bus's retries): at 20 % loss a present servo
// goes unheard with probability 0.2^9, about 5e-7; an absent one costs 3 x 3 timeouts.
constexpr int kCheckPings = 3;

std::string join_ids(const std::vector<int>& ids) {
  return ids.empty() ? std::string("none") : fmt::format("{}", fmt::join(ids, ", "));
}

// The servos of `ids` that answer at the port's current rate.
std::vector<int> present(dxl::Bus& bus, std::span<const std::uint8_t> ids, int pings) {
  std::vector<int> out;
  for (auto id : ids) {
    if (answers(bus, id, pings)) out.push_back(id);
  }
  return out;
}

}  // namespace

bool answers(dxl::Bus& bus, std::uint8_t id, int pings) {
  for (int i = 0; i < pings; ++i) {
    const auto r = bus.ping(id);
    if (r) return true;
    if (r.error() == dxl::BusError::kPort) return false;  // the port failed: no answer will come
  }
  return false;
}

bool write_byte_verified(dxl::Bus& bus, std::uint8_t id, std::uint8_t address, std::uint8_t value) {
  const std::array<std::uint8_t, 1> data{value};
  for (int round = 0; round < kWriteRounds; ++round) {
    (void)bus.write(id, address, data, dxl::Retry::kIdempotent);  // judged by the read-back
    std::array<std::uint8_t, 1> back{};
    if (bus.read(id, address, back) && back[0] == value) return true;
  }
  return false;
}

Outcome set_servo_id(dxl::Bus& bus, std::uint8_t from, std::uint8_t to) {
  if (!answers(bus, from)) {
    return {kExitStartup,
            {fmt::format("servo {} does not answer ({} pings): nothing changed", from,
                         kPresencePings)}};
  }
  if (answers(bus, to)) {
    return {kExitStartup,
            {fmt::format("ID {} is already in use: refusing to put two servos on one ID; nothing "
                         "changed",
                         to)}};
  }
  if (!write_byte_verified(bus, from, dxl::kTorqueEnable.address, 0)) {
    return {kExitFault,
            {fmt::format("servo {}: torque off not confirmed: nothing changed (ID {} still)", from,
                         from)}};
  }
  // Repeating the write is safe: once it has taken, no servo answers at `from` any more.
  const std::array<std::uint8_t, 1> id{to};
  for (int round = 0; round < kWriteRounds; ++round) {
    (void)bus.write(from, dxl::kId.address, id, dxl::Retry::kIdempotent);
    const bool at_to = answers(bus, to);
    const bool at_from = answers(bus, from);
    if (at_to && !at_from) return {kExitOk, {fmt::format("servo {} is now ID {}", from, to)}};
    if (at_to && at_from) {
      return {kExitFault,
              {fmt::format("servos answer at both ID {} and ID {}: two servos shared ID {} "
                           "before (unplug all but one and run set-id again)",
                           from, to, from),
               "find every servo with: snake3 scan --port PATH --all-bauds"}};
    }
    if (!at_to && !at_from) {
      return {kExitFault,
              {fmt::format("servo {} answers neither at ID {} nor at ID {} after the write", from,
                           from, to),
               "find it with: snake3 scan --port PATH --all-bauds"}};
    }
    // Only `from` answers: the write did not take (lost on the way). Try again.
  }
  return {kExitFault,
          {fmt::format("servo {} still answers at ID {} after {} writes of ID {}: nothing changed",
                       from, from, kWriteRounds, to)}};
}

Outcome set_chain_baud(dxl::Bus& bus, hal::SerialPort& port, std::span<const std::uint8_t> ids,
                       std::uint32_t from_bps, std::uint32_t to_bps, std::uint8_t reg) {
  const std::vector<int> before = present(bus, ids, kPresencePings);
  if (before.size() != ids.size()) {
    std::vector<int> missing;
    for (auto id : ids) {
      if (std::find(before.begin(), before.end(), id) == before.end()) missing.push_back(id);
    }
    return {kExitStartup,
            {fmt::format("servo{} {} not answering at {} bps: nothing changed",
                         missing.size() > 1 ? "s" : "", join_ids(missing), from_bps)}};
  }
  const std::array<std::uint8_t, 1> value{reg};
  std::vector<std::uint8_t> pending(ids.begin(), ids.end());  // written, not yet heard at to_bps
  std::vector<int> at_new, at_old, lost;
  for (int round = 0; round < kWriteRounds && !pending.empty(); ++round) {
    if (!port.set_baud(from_bps)) break;
    for (auto id : pending) {
      // Torque off first (EEPROM). Its reply and the baud write's come at the old rate.
      (void)write_byte_verified(bus, id, dxl::kTorqueEnable.address, 0);
      (void)bus.write(id, dxl::kBaudRate.address, value, dxl::Retry::kIdempotent);
    }
    if (!port.set_baud(to_bps)) break;
    std::vector<std::uint8_t> not_heard;
    for (auto id : pending) {
      if (answers(bus, id, kCheckPings)) {
        at_new.push_back(id);
      } else {
        not_heard.push_back(id);
      }
    }
    // Those not heard: still at the old rate (the write was lost: write it again) or gone.
    at_old.clear();
    lost.clear();
    if (!not_heard.empty() && port.set_baud(from_bps)) {
      for (auto id : not_heard) (answers(bus, id, kCheckPings) ? at_old : lost).push_back(id);
    } else {
      lost.assign(not_heard.begin(), not_heard.end());
    }
    pending.assign(at_old.begin(), at_old.end());
  }
  (void)port.set_baud(to_bps);
  if (at_old.empty() && lost.empty()) return {kExitOk, {}};
  std::sort(at_new.begin(), at_new.end());
  Outcome o{kExitFault, {}};
  o.lines.push_back(
      fmt::format("the chain is split: at {} bps (new): servo {}", to_bps, join_ids(at_new)));
  o.lines.push_back(fmt::format("at {} bps (old): servo {}", from_bps, join_ids(at_old)));
  if (!lost.empty()) {
    o.lines.push_back(fmt::format("not found at either rate: servo {}", join_ids(lost)));
  }
  o.lines.push_back(fmt::format(
      "to bring every servo to one rate: snake3 set-baud --recover --to {} (same --config and "
      "--port); snake3 scan --port PATH --all-bauds lists them all",
      to_bps));
  return o;
}

Outcome recover_chain_baud(dxl::Bus& bus, hal::SerialPort& port, std::span<const std::uint8_t> ids,
                           std::span<const std::uint32_t> rates, std::uint32_t to_bps,
                           std::uint8_t reg) {
  std::map<int, std::uint32_t> found;  // id -> the rate it answered at
  for (const std::uint32_t bps : rates) {
    if (!port.set_baud(bps)) continue;
    for (auto id : ids) {
      if (found.count(id) == 0 && answers(bus, id, 2)) found[id] = bps;
    }
  }
  const std::array<std::uint8_t, 1> value{reg};
  Outcome o{kExitOk, {}};
  std::vector<int> moved_ok, failed, missing;
  for (const auto& [id, bps] : found) {
    const auto u8 = static_cast<std::uint8_t>(id);
    o.lines.push_back(fmt::format("servo {} found at {} bps", id, bps));
    for (int round = 0; round < kWriteRounds; ++round) {
      if (bps == to_bps) break;
      if (!port.set_baud(bps)) break;
      (void)write_byte_verified(bus, u8, dxl::kTorqueEnable.address, 0);
      (void)bus.write(u8, dxl::kBaudRate.address, value, dxl::Retry::kIdempotent);
      if (!port.set_baud(to_bps) || answers(bus, u8)) break;
    }
    (void)port.set_baud(to_bps);
    (answers(bus, u8) ? moved_ok : failed).push_back(id);
  }
  for (auto id : ids) {
    if (found.count(id) == 0) missing.push_back(id);
  }
  if (!failed.empty()) {
    o.exit_code = kExitFault;
    o.lines.push_back(fmt::format("servo {} did not come to {} bps", join_ids(failed), to_bps));
  }
  if (!missing.empty()) {
    o.exit_code = kExitFault;
    o.lines.push_back(fmt::format("servo {} not found at any rate", join_ids(missing)));
  }
  o.lines.push_back(fmt::format("at {} bps: servo {}", to_bps, join_ids(moved_ok)));
  return o;
}

Result<std::string, std::string> with_servo_offsets(std::string_view yaml,
                                                    std::span<const ServoOffset> offsets) {
  std::vector<std::string> lines;
  for (std::size_t at = 0; at <= yaml.size();) {
    const auto nl = yaml.find('\n', at);
    if (nl == std::string_view::npos) {
      if (at < yaml.size()) lines.emplace_back(yaml.substr(at));
      break;
    }
    lines.emplace_back(yaml.substr(at, nl - at));
    at = nl + 1;
  }
  static const std::regex kServosKey(R"(^servos:\s*(#.*)?$)");
  static const std::regex kTopLevel(R"(^[^\s#-])");
  static const std::regex kItem(R"(^\s*-\s)");
  static const std::regex kId(R"((^|[\s{,-])id:\s*(\d+))");
  static const std::regex kOffset(R"(((?:^|[\s{,])offset:\s*)(-?\d+))");
  std::map<int, std::size_t> offset_line;  // id -> the line holding its offset
  std::map<int, bool> seen;
  bool in_servos = false;
  std::optional<int> item_id;
  std::optional<std::size_t> item_offset;
  auto close_item = [&] {
    if (item_id) {
      seen[*item_id] = true;
      if (item_offset) offset_line[*item_id] = *item_offset;
    }
    item_id.reset();
    item_offset.reset();
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (std::regex_search(l, kServosKey)) {
      in_servos = true;
      continue;
    }
    if (!in_servos) continue;
    if (std::regex_search(l, kTopLevel)) {  // the next top-level key ends the list
      close_item();
      in_servos = false;
      continue;
    }
    const std::string code = l.substr(0, l.find('#'));
    if (std::regex_search(code, kItem)) close_item();
    std::smatch m;
    if (std::regex_search(code, m, kId)) item_id = std::stoi(m[2].str());
    if (std::regex_search(code, kOffset)) item_offset = i;
  }
  close_item();
  for (const auto& o : offsets) {
    if (!seen[o.id]) return fail(fmt::format("no servos entry with id: {}", o.id));
    if (offset_line.count(o.id) == 0) {
      return fail(fmt::format("the servos entry of id {} has no offset: key", o.id));
    }
    std::string& l = lines[offset_line[o.id]];
    const auto hash = l.find('#');
    std::string code = l.substr(0, hash);
    const std::string comment = hash == std::string::npos ? std::string() : l.substr(hash);
    std::smatch m;
    std::regex_search(code, m, kOffset);
    const auto at = static_cast<std::size_t>(m.position(2));
    code = code.substr(0, at) + std::to_string(o.offset) + code.substr(at + m[2].str().size());
    l = code + comment;
  }
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  if (!yaml.empty() && yaml.back() != '\n' && !out.empty()) out.pop_back();
  return out;
}

}  // namespace snake3::app
