#include "snake3/config/bus_options.hpp"

#include <chrono>

namespace snake3::config {

dxl::BusOptions bus_options(const Config& c) {
  dxl::BusOptions o;
  o.echo = c.bus.echo;
  o.reply_margin = std::chrono::microseconds(c.bus.reply_margin_us);
  o.retries = c.bus.retries;
  return o;
}

}  // namespace snake3::config
