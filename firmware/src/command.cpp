#include "command.hpp"

#include <array>

namespace snake3::app {

std::span<const AddCommand> commands() {
  static constexpr std::array<AddCommand, 8> kCommands{
      add_calibrate, add_plan, add_relax, add_run, add_scan, add_set_baud, add_set_id, add_tune,
  };
  return kCommands;
}

}  // namespace snake3::app
