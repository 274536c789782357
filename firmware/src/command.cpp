#include "command.hpp"

#include <algorithm>

namespace snake3::app {
namespace {
std::vector<Command>& registry() {
  static std::vector<Command> r;  // filled during static initialisation, read-only afterwards
  return r;
}
}  // namespace

const std::vector<Command>& commands() {
  return registry();
}

bool register_command(const Command& c) {
  auto& r = registry();
  r.insert(std::upper_bound(r.begin(), r.end(), c,
                            [](const Command& a, const Command& b) { return a.name < b.name; }),
           c);
  return true;
}

}  // namespace snake3::app
