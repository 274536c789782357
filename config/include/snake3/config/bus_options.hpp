#pragma once
// Config -> the driver's bus options: the one place the bus section becomes dxl::BusOptions
// (echo, reply margin, retries, the port's own latency), for every program that opens a bus from a
// configuration.
#include "snake3/config/config.hpp"
#include "snake3/dxl/bus.hpp"

namespace snake3::config {

// `port_latency`: what the port adds before a reply can be read (a USB adapter's latency timer,
// hal::PortInfo::extra_latency), added to the options' OS allowance.
[[nodiscard]] dxl::BusOptions bus_options(const Config& c, hal::Nanos port_latency = hal::Nanos{0});

}  // namespace snake3::config
