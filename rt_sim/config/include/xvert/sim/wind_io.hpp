// The wind file (config/wind/*.yaml; format in rt_sim/README.md, "Wind"):
// steady wind, Dryden turbulence and 1-cosine gusts for the plant
// (xvert/sim/wind.hpp). Strict like every configuration file: every key
// required, unknown and duplicate keys rejected, each error one line naming
// the file, line and key.
#pragma once

#include <string>

#include "xvert/sim/config_io.hpp"
#include "xvert/sim/wind.hpp"

namespace xvert::sim {

// Throws ConfigError.
WindParams LoadWind(const std::string& path);

}  // namespace xvert::sim
