#pragma once
// The shipped configuration for the firmware's benchmarks (bench_tick, bench_startup).
#include <cstdlib>
#include <string>
#include <utility>

#include "snake3/config/config.hpp"

namespace snake3::bench {

// configs/fum-snake3.yaml; aborts when it does not load (a benchmark has no check to fail).
inline config::Config fum() {
  auto r = config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml");
  if (!r) std::abort();
  return std::move(r).value();
}

}  // namespace snake3::bench
