#pragma once
// The configuration written back as YAML (`snake3 tune --out TUNED.yaml`): every section of the
// schema with every key, so the file stands alone, loads back with load_config() to an equal
// Config, and a run of it is the run the tuner measured. Numbers are written in their shortest
// form that reads back to the same double; per-link lists that are all equal become one scalar.
#include <map>
#include <string>

#include "snake3/config/config.hpp"

namespace snake3::config {

// Comments to put in the text: `header` (lines, without '#') above everything, and per dotted key
// ("gait.alpha") a comment after its value.
struct EmitComments {
  std::string header;
  std::map<std::string, std::string, std::less<>> keys;
};

[[nodiscard]] std::string to_yaml(const Config& c, const EmitComments& comments = {});

}  // namespace snake3::config
