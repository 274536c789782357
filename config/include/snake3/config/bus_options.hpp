#pragma once
// Config -> the driver's bus options: the one place the bus section becomes dxl::BusOptions
// (echo, reply margin, retries), for every program that opens a bus from a configuration.
#include "snake3/config/config.hpp"
#include "snake3/dxl/bus.hpp"

namespace snake3::config {

[[nodiscard]] dxl::BusOptions bus_options(const Config& c);

}  // namespace snake3::config
