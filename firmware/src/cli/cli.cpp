#include "cli/cli.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "cli/exit_codes.hpp"

namespace snake3::app {
namespace {

// CLI11's help with the project's usage line: "usage: snake3 scan --port PATH [...]".
class UsageFormatter final : public CLI::Formatter {
 public:
  explicit UsageFormatter(std::string synopsis) : synopsis_(std::move(synopsis)) {}
  // The usage line first, then what the command does.
  std::string make_usage(const CLI::App* app, std::string name) const override {
    std::string s = "usage: " + name + (synopsis_.empty() ? "" : " " + synopsis_) + "\n";
    if (!app->get_description().empty()) s += "\n" + app->get_description() + "\n";
    return s;
  }
  std::string make_description(const CLI::App* /*app*/) const override { return {}; }

 private:
  std::string synopsis_;
};

std::string command_path(const CLI::App& app) {
  std::string path = app.get_name();
  for (const CLI::App* a = &app; !a->get_subcommands().empty();) {
    a = a->get_subcommands().front();
    path += " " + a->get_name();
  }
  return path;
}

// The first option of the parsed command chain given an empty value (`--telemetry ''`: a
// script's unset variable), whose flag would otherwise be silently ignored.
const CLI::Option* empty_value_option(const CLI::App& app) {
  for (const CLI::App* a = &app; a != nullptr;) {
    for (const CLI::Option* o : a->get_options()) {
      if (o->get_type_size_max() <= 0 || o->count() == 0) continue;
      for (const std::string& v : o->results()) {
        if (v.empty()) return o;
      }
    }
    const auto subs = a->get_subcommands();
    a = subs.empty() ? nullptr : subs.front();
  }
  return nullptr;
}

}  // namespace

CLI::App& add_subcommand(CLI::App& parent, const std::string& name, const std::string& summary,
                         const std::string& synopsis, const std::string& footer) {
  CLI::App* cmd = parent.add_subcommand(name, summary);
  cmd->formatter(std::make_shared<UsageFormatter>(synopsis));
  if (!footer.empty()) cmd->footer(footer);
  return *cmd;
}

int run_cli(const std::vector<std::string>& args, std::span<const AddCommand> commands,
            std::string_view version) {
  CLI::App app(fmt::format("snake3 {} - controller of the FUM Snake-3 worm robot (AX-12 servo "
                           "chain)",
                           version),
               "snake3");
  // `--sim=1` is a mistake, not a way to say --sim; a subcommand takes -v/-q from the top.
  app.option_defaults()->disable_flag_override();
  app.fallthrough();
  app.formatter(std::make_shared<UsageFormatter>(
      "[-v|-q] <command> [flags]   (snake3 <command> --help for its flags)"));
  app.footer(
      "exit codes: 0 done, 2 usage/config error, 3 servo or bus fault, 4 gait refused by the "
      "limits, 5 start-up failure");
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and exit");
  app.add_flag_callback(
      "-v,--verbose", [] { spdlog::set_level(spdlog::level::debug); }, "debug log");
  app.add_flag_callback(
      "-q,--quiet", [] { spdlog::set_level(spdlog::level::warn); }, "warnings and errors only");

  std::vector<std::pair<const CLI::App*, Action>> actions;
  for (const AddCommand add : commands) {
    Action action = add(app);
    actions.emplace_back(app.get_subcommands({}).back(), std::move(action));
  }

  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them reversed
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return kExitOk;
    const std::string where = command_path(app);
    std::string message = e.what();
    if (app.get_subcommands().empty() && e.get_name() == "ExtrasError" &&
        !app.remaining().empty() && !app.remaining().front().starts_with("-")) {
      message = "unknown command '" + app.remaining().front() + "'";
    }
    std::fprintf(stderr, "%s: %s (see %s --help)\n", where.c_str(), message.c_str(), where.c_str());
    return kExitUsage;
  }
  if (const CLI::Option* o = empty_value_option(app)) {
    const std::string where = command_path(app);
    std::fprintf(stderr, "%s: %s: the value is empty (an unset variable?) (see %s --help)\n",
                 where.c_str(), o->get_name().c_str(), where.c_str());
    return kExitUsage;
  }
  if (show_version) {
    std::printf("snake3 %.*s\n", static_cast<int>(version.size()), version.data());
    return kExitOk;
  }
  for (const auto& [cmd, action] : actions) {
    if (cmd->parsed()) return action();
  }
  std::fputs(app.help().c_str(), stdout);
  return kExitUsage;
}

std::optional<std::vector<int>> parse_id_list(std::string_view s, int lo, int hi) {
  auto number = [](std::string_view t) -> std::optional<int> {
    int v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc{} || p != t.data() + t.size()) return std::nullopt;
    return v;
  };
  std::vector<int> ids;
  while (!s.empty()) {
    const auto comma = s.find(',');
    const std::string_view item = s.substr(0, comma);
    s = comma == std::string_view::npos ? std::string_view{} : s.substr(comma + 1);
    if (comma != std::string_view::npos && s.empty()) return std::nullopt;  // trailing comma
    const auto dash = item.find('-');
    const auto a = number(item.substr(0, dash));
    const auto b = dash == std::string_view::npos ? a : number(item.substr(dash + 1));
    if (!a || !b || *a > *b || *a < lo || *b > hi) return std::nullopt;
    for (int v = *a; v <= *b; ++v) ids.push_back(v);
  }
  if (ids.empty()) return std::nullopt;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

CLI::Validator id_list(int lo, int hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        if (parse_id_list(s, lo, hi)) return {};
        return fmt::format("'{}' is not a list of IDs or ranges in {}..{} (e.g. 1-8,10)", s, lo,
                           hi);
      },
      "", "id_list");
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        if (CLI::detail::lexical_cast(s, v) && std::isfinite(v) && v > 0) return {};
        return "'" + s + "' is not a finite number > 0";
      },
      "", "positive_number");
}

}  // namespace snake3::app
